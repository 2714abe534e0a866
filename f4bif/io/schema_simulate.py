"""The `simulate:` case-file section: time span, integrator, control programs, feedback laws, actuators, start.

Validation and conversion only: the section becomes plain data in internal units (dicts, lists, numbers),
which the run layer hands to `f4bif.simulate` (`programs_from_data`, `feedback_from_data`,
`actuators_from_data`, `SimulationOptions(**options)`). The names below are the case-file vocabulary;
tests/test_simulate_cli.py checks that they match what the integrator accepts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from f4bif import units
from f4bif.facts import CONTROL_DEFAULTS, CONTROL_NAMES, CONTROL_TRAVEL, STATE_NAMES
from f4bif.io.schema import List, Mapping, Path, Scalar
from f4bif.io.sections import StateMapping

METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")     # scipy solve_ivp methods
PROGRAM_KINDS = ("constant", "step", "ramp", "pulse", "doublet", "table")
ADDITIVE_KINDS = ("pulse", "doublet")     # ride on the level of the control's other programs
OPS = (">=", ">", "<=", "<")

_NUM = lambda **kw: Scalar(float, **kw)  # noqa: E731

PROGRAM = Mapping({
    "control": Scalar(str, choices=CONTROL_NAMES, required=True),
    "constant": _NUM(doc="value (display units)"),
    "step": Mapping({"t": _NUM(min=0.0, required=True, unit="s"), "to": _NUM(required=True),
                     "from": _NUM(doc="value before t (default: the `controls` value)")}),
    "ramp": Mapping({"t0": _NUM(min=0.0, required=True, unit="s"), "t1": _NUM(min=0.0, required=True, unit="s"),
                     "to": _NUM(required=True), "from": _NUM(doc="default: the `controls` value")}),
    "pulse": Mapping({"t": _NUM(min=0.0, required=True, unit="s"), "duration": _NUM(positive=True, required=True),
                      "amplitude": _NUM(required=True)}),
    "doublet": Mapping({"t": _NUM(min=0.0, required=True, unit="s"),
                        "half_width": _NUM(positive=True, required=True), "amplitude": _NUM(required=True)}),
    "table": Mapping({"t": List(_NUM(min=0.0), min_len=1, required=True),
                      "values": List(_NUM(), min_len=1, required=True)}),
}, one_of=[PROGRAM_KINDS])

CONDITION = Mapping({
    "state": Scalar(str, choices=STATE_NAMES, required=True),
    "op": Scalar(str, choices=OPS, default=">="),
    "value": _NUM(required=True, doc="threshold (display units)"),
    "latch": Scalar(bool, default=True, doc="stay engaged once the condition has held"),
})

FEEDBACK = Mapping({
    "control": Scalar(str, choices=CONTROL_NAMES, required=True),
    "state": Scalar(str, choices=STATE_NAMES, required=True),
    "gain": _NUM(required=True, doc="control per state, display units (e.g. deg per deg/s)"),
    "reference": _NUM(default=0.0, doc="state value subtracted (display units)"),
    "when": CONDITION,
})

ACTUATOR = Mapping({
    "control": Scalar(str, choices=CONTROL_NAMES, required=True),
    "min": _NUM(doc="position limit (display units; default the control's travel)"),
    "max": _NUM(doc="position limit (display units; default the control's travel)"),
    "rate": _NUM(positive=True, doc="rate limit, display units per second (deg/s)"),
    "tau": _NUM(positive=True, doc="first-order lag time constant (s); default 0.05 s with a rate limit"),
})

FROM_PERIODIC = Mapping({
    "file": Path(suffixes=(".h5", ".hdf5"), required=True),
    "branch": Scalar(str, doc="periodic branch id (default: the first)"),
    "index": Scalar(int, default=0, doc="orbit on the family (negative counts from the end)"),
    "phase": _NUM(min=0.0, max=1.0, default=0.0, doc="point on the orbit, fraction of the period"),
})

PLOT = Mapping({
    "states": List(Scalar(str), doc="series against time (default alpha, beta, p, q, V, phi and the controls)"),
    "equilibria": Path(suffixes=(".h5", ".hdf5"), doc="equilibrium result to draw the trajectory over"),
    "x": Scalar(str, choices=CONTROL_NAMES, default="delta_stab"),
    "y": Scalar(str, choices=STATE_NAMES, default="alpha"),
})

SIMULATE = Mapping({
    "t_end": _NUM(positive=True, required=True, unit="s"),
    "t_start": _NUM(min=0.0, default=0.0, unit="s"),
    "method": Scalar(str, choices=METHODS, default="DOP853"),
    "rtol": _NUM(positive=True, max=0.1, default=1e-8),
    "atol": _NUM(positive=True, max=1.0, default=1e-10),
    "max_step": _NUM(positive=True, unit="s"),
    "sample_rate": _NUM(positive=True, default=50.0, unit="Hz"),
    "range_margin": _NUM(min=0.0, max=10.0, default=0.1, unit="deg",
                         doc="the run stops this far inside the aerodynamic tables' alpha/beta range"),
    "from_periodic": FROM_PERIODIC,
    "perturb": StateMapping(allow_extra=False),
    "programs": List(PROGRAM, default=list),
    "feedback": List(FEEDBACK, default=list),
    "actuators": List(ACTUATOR, default=list),
    "schedules": Scalar(bool, default=True, doc="apply the case's `schedules` (false: the same run without)"),
    "plots": PLOT,
}, default=None)


def _cv(name, v):
    return float(units.from_display(name, v))


def _program(p: dict, key: str, base: float, ctx) -> dict:
    """One program as plain data: its kind and the fields of that program type (internal units)."""
    c = p["control"]
    if "constant" in p:
        return {"kind": "constant", "level": _cv(c, p["constant"])}
    if "step" in p:
        s = p["step"]
        return {"kind": "step", "t0": s["t"], "before": _cv(c, s.get("from", base)), "after": _cv(c, s["to"])}
    if "ramp" in p:
        r = p["ramp"]
        if not r["t1"] > r["t0"]:
            raise ctx.error(f"{key}.ramp.t1", f"must be > {key}.ramp.t0 ({r['t0']:g} s)", r["t1"])
        return {"kind": "ramp", "t0": r["t0"], "t1": r["t1"], "start": _cv(c, r.get("from", base)),
                "end": _cv(c, r["to"])}
    if "pulse" in p:
        s = p["pulse"]
        return {"kind": "pulse", "t0": s["t"], "duration": s["duration"], "amplitude": _cv(c, s["amplitude"])}
    if "doublet" in p:
        s = p["doublet"]
        return {"kind": "doublet", "t0": s["t"], "half_width": s["half_width"], "amplitude": _cv(c, s["amplitude"])}
    tab = p["table"]
    if len(tab["t"]) != len(tab["values"]):
        raise ctx.error(f"{key}.table.values", f"has {len(tab['values'])} values for {len(tab['t'])} times")
    for i in range(1, len(tab["t"])):
        if not tab["t"][i] > tab["t"][i - 1]:
            raise ctx.error(f"{key}.table.t[{i}]", f"times must increase ({tab['t'][i - 1]:g} is followed "
                            f"by {tab['t'][i]:g})", tab["t"][i])
    return {"kind": "table", "times": tuple(tab["t"]), "values": tuple(_cv(c, v) for v in tab["values"])}


def _programs(value: dict, settings: dict, ctx) -> dict[str, list[dict]]:
    """{control: [program, ...]}; additive programs alone on a control ride on its `controls` value."""
    controls = dict(settings.get("controls") or {})
    base = {c: controls.get(c, CONTROL_DEFAULTS[c]) for c in CONTROL_NAMES}
    progs: dict[str, list[dict]] = {}
    for i, p in enumerate(value["programs"]):
        key = f"simulate.programs[{i}]"
        c = p["control"]
        if c in progs and ("constant" in p or any(q["kind"] == "constant" for q in progs[c])):
            raise ctx.error(f"{key}.control", "a constant program cannot be combined with another program "
                            "on the same control", c)
        progs.setdefault(c, []).append(_program(p, key, base[c], ctx))
    for c, lst in progs.items():
        if all(q["kind"] in ADDITIVE_KINDS for q in lst):
            lst.insert(0, {"kind": "constant", "level": _cv(c, base[c])})
    return progs


def _feedback(value: dict) -> list[dict]:
    """Feedback laws: gains and references from display to internal units."""
    out = []
    for f in value["feedback"]:
        st, c = f["state"], f["control"]
        # gain in display units (control per state) -> internal
        k_disp = units.UNITS.get(c, ("", 1.0))[1] / units.UNITS.get(st, ("", 1.0))[1]
        when = None
        if "when" in f:
            w = f["when"]
            when = {"variable": w["state"], "op": w["op"], "threshold": _cv(w["state"], w["value"]),
                    "latch": w["latch"]}
        out.append({"control": c, "variable": st, "gain": f["gain"] / k_disp, "reference": _cv(st, f["reference"]),
                    "when": when})
    return out


def _actuators(value: dict, ctx) -> list[dict]:
    """Actuators: one per control, limits defaulting to the control's travel, internal units."""
    out, seen = [], {}
    for i, a in enumerate(value["actuators"]):
        key = f"simulate.actuators[{i}]"
        c = a["control"]
        if c in seen:
            raise ctx.error(f"{key}.control", f"already has an actuator (simulate.actuators[{seen[c]}])", c)
        seen[c] = i
        lo_d, hi_d = a.get("min", CONTROL_TRAVEL[c][0]), a.get("max", CONTROL_TRAVEL[c][1])
        if not lo_d < hi_d:
            raise ctx.error(f"{key}.max", f"must be > {key}.min ({lo_d:g})", hi_d)
        rate = _cv(c, a["rate"]) if "rate" in a else math.inf
        out.append({"control": c, "lo": _cv(c, lo_d), "hi": _cv(c, hi_d), "rate": rate, "tau": a.get("tau")})
    return out


