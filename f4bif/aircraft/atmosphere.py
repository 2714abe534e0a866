"""Atmospheres an aircraft definition can name: density and speed of sound at an altitude (SI, complex-safe)."""

from __future__ import annotations

import numpy as np

from f4bif.errors import DataError

FT = 0.3048
SLUG_FT3 = 14.593902937206364 / FT ** 3     # slug/ft^3 -> kg/m^3


def _real(x) -> float:
    return float(np.real(x))


def stevens_lewis_f16(h):
    """The F-16 source's formula (h in ft inside): tfac = 1 - 0.703e-5 h; T = 519 tfac degR below
    35,000 ft and 390 degR above; rho = 2.377e-3 tfac^4.14 slug/ft^3; a = sqrt(1.4 * 1716.3 T) ft/s.
    Returns (rho kg/m^3, a m/s)."""
    hf = h / FT
    tfac = 1.0 - 0.703e-5 * hf
    temp = 390.0 + 0.0 * hf if _real(hf) >= 35000.0 else 519.0 * tfac
    rho = 2.377e-3 * tfac ** 4.14 * SLUG_FT3
    a = np.sqrt(1.4 * 1716.3 * temp) * FT
    return rho, a


def isa(h):
    """International Standard Atmosphere, troposphere and lower stratosphere (0 ... 20 km)."""
    g0, R, T0, p0, L = 9.80665, 287.05287, 288.15, 101325.0, 0.0065
    if _real(h) <= 11000.0:
        T = T0 - L * h
        p = p0 * (T / T0) ** (g0 / (R * L))
    else:
        T11 = T0 - L * 11000.0
        p11 = p0 * (T11 / T0) ** (g0 / (R * L))
        T = T11 + 0.0 * h
        p = p11 * np.exp(-g0 * (h - 11000.0) / (R * T11))
    return p / (R * T), np.sqrt(1.4 * R * T)


ATMOSPHERES = {"stevens-lewis-f16": (stevens_lewis_f16, (None, 60000 * FT)),
               "isa": (isa, (-500.0, 20000.0))}


def atmosphere(name: str, *, file: str | None = None):
    """The atmosphere function of a name and its valid altitude range (m)."""
    if name not in ATMOSPHERES:
        raise DataError(f"unknown atmosphere (known: {', '.join(ATMOSPHERES)})", file=file, key="atmosphere",
                        value=name)
    return ATMOSPHERES[name]
