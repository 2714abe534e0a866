"""Display units at the boundary (degrees, deg/s) and radians inside: one place for every conversion.

The F-4's names are in `f4bif.facts.UNITS`. A declarative aircraft (f4bif/aircraft) brings names of its
own (its controls, the engine's power state): `declare` adds them, never changing a name already known
with another unit.
"""

from __future__ import annotations

import numpy as np

from f4bif.facts import DEG, INTERNAL_UNITS, UNITS  # noqa: F401  (re-exported: units of every name)

# name -> (display unit, factor internal -> display) of names declared by declarative aircraft
_DECLARED: dict[str, tuple[str, float]] = {}


def _unit(name: str) -> tuple[str, float]:
    return UNITS.get(name) or _DECLARED.get(name) or ("", 1.0)


def declare(name: str, unit: str, factor: float) -> None:
    """Display unit and factor (internal -> display) of a name; a name already known must keep its unit
    (ValueError otherwise)."""
    known = UNITS.get(name) or _DECLARED.get(name)
    if known is not None:
        if known[0] != unit or not np.isclose(known[1], factor, rtol=1e-12):
            raise ValueError(f"{name!r} is already known in {known[0] or 'no unit'}, not {unit or 'no unit'}")
        return
    _DECLARED[name] = (unit, float(factor))


def display_unit(name: str) -> str:
    """Unit shown to people for a state/control name ('' if dimensionless or unknown)."""
    return _unit(name)[0]


def to_display(name: str, value):
    """Internal (rad, rad/s, SI) -> display (deg, deg/s, SI)."""
    return np.asarray(value) * _unit(name)[1] if not np.isscalar(value) else value * _unit(name)[1]


def from_display(name: str, value):
    """Display (deg, deg/s, SI) -> internal."""
    f = _unit(name)[1]
    return np.asarray(value) / f if not np.isscalar(value) else value / f
