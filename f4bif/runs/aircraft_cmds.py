"""`f4bif rhs`, `f4bif trim`, `f4bif aircraft list` and `f4bif info --aircraft`: the declarative aircraft
definitions (f4bif.aircraft) from the command line. Inputs are strings as typed ("V=500ft/s", "delta_e=20");
a bare number takes the unit of case files (deg, deg/s, m/s, m; a control its own unit)."""

from __future__ import annotations

import numpy as np

from f4bif.aircraft import STATES, FlightModel, installed, load
from f4bif.aircraft import quantity as qty
from f4bif.aircraft.definition import STATE_DIMS
from f4bif.errors import CaseError, DataError

# Display unit of each state (the units of case files) and of its time derivative.
STATE_UNITS = {"V": "m/s", "alpha": "deg", "beta": "deg", "phi": "deg", "theta": "deg", "psi": "deg",
               "p": "deg/s", "q": "deg/s", "r": "deg/s", "north": "m", "east": "m", "h": "m", "power": "percent"}
RATE_UNITS = {"V": "m/s^2", "alpha": "deg/s", "beta": "deg/s", "phi": "deg/s", "theta": "deg/s", "psi": "deg/s",
              "p": "deg/s^2", "q": "deg/s^2", "r": "deg/s^2", "north": "m/s", "east": "m/s", "h": "m/s",
              "power": "percent/s"}


def _factor(unit: str) -> float:
    return qty.parse_unit(unit)[0]


def _split(item: str, option: str) -> tuple[str, str]:
    if "=" not in item:
        raise CaseError("must be NAME=VALUE", key=option, value=item)
    k, v = item.split("=", 1)
    return k.strip(), v.strip()


def model_for(aircraft: str, constants: str = "exact", interpolation: str | None = None) -> FlightModel:
    try:
        return FlightModel(load(aircraft, interpolation=interpolation), constants=constants)
    except DataError as err:
        raise CaseError.wrap(err) from None


def _parse(items, flag: str, known, what: str, to_si) -> dict:
    """`K=V` items of one option as {K: value in SI}; an unknown K is a CaseError listing the known ones."""
    out = {}
    for item in items:
        k, v = _split(item, flag)
        if k not in known:
            raise CaseError(f"unknown {what} ({what}s: {', '.join(known)})", key=f"{flag} {k}", value=v)
        out[k] = to_si(k, v, f"{flag} {k}")
    return out


def parse_states(m: FlightModel, items) -> dict:
    return _parse(items, "--state", STATES, "state",
                  lambda k, v, key: _to_si(v, STATE_DIMS[k], STATE_UNITS[k] if k != "power" else "", key))


def parse_controls(m: FlightModel, items) -> dict:
    cs = m.d.controls
    return _parse(items, "--control", cs, "control",
                  lambda k, v, key: _to_si(v, cs[k].dim, cs[k].unit if cs[k].unit != "1" else "", key))


def parse_params(m: FlightModel, items) -> dict:
    return _parse(items, "--param", m.d.parameters, "parameter",
                  lambda k, v, key: _to_si(v, qty.DIMENSIONLESS, "", key))


def _to_si(text: str, dim, default_unit: str, key: str) -> float:
    try:
        return qty.to_si(text, dim, default_unit=default_unit, key=key)
    except DataError as err:
        raise CaseError.wrap(err) from None


def _state_unit(m: FlightModel, k: str) -> str:
    """Display unit of a state: the case-file unit, or a declared extra state's own unit."""
    return STATE_UNITS[k] if k in STATE_UNITS else m.d.states[k].unit


def _display_states(x: dict) -> dict:
    return {k: x[k] / _factor(STATE_UNITS[k]) if k != "power" else x[k] for k in STATES if k in x}


def _display_controls(m: FlightModel, c: dict) -> dict:
    return {k: v / m.d.controls[k].to_si for k, v in c.items()}


def _units_controls(m: FlightModel) -> dict:
    return {k: c.unit for k, c in m.d.controls.items()}