@dataclass(frozen=True)
class SimulateSection:
    """`simulate`: a time history's span, integrator options, control programmes, feedback laws and
    actuators (plain data in internal units, which `f4bif.simulate` turns into its engine objects), the
    initial condition's variants and the plots."""

    t_span: tuple[float, float]
    options: dict                       # keyword arguments of SimulationOptions
    programs: dict                      # control -> [programme as a mapping]
    feedback: list                      # feedback laws as mappings
    actuators: list                     # actuators as mappings
    use_schedules: bool
    from_periodic: dict | None          # {file, branch, index, phase}
    perturb: dict                       # state -> offset added to the initial state
    plots: dict                         # {states, equilibria, x, y}


def convert(value: dict, settings: dict, ctx) -> SimulateSection:
    """Plain data in internal units: time span, options, programs per control, feedback laws, actuators."""
    t0, t1 = value["t_start"], value["t_end"]
    if not t1 > t0:
        raise ctx.error("simulate.t_end", f"must be > simulate.t_start ({t0:g} s)", t1)
    programs = _programs(value, settings, ctx)
    feedback = _feedback(value)
    actuators = _actuators(value, ctx)
    if "from_periodic" in value and "start" in settings:
        raise ctx.error("simulate.from_periodic", "give either the `start` section or simulate.from_periodic")
    if "from_periodic" not in value and "start" not in settings:
        raise ctx.error("simulate", "needs an initial condition: a `start` section (trim, state, from_result) "
                        "or simulate.from_periodic")
    opts = dict(method=value["method"], rtol=value["rtol"], atol=value["atol"],
                sample_rate=value["sample_rate"], range_margin=_cv("alpha", value["range_margin"]))
    if "max_step" in value:
        opts["max_step"] = value["max_step"]
    plots = dict(value.get("plots") or {})
    plots.setdefault("x", "delta_stab")
    plots.setdefault("y", "alpha")
    return SimulateSection(t_span=(t0, t1), options=opts, programs=programs, feedback=feedback,
                           actuators=actuators, use_schedules=value["schedules"],
                           from_periodic=dict(value["from_periodic"]) if "from_periodic" in value else None,
                           perturb={k: _cv(k, v) for k, v in (value.get("perturb") or {}).items()}, plots=plots)
