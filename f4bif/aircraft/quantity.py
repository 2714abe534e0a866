"""Numbers with units ("500 ft/s", "9496 slug*ft^2", "20deg") to SI, with a dimension check.

Dimensions are vectors over (m, kg, s, rad, K). An angle is its own dimension here so that a bare angle
(radians) and a normalised one (``beta/1deg``) cannot be mixed up with a plain number.
"""

from __future__ import annotations

import math
import re

from f4bif.errors import DataError

# unit -> (factor to SI, (m, kg, s, rad, K))
_BASE: dict[str, tuple[float, tuple[int, ...]]] = {
    "1": (1.0, (0, 0, 0, 0, 0)),
    "percent": (1.0, (0, 0, 0, 0, 0)),     # the engine's power state is kept in percent
    "m": (1.0, (1, 0, 0, 0, 0)),
    "km": (1000.0, (1, 0, 0, 0, 0)),
    "ft": (0.3048, (1, 0, 0, 0, 0)),
    "kg": (1.0, (0, 1, 0, 0, 0)),
    "slug": (14.593902937206364, (0, 1, 0, 0, 0)),
    "s": (1.0, (0, 0, 1, 0, 0)),
    "rad": (1.0, (0, 0, 0, 1, 0)),
    "deg": (math.pi / 180.0, (0, 0, 0, 1, 0)),
    "K": (1.0, (0, 0, 0, 0, 1)),
    "degR": (5.0 / 9.0, (0, 0, 0, 0, 1)),
    "N": (1.0, (1, 1, -2, 0, 0)),
    "kN": (1000.0, (1, 1, -2, 0, 0)),
    "lbf": (4.4482216152605, (1, 1, -2, 0, 0)),
    "kt": (1852.0 / 3600.0, (1, 0, -1, 0, 0)),
}
DIMENSIONLESS = (0, 0, 0, 0, 0)
ANGLE = (0, 0, 0, 1, 0)
RATE = (0, 0, -1, 1, 0)
LENGTH = (1, 0, 0, 0, 0)
SPEED = (1, 0, -1, 0, 0)
ACCEL = (1, 0, -2, 0, 0)
MASS = (0, 1, 0, 0, 0)
AREA = (2, 0, 0, 0, 0)
INERTIA = (2, 1, 0, 0, 0)
ANG_MOMENTUM = (2, 1, -1, 0, 0)
FORCE = (1, 1, -2, 0, 0)
_NAMES = {DIMENSIONLESS: "dimensionless", ANGLE: "an angle", RATE: "an angular rate", LENGTH: "a length",
          SPEED: "a speed", ACCEL: "an acceleration", MASS: "a mass", AREA: "an area",
          INERTIA: "a moment of inertia", ANG_MOMENTUM: "an angular momentum", FORCE: "a force"}

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
_FACTOR = re.compile(r"^([A-Za-z%]+|1)(?:\^(-?\d+))?$")


def dimension_name(dim: tuple[int, ...]) -> str:
    return _NAMES.get(tuple(dim), "units " + "*".join(f"{u}^{p}" for u, p in zip(("m", "kg", "s", "rad", "K"), dim) if p))


def parse_unit(text: str) -> tuple[float, tuple[int, ...]]:
    """'slug*ft^2/s' -> (factor to SI, dimension). Raises ValueError on an unknown unit."""
    text = text.strip()
    if text in ("", "1", "-"):
        return 1.0, DIMENSIONLESS
    factor, dim = 1.0, [0, 0, 0, 0, 0]
    parts = re.split(r"(\*|/)", text.replace(" ", ""))
    sign = 1
    for tok in parts:
        if tok == "*":
            sign = 1
            continue
        if tok == "/":
            sign = -1
            continue
        m = _FACTOR.match(tok)
        if not m or m.group(1) not in _BASE:
            raise ValueError(f"unknown unit {tok!r} (known: {', '.join(sorted(_BASE))})")
        f, d = _BASE[m.group(1)]
        p = sign * int(m.group(2) or 1)
        factor *= f ** p
        dim = [a + p * b for a, b in zip(dim, d)]
    return factor, tuple(dim)


def split_quantity(text) -> tuple[float, str]:
    """'500 ft/s' -> (500.0, 'ft/s'); a bare number -> (x, ''). Raises ValueError if not a number."""
    if isinstance(text, bool):
        raise ValueError("a number is needed")
    if isinstance(text, (int, float)):
        return float(text), ""
    m = _NUMBER.match(str(text))
    if not m:
        raise ValueError("not a number with a unit")
    return float(m.group(1)), m.group(2)


def to_si(text, dim: tuple[int, ...], *, default_unit: str | None = None, file: str | None = None,
          key: str | None = None) -> float:
    """A quantity in SI (rad for angles). `default_unit` applies to a bare number; without it a bare
    number is accepted only for dimensionless quantities. Errors are `DataError`s naming file and key."""
    try:
        x, unit = split_quantity(text)
    except ValueError as err:
        raise DataError(str(err), file=file, key=key, value=text) from None
    if not unit:
        if default_unit is None and tuple(dim) != DIMENSIONLESS:
            raise DataError(f"a unit is needed ({dimension_name(dim)}, e.g. {_example(dim)})", file=file,
                            key=key, value=text)
        unit = default_unit or ""
    try:
        f, d = parse_unit(unit)
    except ValueError as err:
        raise DataError(str(err), file=file, key=key, value=text) from None
    if tuple(d) != tuple(dim):
        raise DataError(f"{unit!r} is {dimension_name(d)}, {dimension_name(dim)} is needed", file=file,
                        key=key, value=text)
    return x * f


def _example(dim) -> str:
    return {ANGLE: "20 deg", RATE: "10 deg/s", LENGTH: "3000 m", SPEED: "150 m/s", ACCEL: "9.81 m/s^2",
            MASS: "15000 kg", AREA: "50 m^2", INERTIA: "30000 kg*m^2", ANG_MOMENTUM: "200 kg*m^2/s",
            FORCE: "50000 N"}.get(tuple(dim), "a number and a unit")
