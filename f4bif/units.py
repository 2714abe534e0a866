"""Display units at the boundary (degrees, deg/s) and radians inside: one place for every conversion."""

from __future__ import annotations

import numpy as np

from f4bif.facts import DEG, INTERNAL_UNITS, UNITS  # noqa: F401  (re-exported: units of every name)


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
