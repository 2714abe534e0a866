"""Load a YAML case file, validate all of it before any numerics, and convert it to internal units (`Case`)."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np
import yaml

from f4bif import units
from f4bif import aircraft
from f4bif.continuation.options import ContinuationOptions
from f4bif.errors import CaseError, DataError
from f4bif.files import BoundedLoader, load_yaml, read_text
from f4bif.facts import (
    CONTROL_DEFAULTS,
    CONTROL_NAMES,
    CONTROL_TRAVEL,
    HELD_STATES,
    SAS_STATE_NAMES,
    STATE_NAMES,
)
from f4bif.io import schema_aircraft, schema_basins, schema_periodic, schema_simulate, schema_tailor
from f4bif.io.schedule_files import read_schedule
from f4bif.io.schema import Context, Spec, suggest
from f4bif.io.schema import Mapping as MappingSpec
from f4bif.io.sections import CORE_SECTIONS
from f4bif.results import PointType
from f4bif.tailoring.schedule import Schedule

# Sections beside the core ones: name -> (spec, convert or None). `convert(value, settings, ctx)` turns the
# validated value into the section's frozen dataclass (or raises `ctx.error(key, message, value)`).
_EXTRA_SECTIONS: dict[str, tuple[Spec, Callable | None]] = {
    "periodic": (schema_periodic.PERIODIC, schema_periodic.convert),
    "tailor": (schema_tailor.TAILOR, schema_tailor.convert),
    "simulate": (schema_simulate.SIMULATE, schema_simulate.convert),
    "basins": (schema_basins.BASINS, schema_basins.convert),
}


def register_section(name: str, spec: Spec, convert: Callable | None = None) -> None:
    """Add a top-level case-file section (an extension's own settings).

    `spec` validates it (see `f4bif.io.schema`); `convert(value, settings, ctx)`, if given, turns the
    validated value into whatever its engine wants (raise `ctx.error(key, message, value)` for bad
    combinations); the result lands in `Case.sections[name]`.
    """
    if name in CORE_SECTIONS:
        raise ValueError(f"section {name!r} is a core section")
    _EXTRA_SECTIONS[name] = (spec, convert)


class _Loader(BoundedLoader):
    """SafeLoader that also reads 1e-6 (no dot) as a float, as YAML 1.2 does, within the limits of
    `f4bif.files.load_yaml` (size, items per collection, depth, alias expansion)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


@dataclass(frozen=True)
class FreeParameter:
    name: str
    min: float       # internal units (parameter p; the control applied is scale * p)
    max: float
    start: float
    scale: float = 1.0


@dataclass(frozen=True)
class Start:
    kind: str                                  # trim | state | from_result
    state: dict[str, float] = field(default_factory=dict)   # internal units (explicit state or trim guess)
    file: str | None = None
    branch: str | None = None
    index: int = 0
    label: int | None = None                   # from_result: LAB of a special point (index then unused)
    condition: dict[str, float] = field(default_factory=dict)   # trim: V, gamma, theta, turn_rate (internal units)
    solve_for: tuple[str, ...] = ()            # trim: controls solved for the condition (default: free, thrust)
    trim: dict[str, float] = field(default_factory=dict)    # declarative aircraft: speed, gamma (SI, rad)


@dataclass(frozen=True)
class ScheduleEntry:
    """One entry of `schedules`: the schedule file, read once when the case is loaded."""

    control: str
    state: str
    interpolation: str | None   # None: the kind written in the schedule file (else cubic)
    source: str
    schedule: Schedule          # f4bif.tailoring.Schedule, internal units

    @property
    def x(self) -> np.ndarray:
        """State grid, internal units, strictly increasing."""
        return self.schedule.breakpoints

    @property
    def y(self) -> np.ndarray:
        """Control values, internal units."""
        return self.schedule.values


@dataclass(frozen=True)
class DiscoverySettings:
    """`continuation.discovery`: seeding and deduplication of branch discovery (bounds in internal units)."""

    n_seeds: int
    n_par: int
    seed: int
    max_branches: int
    mirrors: bool
    switch: bool
    dedup_tol: float
    bounds: dict[str, tuple[float, float]]


@dataclass(frozen=True)
class ContinuationSection:
    """`continuation`: the step settings as `ContinuationOptions` (p_min/p_max from the free parameter),
    the directions, discovery and branch labels."""

    options: ContinuationOptions
    direction: str                       # both | forward | backward
    discover: bool
    discovery: DiscoverySettings
    labels: dict[str, str]


@dataclass(frozen=True)
class Case:
    """A validated case. Controls, states and ranges are in internal units (rad, rad/s, SI);
    `settings` keeps the validated values as written (display units), with defaults filled in."""

    path: str | None
    text: str
    settings: dict[str, Any]
    model: dict[str, Any]                 # kwargs for Aircraft.from_config (internal units); for a
                                          # declarative aircraft: aircraft, definition, altitude, params,
                                          # order, constants (SI)
    controls: dict[str, float]            # all five controls (a declarative aircraft: all of its own)
    free: FreeParameter | None
    start: Start | None
    schedules: tuple[ScheduleEntry, ...]
    continuation: ContinuationSection
    output_h5: str
    plots: tuple[dict[str, str], ...]
    sections: dict[str, Any]

    @property
    def name(self) -> str:
        return self.settings.get("name") or (os.path.splitext(os.path.basename(self.path))[0]
                                              if self.path else "case")

    def require(self, section: str, command: str) -> None:
        """Raise a CaseError when `command` needs a section the case lacks."""
        if section not in self.settings:
            raise CaseError(f"is required by `f4bif {command}`", file=self.path, key=section)

    @property
    def declarative(self) -> bool:
        """True when `model.aircraft` names a declarative definition (f4bif/aircraft), not the F-4."""
        return "definition" in self.model

    @property
    def periodic(self):
        """The `periodic` section (`schema_periodic.PeriodicSection`), or None."""
        return self.sections.get("periodic")

    @property
    def tailor(self):
        """The `tailor` section (`schema_tailor.TailorSection`), or None."""
        return self.sections.get("tailor")

    @property
    def basins(self):
        """The `basins` section (`schema_basins.BasinsSection`), or None."""
        return self.sections.get("basins")

    @property
    def simulate(self):
        """The `simulate` section, or None."""
        return self.sections.get("simulate")


def _marks(node, path: str, out: dict, ctx_file: str | None) -> None:
    """Line/column of every key path, and a check for duplicate keys."""
    if isinstance(node, yaml.MappingNode):
        seen = set()
        for knode, vnode in node.value:
            key = knode.value
            sub = f"{path}.{key}" if path else str(key)
            if key in seen:
                line = knode.start_mark.line + 1
                raise CaseError("duplicate key", file=f"{ctx_file}:{line}" if ctx_file else f"line {line}",
                                key=sub)
            seen.add(key)
            out[sub] = (knode.start_mark.line + 1, knode.start_mark.column + 1)
            _marks(vnode, sub, out, ctx_file)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            sub = f"{path}[{i}]"
            out[sub] = (item.start_mark.line + 1, item.start_mark.column + 1)
            _marks(item, sub, out, ctx_file)


def parse_yaml(text: str, file: str | None = None) -> tuple[Any, dict]:
    """YAML text -> (data, key-path marks); syntax errors become a CaseError with line and column, and so do
    texts past the limits of `f4bif.files.load_yaml`."""
    try:
        data, node = load_yaml(text, file=file, loader=_Loader)
    except DataError as err:
        raise CaseError(err.message, file=file) from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown position"
        what = err.problem or err.context or "syntax error"
        raise CaseError(f"YAML syntax error at {where}: {what}", file=file) from None
    except yaml.YAMLError as err:
        raise CaseError(f"YAML error: {err}", file=file) from None
    marks: dict = {}
    if node is not None:
        _marks(node, "", marks, file)
    return data, marks


def load_case(path: str | os.PathLike) -> Case:
    """Read and validate a case file; every problem raises `CaseError` naming file, key and value."""
    path = os.fspath(path)
    try:
        text = read_text(path, what="case file")
    except FileNotFoundError:
        raise CaseError("case file not found", file=path) from None
    except DataError as err:
        raise CaseError(err.message, file=path) from None
    except OSError as err:
        raise CaseError(f"cannot read case file: {err}", file=path) from None
    return load_case_text(text, file=path, base_dir=os.path.dirname(os.path.abspath(path)))


def load_case_text(text: str, file: str | None = None, base_dir: str = ".") -> Case:
    """Validate case-file text; relative input paths are taken from `base_dir`."""
    data, marks = parse_yaml(text, file)
    ctx = Context(file=file, base_dir=base_dir, marks=marks)
    specs = dict(CORE_SECTIONS)
    specs.update({k: v[0] for k, v in _EXTRA_SECTIONS.items()})
    if data is None:
        raise CaseError("case file is empty", file=file)
    definition = _definition(data, ctx)
    if definition is not None:
        specs.update(schema_aircraft.specs(definition))
        settings = MappingSpec(specs).validate(data, "", ctx)
        return _build_declarative(settings, definition, text, file, ctx)
    settings = MappingSpec(specs).validate(data, "", ctx)
    return _build(settings, text, file, ctx)


def safe_stem(name: str) -> str:
    """`name` as a file stem: characters other than letters, digits, '_', '-', '+' and '.' become '_',
    leading dots go (so `name: ../../evil` cannot climb out of `output.dir`); 'case' if nothing is left."""
    stem = re.sub(r"[^A-Za-z0-9_+.-]", "_", name).lstrip(".")
    return stem[:120] or "case"


def _definition(data: Any, ctx: Context):
    """The declarative aircraft definition `model.aircraft` names (None for the F-4, `f4j`), read now so
    that the rest of the case validates against its controls and parameters."""
    model = data.get("model") if isinstance(data, dict) else None
    name = model.get("aircraft") if isinstance(model, dict) else None
    if name is None or name == "f4j" or not isinstance(name, str):
        return None
    where = name if os.path.isabs(name) or not os.path.exists(os.path.join(ctx.base_dir, name)) \
        else os.path.join(ctx.base_dir, name)
    interp = model.get("interpolation")
    try:
        d = aircraft.load(where, interpolation=interp if interp in schema_aircraft.KINDS else None)
    except DataError as err:
        if err.file:
            raise CaseError.wrap(err) from None
        raise ctx.error("model.aircraft", f"{err.message} (or f4j, the built-in F-4)", name) from None
    schema_aircraft.declare_units(d)
    return d


def _to_internal_states(d: Mapping[str, float]) -> dict[str, float]:
    return {k: float(units.from_display(k, v)) for k, v in d.items()}


def _build(s: dict, text: str, file: str | None, ctx: Context) -> Case:
    """The validated settings as a `Case`, section by section (internal units)."""
    model = _model_section(s["model"], ctx)
    order = model["order"]
    free, controls = _free_and_controls(s, ctx)
    start = _start_section(s.get("start"), order, ctx)
    schedules = _schedules_section(s["schedules"], free, ctx)
    cont = _continuation_section(s["continuation"], free, ctx)
    h5, plots = _output_section(s, file, free, order, ctx)
    sections = {}
    for name, (spec, convert) in _EXTRA_SECTIONS.items():
        if name in s:
            sections[name] = convert(s[name], s, ctx) if convert is not None else s[name]
    return Case(path=file, text=text, settings=s, model=model, controls=controls, free=free, start=start,
                schedules=schedules, continuation=cont, output_h5=h5, plots=plots, sections=sections)


def _build_declarative(s: dict, d, text: str, file: str | None, ctx: Context) -> Case:
    """The validated settings of a case on a declarative aircraft as a `Case` (SI units)."""
    m = s["model"]
    fm = aircraft.FlightModel(d, constants=m["constants"])
    order = 13 if m["power"] == "lag" and 13 in fm.orders() else 12
    h = m.get("altitude", d.condition["h"])
    lo, hi = fm.h_range
    if (lo is not None and h < lo) or (hi is not None and h > hi):
        raise ctx.error("model.altitude", f"is outside the atmosphere {d.atmosphere!r} [{lo}, {hi}] m", h)
    params = fm.params(m.get("params", {}))
    free, controls = _declarative_controls(s, d, params, ctx)
    model = {"aircraft": m["aircraft"], "definition": d, "altitude": float(h), "params": params,
             "order": order, "constants": m["constants"]}
    names = schema_aircraft.state_names(order)
    st = s.get("start")
    start = None
    if st is not None and "trim" in st:
        start = Start("trim", trim={"speed": st["trim"]["speed"], "gamma": np.radians(st["trim"]["gamma"])})
    elif st is not None and "state" in st:
        missing = [n for n in names if n not in st["state"]]
        if missing:
            raise ctx.error("start.state", f"needs every state of the model; missing {', '.join(missing)}")
        start = Start("state", _to_internal_states(st["state"]))
    elif st is not None:
        fr = st["from_result"]
        start = Start("from_result", file=fr["file"], branch=fr.get("branch"), index=fr["index"])
    schedules = _schedules_section(s["schedules"], free, ctx, layout=(names, tuple(d.controls)))
    cont = _continuation_section(s["continuation"], free, ctx)
    known = set(names) | set(d.controls) | set(d.parameters)
    h5, plots = _output_section(s, file, free, order, ctx, known=known)
    sections = {}
    for name, (spec, convert) in _EXTRA_SECTIONS.items():
        if name not in s:
            continue
        if name == "simulate":
            sections[name] = _declarative_simulate(s[name], s, ctx)
        elif name == "tailor":
            sections[name] = _declarative_tailor(s[name], s, d, ctx)
        else:
            sections[name] = convert(s[name], s, ctx) if convert is not None else s[name]
    return Case(path=file, text=text, settings=s, model=model, controls=controls, free=free, start=start,
                schedules=schedules, continuation=cont, output_h5=h5, plots=plots, sections=sections)


def _declarative_tailor(v: dict, s: dict, d, ctx: Context):
    """The `tailor` section of a declarative aircraft: as the F-4's, the travel defaulting to the larger
    end of the scheduled control's travel in the definition (its unit)."""
    c = d.controls[v["control"]]
    travel = v.get("travel", max(abs(t / c.to_si) for t in c.travel))
    return schema_tailor.convert({**v, "travel": travel}, s, ctx)


def _declarative_controls(s: dict, d, params: dict, ctx: Context) -> tuple[FreeParameter | None, dict]:
    """The free parameter and every control of the definition (SI), controls checked against their travel."""
    free_s = s.get("free_parameter")
    controls = {n: c.default for n, c in d.controls.items()}
    for name, v in s["controls"].items():
        c = d.controls[name]
        controls[name] = v * c.to_si
        if free_s is not None and free_s["name"] == name and free_s["beyond_travel"]:
            continue
        lo, hi = (t / c.to_si for t in c.travel)
        if not lo <= v <= hi:
            raise ctx.error(f"controls.{name}", f"is outside its travel {lo:g} ... {hi:g} {c.unit}", v)
    if free_s is None:
        return None, controls
    name, lo, hi = free_s["name"], free_s["min"], free_s["max"]
    if lo >= hi:
        raise ctx.error("free_parameter.max", f"must be > `free_parameter.min` ({lo:g})", hi)
    if name in d.controls:
        c = d.controls[name]
        f = c.to_si
        if not free_s["beyond_travel"]:
            tlo, thi = (t / f for t in c.travel)
            for key, v in (("min", lo), ("max", hi)):
                if not tlo <= v <= thi:
                    raise ctx.error(f"free_parameter.{key}", f"is outside the travel of {name} ({tlo:g} ... "
                                    f"{thi:g} {c.unit}; set beyond_travel: true to go past it)", v)
        start = free_s.get("start", controls[name] / f)
    else:
        f = 1.0
        start = free_s.get("start", params[name])
    if not lo <= start <= hi:
        raise ctx.error("free_parameter.start", f"must lie in [min, max] = [{lo:g}, {hi:g}]", start)
    if name in d.controls:
        controls[name] = start * f
    else:
        params[name] = start
    return FreeParameter(name, lo * f, hi * f, start * f, 1.0), controls


def _declarative_simulate(v: dict, s: dict, ctx: Context) -> schema_simulate.SimulateSection:
    """The `simulate` section of a declarative aircraft as the plain data `f4bif.runs.simulate` takes."""
    t0, t1 = v["t_start"], v["t_end"]
    if not t1 > t0:
        raise ctx.error("simulate.t_end", f"must be > simulate.t_start ({t0:g} s)", t1)
    if "start" not in s:
        raise ctx.error("simulate", "needs an initial condition: a `start` section (trim, state, from_result)")
    opts = dict(method=v["method"], rtol=v["rtol"], atol=v["atol"], sample_rate=v["sample_rate"])
    if "max_step" in v:
        opts["max_step"] = v["max_step"]
    return schema_simulate.SimulateSection(t_span=(t0, t1), options=opts, programs={}, feedback=[], actuators=[],
                                           use_schedules=bool(s["schedules"]), from_periodic=None,
                                           perturb=_to_internal_states(v.get("perturb") or {}),
                                           plots=dict(v.get("plots") or {}))


def _model_section(m: dict, ctx: Context) -> dict:
    """`model` as keyword arguments of `Aircraft.from_config` (fixed states in internal units)."""
    order = m["order"]
    fixed = m.get("fixed_states")
    if fixed is not None:
        for k in fixed:
            if k not in HELD_STATES[order]:
                allowed = ", ".join(HELD_STATES[order]) or "none"
                raise ctx.error(f"model.fixed_states.{k}", f"is not held fixed at order {order} "
                                f"(fixed states at this order: {allowed})")
    if "sas" in m and order != 10:
        raise ctx.error("model.sas", f"SAS gains need model.order 10, not {order}")
    out = dict(order=order, interpolation=m["interpolation"], aero_tables=m.get("aero_tables"),
               sas=dict(m["sas"]) if "sas" in m else None,
               fixed_states=_to_internal_states(fixed) if fixed is not None else None)
    if m.get("table_scale"):
        out["table_scale"] = dict(m["table_scale"])
    return out


def _free_and_controls(s: dict, ctx: Context) -> tuple[FreeParameter | None, dict[str, float]]:
    """The free parameter and all five controls (internal units), each checked against its travel."""
    free_s = s.get("free_parameter")
    controls_disp = dict(CONTROL_DEFAULTS)
    controls_disp.update(s["controls"])
    for name, v in s["controls"].items():
        lo, hi = CONTROL_TRAVEL[name]
        if free_s is not None and free_s["name"] == name and (free_s["scale"] != 1.0 or free_s["beyond_travel"]):
            continue
        if not lo <= v <= hi:
            raise ctx.error(f"controls.{name}", f"is outside its travel {lo:g} ... {hi:g}", v)
    free = None
    if free_s is not None:
        name, k = free_s["name"], free_s["scale"]
        lo, hi = free_s["min"], free_s["max"]
        if lo >= hi:
            raise ctx.error("free_parameter.max", f"must be > `free_parameter.min` ({lo:g})", hi)
        if k == 1.0 and not free_s["beyond_travel"]:
            tlo, thi = CONTROL_TRAVEL[name]
            for key, v in (("min", lo), ("max", hi)):
                if not tlo <= v <= thi:
                    raise ctx.error(f"free_parameter.{key}", f"is outside the travel of {name} "
                                    f"({tlo:g} ... {thi:g}; set beyond_travel: true or a scale to go past it)", v)
        start = free_s.get("start", controls_disp[name] / k)
        if not lo <= start <= hi:
            raise ctx.error("free_parameter.start", f"must lie in [min, max] = [{lo:g}, {hi:g}]", start)
        conv = lambda v: float(units.from_display(name, v))  # noqa: E731
        free = FreeParameter(name, conv(lo), conv(hi), conv(start), k)
        controls_disp[name] = start * k
    return free, {c: float(units.from_display(c, controls_disp[c])) for c in CONTROL_NAMES}


def _start_section(st: dict | None, order: int, ctx: Context) -> Start | None:
    """`start`: a trim request, an explicit state or a point of a result file."""
    if st is None:
        return None
    if "trim" in st:
        guess = dict(st["trim"].get("guess", {}))
        if "alpha_guess_deg" in st["trim"]:
            if "alpha" in guess:
                raise ctx.error("start.trim.guess.alpha", "alpha is given twice (also alpha_guess_deg)")
            guess["alpha"] = st["trim"]["alpha_guess_deg"]
        tr = st["trim"]
        if "gamma_deg" in tr and "theta_deg" in tr:
            raise ctx.error("start.trim.theta_deg", "give the flight-path angle (gamma_deg) or theta_deg, not both")
        if "solve_for" in tr and not any(k in tr for k in ("V", "gamma_deg", "theta_deg", "turn_rate_deg_s")):
            raise ctx.error("start.trim.solve_for", "needs a flight condition (V, gamma_deg, theta_deg or "
                            "turn_rate_deg_s)")
        if "turn_rate_deg_s" in tr and "theta_deg" in tr:
            raise ctx.error("start.trim.theta_deg", "a turn trim takes the flight-path angle (gamma_deg), not "
                            "theta_deg")
        cond = {}
        if "V" in tr:
            cond["V"] = float(tr["V"])
        if "gamma_deg" in tr:
            cond["gamma"] = float(np.radians(tr["gamma_deg"]))
        if "theta_deg" in tr:
            cond["theta"] = float(np.radians(tr["theta_deg"]))
        if "turn_rate_deg_s" in tr:
            cond["turn_rate"] = float(np.radians(tr["turn_rate_deg_s"]))
        return Start("trim", _to_internal_states(guess), condition=cond, solve_for=tuple(tr.get("solve_for", ())))
    if "state" in st:
        names = [n for n in STATE_NAMES if n not in HELD_STATES[order]]
        missing = [n for n in names if n not in st["state"]]
        if missing:
            raise ctx.error("start.state", f"order {order} needs every state; missing {', '.join(missing)}")
        extra = [n for n in st["state"] if n in HELD_STATES[order]]
        if extra:
            raise ctx.error(f"start.state.{extra[0]}", f"is held fixed at order {order}; "
                            "set it in model.fixed_states")
        return Start("state", _to_internal_states(st["state"]))
    fr = st["from_result"]
    if "label" in fr and ("branch" in fr or fr["index"] != 0):
        raise ctx.error("start.from_result.label", "names the point by itself: give label or branch/index, not both")
    return Start("from_result", file=fr["file"], branch=fr.get("branch"), index=fr["index"],
                 label=fr.get("label"))


def _schedules_section(entries: list, free: FreeParameter | None, ctx: Context,
                       layout: tuple | None = None) -> tuple[ScheduleEntry, ...]:
    """`schedules`: each file read once; one schedule per control, never the free parameter. `layout`:
    (state names, control names) of a declarative aircraft (default the F-4's)."""
    schedules = tuple(_load_schedule(sc, f"schedules[{i}]", ctx, layout) for i, sc in enumerate(entries))
    seen: dict[str, int] = {}
    for i, sc in enumerate(schedules):
        if sc.control in seen:
            raise ctx.error(f"schedules[{i}].control", f"is already scheduled by schedules[{seen[sc.control]}]",
                            sc.control)
        if free is not None and sc.control == free.name:
            raise ctx.error(f"schedules[{i}].control", "is the free parameter; it cannot also be scheduled",
                            sc.control)
        seen[sc.control] = i
    return schedules


def _output_section(s: dict, file: str | None, free: FreeParameter | None, order: int,
                    ctx: Context, known: set | None = None) -> tuple[str, tuple[dict[str, str], ...]]:
    """`output`: the HDF5 path and the plots (every axis a state or a control of this model)."""
    out = s["output"]
    stem = safe_stem(s.get("name") or (os.path.splitext(os.path.basename(file))[0] if file else "case"))
    h5 = out.get("h5") or os.path.join(out["dir"], f"{stem}.h5")
    if "plots" in out:
        plots = tuple(dict(p) for p in out["plots"])
    elif free is not None:
        plots = ({"x": free.name, "y": "alpha"},)
    else:
        plots = ()
    if known is None:
        known = set(STATE_NAMES) | set(CONTROL_NAMES) | (set(SAS_STATE_NAMES) if order == 10 else set())
    for i, p in enumerate(plots):
        for axis in ("x", "y"):
            if p[axis] not in known:
                raise ctx.error(f"output.plots[{i}].{axis}",
                                f"unknown variable{suggest(p[axis], sorted(known))}", p[axis])
    return h5, plots


def _continuation_section(c: dict, free: FreeParameter | None, ctx: Context) -> ContinuationSection:
    """The validated `continuation` mapping as a `ContinuationSection` (internal units)."""
    ads = abs(c["ds"])
    if c["ds_min"] > ads:
        raise ctx.error("continuation.ds_min", f"must be <= |`continuation.ds`| ({ads:g})", c["ds_min"])
    if c["ds_max"] < ads:
        raise ctx.error("continuation.ds_max", f"must be >= |`continuation.ds`| ({ads:g})", c["ds_max"])
    for k, (lo, hi) in c["discovery"].get("bounds", {}).items():
        if not lo < hi:
            raise ctx.error(f"continuation.discovery.bounds.{k}", "needs [lo, hi] with lo < hi", [lo, hi])
    if free is not None:
        span = max(abs(free.max - free.min), abs(free.min), abs(free.max))
        tiny = 64 * np.finfo(float).eps * span
        for k in ("ds", "ds_min"):
            if abs(c[k]) < tiny:
                raise ctx.error(f"continuation.{k}", f"is below the floating-point resolution of the parameter "
                                f"range ({tiny:.3g} in internal units); a step this small cannot move", c[k])
    d = c["discovery"]
    bounds = {k: (float(units.from_display(k, lo)), float(units.from_display(k, hi)))
              for k, (lo, hi) in d.get("bounds", {}).items()}
    discovery = DiscoverySettings(n_seeds=d["n_seeds"], n_par=d["n_par"], seed=d["seed"],
                                  max_branches=d["max_branches"], mirrors=d["mirrors"], switch=d["switch"],
                                  dedup_tol=d["dedup_tol"], bounds=bounds)
    kw = dict(ds=c["ds"], ds_min=c["ds_min"], ds_max=c["ds_max"], max_steps=c["max_steps"],
              newton_tol=c["newton_tol"], newton_max_iter=c["newton_max_iter"], locate_tol=c["locate_tol"],
              detect=frozenset(PointType(t) for t in c["detect"]), eigenvectors=c["eigenvectors"],
              sensitivities=c["sensitivities"])
    if free is not None:
        kw.update(p_min=free.min, p_max=free.max)
    try:
        options = ContinuationOptions(**kw)
    except ValueError as err:
        raise ctx.error("continuation", str(err)) from None
    return ContinuationSection(options=options, direction=c["direction"], discover=c["discover"],
                               discovery=discovery, labels=dict(c.get("labels", {})))


def _load_schedule(sc: dict, key: str, ctx: Context, layout: tuple | None = None) -> ScheduleEntry:
    """Read the schedule file of one `schedules` entry (the only time it is read)."""
    src_key = "table" if "table" in sc else "from_result"
    src = sc[src_key]
    state, control = sc["state"], sc["control"]
    try:
        schedule = read_schedule(src, kind=sc.get("interpolation"), columns=(state, control), layout=layout)
    except DataError as err:
        raise ctx.error(f"{key}.{src_key}", err.message) from None
    except (ValueError, OSError) as err:
        raise ctx.error(f"{key}.{src_key}", f"{src}: {err}") from None
    return ScheduleEntry(control, state, sc.get("interpolation"), src, schedule)
