"""Atmospheres an aircraft definition can name: density, speed of sound and static pressure at an altitude
(SI, complex-safe)."""

from __future__ import annotations

import numpy as np

from f4bif.errors import DataError
from f4bif.model.atmosphere import G0, LAPSE, P0, R_AIR, R_EARTH, T0, TROPOPAUSE

FT = 0.3048
SLUG_FT3 = 14.593902937206364 / FT ** 3     # slug/ft^3 -> kg/m^3
LBF_FT2 = 4.4482216152605 / FT ** 2          # lbf/ft^2 -> Pa


def _real(x) -> float:
    return float(np.real(x))


def stevens_lewis_f16(h):
    """The F-16 source's formula (h in ft inside): tfac = 1 - 0.703e-5 h; T = 519 tfac degR below
    35,000 ft and 390 degR above; rho = 2.377e-3 tfac^4.14 slug/ft^3; a = sqrt(1.4 * 1716.3 T) ft/s;
    static pressure ps = 1715 rho T lbf/ft^2 (the UMN F-16 plant's, used by its leading-edge-flap schedule).
    Returns (rho kg/m^3, a m/s, ps Pa)."""
    hf = h / FT
    tfac = 1.0 - 0.703e-5 * hf
    temp = 390.0 + 0.0 * hf if _real(hf) >= 35000.0 else 519.0 * tfac
    rho = 2.377e-3 * tfac ** 4.14 * SLUG_FT3
    a = np.sqrt(1.4 * 1716.3 * temp) * FT
    ps = 1715.0 * 2.377e-3 * tfac ** 4.14 * temp * LBF_FT2
    return rho, a, ps


def isa(h):
    """International Standard Atmosphere (1976 US Standard constants), troposphere and lower stratosphere, at
    the geometric altitude h (m; the layers are in geopotential height H = r0 h/(r0 + h), as the F-4 model's
    density): (rho, a, p). The same formula, operation for operation, as `f4bif.model.atmosphere.isa`."""
    H = R_EARTH * h / (R_EARTH + h)
    if _real(H) <= TROPOPAUSE:
        T = T0 - LAPSE * H
        p = P0 * (T / T0) ** (G0 / (R_AIR * LAPSE))
    else:
        T11 = T0 - LAPSE * TROPOPAUSE
        p11 = P0 * (T11 / T0) ** (G0 / (R_AIR * LAPSE))
        T = T11 + 0.0 * H
        p = p11 * np.exp(-G0 * (H - TROPOPAUSE) / (R_AIR * T11))
    return p / (R_AIR * T), np.sqrt(1.4 * R_AIR * T), p


ATMOSPHERES = {"stevens-lewis-f16": (stevens_lewis_f16, (None, 60000 * FT)),
               "isa": (isa, (-500.0, 20000.0))}


def atmosphere(name: str, *, file: str | None = None):
    """The atmosphere function of a name (h -> (rho, a, ps)) and its valid altitude range (m)."""
    if name not in ATMOSPHERES:
        raise DataError(f"unknown atmosphere (known: {', '.join(ATMOSPHERES)})", file=file, key="atmosphere",
                        value=name)
    return ATMOSPHERES[name]
