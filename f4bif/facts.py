"""Facts of the aircraft that every layer shares: names of states and controls, which states each model
order holds fixed, units (display and internal), the travel of each control and the ranges a state may
take in a case file. The one place these are written down; everything else imports them."""

from __future__ import annotations

import math

# Rigid-body states of the 8th-order model and the five controls, in vector order (docs/model.md).
STATE_NAMES: tuple[str, ...] = ("p", "q", "r", "alpha", "beta", "V", "phi", "theta")
CONTROL_NAMES: tuple[str, ...] = ("delta_stab", "delta_a", "delta_r", "thrust", "delta_tv")

# Model orders and the states each holds at fixed values (order 10 = order 8 plus the SAS states).
ORDERS: tuple[int, ...] = (5, 7, 8, 10)
HELD_STATES: dict[int, tuple[str, ...]] = {8: (), 7: ("V",), 5: ("V", "phi", "theta"), 10: ()}
SAS_STATE_NAMES: tuple[str, str] = ("r_washout", "delta_r_act")
SAS_KEYS: tuple[str, ...] = ("yaw_rate_gain", "washout_tau", "actuator_tau")

# States and controls whose sign flips under the mirror image in the plane of symmetry.
MIRROR_STATES = frozenset({"p", "r", "beta", "phi", "r_washout", "delta_r_act"})
MIRROR_CONTROLS = frozenset({"delta_a", "delta_r"})

DEG = math.pi / 180.0
_ANGLE = ("deg", 1.0 / DEG)
_RATE = ("deg/s", 1.0 / DEG)
# name -> (display unit, factor internal -> display). Internal units are rad, rad/s and SI.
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

# Physical travel of each control, display units (deg, N): stabilator -21 ... 9 deg (negative = nose up),
# thrust-vector nozzle +-22 deg, aileron and rudder +-30 deg, thrust up to the two J79s' afterburning
# thrust (about 2 x 80 kN).
CONTROL_TRAVEL: dict[str, tuple[float, float]] = {
    "delta_stab": (-21.0, 9.0),
    "delta_a": (-30.0, 30.0),
    "delta_r": (-30.0, 30.0),
    "thrust": (0.0, 160_000.0),
    "delta_tv": (-22.0, 22.0),
}
# Control values of a case that does not give them (display units).
CONTROL_DEFAULTS: dict[str, float] = {"delta_stab": 0.0, "delta_a": 0.0, "delta_r": 0.0,
                                      "thrust": 60_000.0, "delta_tv": 0.0}
# Ranges a state may take in a case file (display units): alpha and beta within the table grids.
STATE_RANGES: dict[str, tuple[float | None, float | None]] = {
    "alpha": (-90.0, 110.0), "beta": (-30.0, 30.0), "V": (1.0, 1000.0),
    "phi": (-360.0, 360.0), "theta": (-360.0, 360.0),
    "p": (None, None), "q": (None, None), "r": (None, None),
}


def state_names(order: int) -> tuple[str, ...]:
    """State vector names of a model order (rigid-body states less the held ones, then the SAS states)."""
    names = tuple(s for s in STATE_NAMES if s not in HELD_STATES[order])
    return names + (SAS_STATE_NAMES if order == 10 else ())