def run_rhs(aircraft: str, *, states=(), controls=(), params=(), altitude: str | None = None,
            order: int | None = None, constants: str = "exact", interpolation: str | None = None) -> dict:
    """The state derivative at the given state and controls, as a JSON-ready dict (display units, and
    `derivative_si` in SI/rad)."""
    m = model_for(aircraft, constants, interpolation)
    order = order or max(m.orders())
    if order not in m.orders():
        raise CaseError(f"must be one of {', '.join(map(str, m.orders()))} for this aircraft", key="--order",
                        value=order)
    xs = parse_states(m, states)
    c = m.controls(parse_controls(m, controls))
    p = m.params(parse_params(m, params))
    if altitude is not None:
        xs["h"] = _to_si(altitude, qty.LENGTH, "m", "--altitude")
    x = {k: 0.0 for k in STATES}
    x["V"] = m.d.condition["V"]
    x["h"] = m.d.condition["h"]
    x["power"] = m.engine.commanded_power(c[m.engine.control]) if m.engine.has_lag else 0.0
    names = m.state_names(order)
    if order in m.d.orders:     # a declared order: its held states, its extra states from their start values
        x.update(m.held_values(order))
        x.update({k: m.initial_extra(k, c) for k in names if k in m.d.states})
        held = [k for k in xs if k not in names and k in m.d.orders[order].held]
        if held:
            raise CaseError(f"order {order} holds {held[0]} at {m.d.orders[order].held[held[0]]:g} (SI)",
                            key=f"--state {held[0]}", value=xs[held[0]])
    x.update(xs)
    if order == 12 and "power" in xs:
        raise CaseError("order 12 holds the power at its commanded value", key="--state power", value=xs["power"])
    try:
        xd = m.rhs([x[k] for k in names], c, p, order=order)
    except DataError as err:
        raise CaseError.wrap(err) from None
    if order == 12:
        x.pop("power")
    xd = {k: float(np.real(v)) for k, v in zip(names, xd)}
    shown = _display_states(x)
    shown.update({k: x[k] / m.d.states[k].to_si for k in names if k in m.d.states})
    return {
        "aircraft": m.d.name, "order": order, "constants": m.constants,
        "states": shown, "state_units": {k: _state_unit(m, k) for k in names},
        "controls": _display_controls(m, c), "control_units": _units_controls(m),
        "params": dict(p),
        "derivative": {k: v / _factor(_state_unit(m, k)) if k != "power" else v for k, v in xd.items()},
        "derivative_units": {k: RATE_UNITS.get(k, f"{_state_unit(m, k)}/s") for k in names},
        "derivative_si": xd,
    }


TRIMMED = ("V", "alpha", "beta", "phi", "theta", "p", "q", "r", "power")


def run_trim(aircraft: str, *, speed: str, altitude: str, gamma: str = "0", turn_rate: str = "0",
             params=(), controls=(), constants: str = "exact", interpolation: str | None = None) -> dict:
    """Wings-level flight or a coordinated turn: states, controls, and the residual (the derivatives that a
    trim makes zero) as a JSON-ready dict in display units."""
    m = model_for(aircraft, constants, interpolation)
    V = _to_si(speed, qty.SPEED, "m/s", "--speed")
    h = _to_si(altitude, qty.LENGTH, "m", "--altitude")
    gam = _to_si(gamma, qty.ANGLE, "deg", "--gamma")
    tr = _to_si(turn_rate, qty.RATE, "deg/s", "--turn-rate")
    p = parse_params(m, params)
    c = parse_controls(m, controls)
    try:
        res = m.trim(V, h, gam, tr, params=p, controls=c)
    except DataError as err:
        raise CaseError.wrap(err) from None
    x = dict(res.states)
    if not m.engine.has_lag:
        x.pop("power")
    resid = {k: res.residual[k] for k in TRIMMED if k in x}
    resid_disp = {k: v / _factor(STATE_UNITS[k]) if k != "power" else v for k, v in resid.items()}
    return {
        "aircraft": m.d.name, "constants": m.constants,
        "condition": {"speed": V, "altitude": h, "gamma": gam / _factor("deg"), "turn_rate": tr / _factor("deg/s")},
        "params": m.params(p),
        "states": _display_states(x), "state_units": {k: STATE_UNITS[k] for k in x},
        "controls": _display_controls(m, res.controls), "control_units": _units_controls(m),
        "residual": resid_disp, "residual_units": {k: RATE_UNITS[k] for k in resid},
        "residual_max_si": max(abs(v) for v in resid.values()),
        "iterations": res.iterations, "notes": res.notes,
    }


