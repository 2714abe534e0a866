"""Display units at the boundary (degrees, deg/s) and radians inside: one place for every conversion."""

from __future__ import annotations

import numpy as np

DEG = np.pi / 180.0

# internal name -> (display unit, factor internal->display)
_ANGLE = ("deg", 1.0 / DEG)
_RATE = ("deg/s", 1.0 / DEG)
UNITS: dict[str, tuple[str, float]] = {
    "p": _RATE, "q": _RATE, "r": _RATE,
    "alpha": _ANGLE, "beta": _ANGLE, "phi": _ANGLE, "theta": _ANGLE,
    "V": ("m/s", 1.0),
    "delta_stab": _ANGLE, "delta_a": _ANGLE, "delta_r": _ANGLE, "delta_tv": _ANGLE,
    "thrust": ("N", 1.0),
}

INTERNAL_UNITS: dict[str, str] = {
    "p": "rad/s", "q": "rad/s", "r": "rad/s",
    "alpha": "rad", "beta": "rad", "phi": "rad", "theta": "rad",
    "V": "m/s", "delta_stab": "rad", "delta_a": "rad", "delta_r": "rad", "delta_tv": "rad",
    "thrust": "N",
}


def display_unit(name: str) -> str:
    """Unit shown to people for a state/control name ('' if dimensionless or unknown)."""
    return UNITS.get(name, ("", 1.0))[0]


def to_display(name: str, value):
    """Internal (rad, rad/s, SI) -> display (deg, deg/s, SI)."""
    return np.asarray(value) * UNITS.get(name, ("", 1.0))[1] if not np.isscalar(value) else value * UNITS.get(name, ("", 1.0))[1]


def from_display(name: str, value):
    """Display (deg, deg/s, SI) -> internal."""
    f = UNITS.get(name, ("", 1.0))[1]
    return np.asarray(value) / f if not np.isscalar(value) else value / f
