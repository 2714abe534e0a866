"""`f4bif trim`: the built-in F-4 model (`--aircraft f4`) in wings-level flight or a coordinated turn
(`Aircraft.trim_turn`), and the declarative aircraft (`aircraft_cmds.run_trim`). Inputs are strings as typed;
a bare number takes the unit of case files (deg, deg/s, m/s, m; thrust N)."""

from __future__ import annotations

import numpy as np

from f4bif.aircraft import quantity as qty
from f4bif.errors import CaseError, DataError
from f4bif.facts import CONTROL_NAMES, CONTROL_TRAVEL
from f4bif.model import Aircraft
from f4bif.model.trim import TURN_CONTROLS, flight_path_sine
from f4bif.runs import aircraft_cmds
from f4bif.units import display_unit, to_display

# Names `f4bif trim --aircraft` takes for the built-in F-4J-class model (`f4bif aircraft list` shows `f4`).
F4_NAMES = ("f4", "f4j")
F4_ORDERS = (8, 10)
ALTITUDE_TOL = 0.5     # m: the F-4 model's air density is that of its one fixed altitude


def _si(text: str, dim, unit: str, key: str) -> float:
    try:
        return qty.to_si(text, dim, default_unit=unit, key=key)
    except DataError as err:
        raise CaseError.wrap(err) from None


# The order-10 SAS states have no display unit (f4bif.units): shown as they are, rad/s and rad.
SAS_SHOWN_UNITS = {"r_washout": "rad/s", "delta_r_act": "rad"}


def _unit(name: str) -> str:
    return display_unit(name) or SAS_SHOWN_UNITS.get(name, "")


def _rate_unit(name: str) -> str:
    u = _unit(name)
    return f"{u[:-2]}/s^2" if u.endswith("/s") else (f"{u}/s" if u else "1/s")


def run_trim(aircraft: str, *, speed: str, altitude: str, gamma: str | None = None, turn_rate: str = "0",
             params=(), controls=(), order: int | None = None, constants: str = "exact",
             interpolation: str | None = None) -> dict:
    """The trim of `f4bif trim`: the F-4 for a name of `F4_NAMES`, else a declarative aircraft."""
    if aircraft.lower() in F4_NAMES:
        return run_f4_trim(speed=speed, altitude=altitude, gamma=gamma, turn_rate=turn_rate, params=params,
                           controls=controls, order=order, constants=constants, interpolation=interpolation)
    if order is not None:
        raise CaseError("is for the F-4 model (--aircraft f4); a declarative aircraft trims its full state",
                        key="--order", value=order)
    return aircraft_cmds.run_trim(aircraft, speed=speed, altitude=altitude, gamma="0" if gamma is None else gamma,
                                  turn_rate=turn_rate, params=params, controls=controls, constants=constants,
                                  interpolation=interpolation)


def run_f4_trim(*, speed: str, altitude: str, gamma: str | None = None, turn_rate: str = "0", params=(),
                controls=(), order: int | None = None, constants: str = "exact",
                interpolation: str | None = None) -> dict:
    """A coordinated turn (beta = 0; turn rate 0: wings-level) of the F-4 at order 8 or 10, solving alpha,
    beta, phi, theta and delta_stab, delta_a, delta_r, thrust, less the controls held with --control
    (delta_tv is held, at 0 unless given). Holding thrust frees the flight-path angle unless --gamma is
    given. The altitude must be the model's fixed 15,000 ft. Returns a JSON-ready dict in display units,
    keyed as `aircraft_cmds.run_trim`'s."""
    order = 8 if order is None else order
    if order not in F4_ORDERS:
        raise CaseError(f"must be {' or '.join(map(str, F4_ORDERS))} for a turn trim of the F-4 (phi, theta and "
                        "V are states)", key="--order", value=order)
    if params:
        raise CaseError("the F-4 model has no parameters of this kind (change its data with a case file)",
                        key="--param", value=params[0])
    if constants != "exact":
        raise CaseError("the F-4 model has no rounded constants", key="--constants", value=constants)
    try:
        ac = Aircraft.from_config(order=order, interpolation=interpolation or "cubic")
    except DataError as err:
        raise CaseError.wrap(err) from None
    V = _si(speed, qty.SPEED, "m/s", "--speed")
    h = _si(altitude, qty.LENGTH, "m", "--altitude")
    if abs(h - ac.altitude) > ALTITUDE_TOL:
        raise CaseError(f"the F-4 model is built for one altitude, {ac.altitude / 0.3048:,.0f} ft "
                        f"({ac.altitude:g} m); give --altitude {ac.altitude / 0.3048:.0f}ft", key="--altitude",
                        value=altitude)
    om = _si(turn_rate, qty.RATE, "deg/s", "--turn-rate")
    held = {}
    for item in controls:
        if "=" not in item:
            raise CaseError("must be NAME=VALUE", key="--control", value=item)
        k, v = (s.strip() for s in item.split("=", 1))
        if k not in CONTROL_NAMES:
            raise CaseError(f"unknown control (controls: {', '.join(CONTROL_NAMES)})", key=f"--control {k}", value=v)
        held[k] = _si(v, qty.FORCE if k == "thrust" else qty.ANGLE, display_unit(k), f"--control {k}")
    gam = None if gamma is None and "thrust" in held else _si("0" if gamma is None else gamma, qty.ANGLE, "deg",
                                                                "--gamma")
    unknowns = tuple(c for c in TURN_CONTROLS if c not in held)
    u = ac.controls(held)
    try:
        x, uu, solved = ac.trim_turn(u, V=V, gamma=gam, turn_rate=om, unknowns=unknowns)
    except DataError as err:
        raise CaseError.wrap(err, prefix="trim") from None
    names = list(ac.state_names)
    xd = np.real(ac.f(x, uu))
    states = {n: float(to_display(n, v)) for n, v in zip(names, x)}
    ctrl = {c: float(to_display(c, v)) for c, v in zip(CONTROL_NAMES, uu)}
    notes = []
    for c in solved:
        lo, hi = CONTROL_TRAVEL[c]
        if not lo <= ctrl[c] <= hi:
            notes.append(f"{c} = {ctrl[c]:.6g} {display_unit(c)} is outside its travel [{lo:g}, {hi:g}]")
    if gam is None:
        sg = flight_path_sine(*(x[names.index(s)] for s in ("alpha", "beta", "phi", "theta")))
        notes.append(f"thrust held: the flight-path angle follows, gamma = "
                     f"{np.degrees(np.arcsin(np.clip(sg, -1.0, 1.0))):.6g} deg")
    return {
        "aircraft": "f4", "constants": "exact", "order": order, "coordination": "beta = 0",
        "condition": {"speed": V, "altitude": h, "gamma": float(np.degrees(gam)) if gam is not None else None,
                      "turn_rate": float(np.degrees(om))},
        "params": {},
        "states": states, "state_units": {n: _unit(n) for n in names},
        "controls": ctrl, "control_units": {c: display_unit(c) for c in CONTROL_NAMES},
        "solved": list(solved),
        "residual": {n: float(to_display(n, v)) for n, v in zip(names, xd)},
        "residual_units": {n: _rate_unit(n) for n in names},
        "residual_max_si": float(np.max(np.abs(xd))),
        "iterations": None, "notes": notes,
    }