def run_aircraft_list() -> list[dict]:
    """The installed aircraft: name, title, directory and provenance."""
    out = []
    for name in installed():
        try:
            d = load(name)
        except DataError as err:
            raise CaseError.wrap(err) from None
        out.append({"name": d.name, "title": d.title, "directory": str(d.path), "provenance": d.provenance})
    return out


def run_aircraft_info(aircraft: str, interpolation: str | None = None) -> str:
    """A description of one definition: mass, geometry, controls, engine, tables with their provenance."""
    m = model_for(aircraft, "exact", interpolation)
    d = m.d
    lb = []
    lb.append(f"aircraft {d.name}: {d.title}")
    lb.append(f"  directory   {d.path}")
    lb.append(f"  provenance  {d.provenance}")
    I = d.inertia
    lb.append(f"  mass        {d.mass:.6g} kg (weight {d.mass * d.g:.6g} N), g = {d.g:.6g} m/s^2")
    lb.append(f"  inertia     Ixx {I['Ixx']:.6g}, Iyy {I['Iyy']:.6g}, Izz {I['Izz']:.6g}, Ixz {I['Ixz']:.6g} kg*m^2")
    lb.append(f"  geometry    S {d.S:.6g} m^2, b {d.b:.6g} m, cbar {d.cbar:.6g} m")
    lb.append(f"  c.g.        tables about {d.cg_reference:g} cbar; parameter {d.cg_parameter} "
              f"(default {d.parameters[d.cg_parameter]:g} cbar, positive aft)")
    lb.append(f"  atmosphere  {d.atmosphere}")
    lb.append(f"  states      {', '.join(STATES)} (orders {', '.join(map(str, m.orders()))}; order 12 holds the "
              "power at its commanded value)")
    e = d.engine
    eng = (f"{e.model}, control {e.control}" + (f", thrust tables {', '.join(e.tables.values())}" if e.tables else "")
           + f", angular momentum {e.angular_momentum:.6g} kg*m^2/s")
    if e.deflection is not None or e.nozzle_x or e.nozzle_z:
        eng += (f", nozzle at x = {e.nozzle_x:.6g} m, z = {e.nozzle_z:.6g} m"
                + (f", deflected by {e.deflection}" if e.deflection else ""))
    lb.append(f"  engine      {eng}")
    for o, spec in sorted(d.orders.items()):
        held = ", ".join(f"{k} = {v / _factor(STATE_UNITS[k]):g} {STATE_UNITS[k]}" for k, v in spec.held.items())
        lb.append(f"  order {o:<5d} {', '.join(spec.states)}" + (f" (held: {held})" if held else ""))
    for name, st in d.states.items():
        tau = st.tau_param if st.tau_param else f"{st.tau:g} s"
        lb.append(f"  state       {name} ({st.unit}): first-order lag, tau {tau}"
                  + (f", replaces {st.replaces} in the build-up" if st.replaces else ""))
    lb.append("  controls")
    for c in d.controls.values():
        f = c.to_si
        rate = f", rate {c.rate / f:g} {c.unit}/s" if c.rate else ""
        role = f", {c.role}" if c.role else ""
        lb.append(f"    {c.name:10s} [{c.travel[0] / f:g}, {c.travel[1] / f:g}] {c.unit}{rate}{role}")
    lb.append(f"  build-up ({d.force_axes} axes): " + "; ".join(f"{k} {len(v)} terms" for k, v in d.coefficients.items()))
    lb.append("  tables")
    for name, s in d.table_specs.items():
        t = d.tables[name]
        axes = " x ".join(f"{a} ({a_.size})" for a, a_ in zip(s.axes, t.axes))
        lb.append(f"    {name:12s} {s.file}{'[' + s.column + ']' if s.column else ''}: {axes}; "
                  f"{'/'.join(sorted(set(s.interpolation)))}, extrapolate {'/'.join(sorted(set(s.extrapolate)))}")
        if s.provenance:
            lb.append(f"                 {s.provenance}")
    if d.rounded:
        lb.append("  rounded constants available (--constants rounded)")
    return "\n".join(lb)
