"""The builder: a validated case -> aircraft, system, schedules and start point (internal units).

Errors of the model and the io readers (`DataError`) come back as `CaseError`s naming the case file and
the key, e.g. ``case.yaml: `model.sas.washout_tau`: must be positive``.
"""

from __future__ import annotations

import os
import sys
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from f4bif import aircraft
from f4bif.errors import CaseError, DataError
from f4bif.facts import CONTROL_NAMES, CONTROL_TRAVEL
from f4bif.io.case import Case
from f4bif.model import Aircraft
from f4bif.results import Branch, PeriodicBranch, SpecialPoint
from f4bif.units import to_display
from f4bif.tailoring.schedule import Schedule
from f4bif.tailoring.scheduled import scheduled_system

if TYPE_CHECKING:
    from f4bif.runs.declarative import DeclarativeAircraft

DIRECTIONS = {"both": (+1, -1), "forward": (+1,), "backward": (-1,)}


def build_aircraft(case: Case) -> Aircraft | DeclarativeAircraft:
    """`Aircraft.from_config` from the case's `model` section; for a declarative aircraft
    (`model.aircraft` a definition) its `FlightModel` with the case's altitude, parameters, controls and,
    for a trim start, the trim (`DeclarativeAircraft`)."""
    if case.declarative:
        return _declarative(case)
    try:
        return Aircraft.from_config(**case.model)
    except DataError as err:
        raise CaseError.wrap(err, file=case.path, prefix="model") from None
    except UnicodeDecodeError as err:
        raise CaseError(f"an aircraft data file is not UTF-8 text ({err.reason} at byte {err.start})",
                        file=case.path, key="model.aero_tables") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        what = getattr(err, "problem", None) or "syntax error"
        tables = case.model.get("aero_tables")
        raise CaseError(f"YAML error{where}: {what}", key=None if tables else "model.aero_tables",
                        file=os.path.join(tables, "aircraft.yaml") if tables else case.path) from None
    except CaseError as err:
        if err.file:
            raise
        raise CaseError(err.message, file=case.path, key=err.key, value=err.value,
                        has_value=err.has_value) from None


def is_declarative(ac) -> bool:
    """Whether `ac` is a declarative aircraft (its module is loaded by `_declarative`, which made it)."""
    mod = sys.modules.get("f4bif.runs.declarative")
    return mod is not None and isinstance(ac, mod.DeclarativeAircraft)


def _declarative(case: Case) -> DeclarativeAircraft:
    from f4bif.runs.declarative import DeclarativeAircraft  # deferred: the F-4's runs need no declarative model
    m = case.model
    try:
        fm = aircraft.FlightModel(m["definition"], constants=m["constants"])
        ac = DeclarativeAircraft(fm, h=m["altitude"], order=m["order"], params=dict(m["params"]),
                                 controls=dict(case.controls), free=case.free.name if case.free else None)
    except DataError as err:
        raise CaseError.wrap(err, file=case.path, prefix="model") from None
    if case.start is not None and case.start.kind == "trim":
        try:
            ac.trim(case.start.trim["speed"], case.start.trim["gamma"])
        except DataError as err:
            raise CaseError(err.message, file=case.path, key="start.trim", value=err.value,
                            has_value=err.has_value) from None
        if case.free is not None and not case.free.min <= ac.par0 <= case.free.max:
            raise CaseError(f"the trim puts {case.free.name} at {ac.display(case.free.name, ac.par0):.6g}, "
                            f"outside [free_parameter.min, free_parameter.max]", file=case.path,
                            key="start.trim", value=ac.display(case.free.name, ac.par0))
    return ac


def build_schedules(case: Case) -> list[Schedule]:
    """The case's schedules as `Schedule` objects (read when the case was loaded; file metadata such as
    the start kept)."""
    return [sc.schedule for sc in case.schedules]


def build_system(case: Case, ac: Aircraft, *, free: str | None = None, scale: float | None = None,
                 schedules: bool = True) -> Any:
    """The case's `ODESystem`: the aircraft with the free control (times its scale) and, unless
    `schedules=False`, the case's schedules applied. `free`/`scale` override the case's free parameter."""
    if free is None:
        case.require("free_parameter", "continue")
        free = case.free.name
    if is_declarative(ac):
        try:
            system = ac.system(free)
        except DataError as err:
            raise CaseError.wrap(err, file=case.path, prefix="free_parameter") from None
        schedules = build_schedules(case) if schedules else []
        return scheduled_system(system, schedules) if schedules else system
    if scale is None:
        scale = case.free.scale if case.free is not None and case.free.name == free else 1.0
    system = ac.as_system(free=free, controls=case.controls, scale=scale)
    schedules = build_schedules(case) if schedules else []
    return scheduled_system(system, schedules) if schedules else system


def system_for_branch(case: Case, branch: Branch) -> Any:
    """The case's aircraft system with the branch's parameter free (its scale kept), schedules applied."""
    ac = build_aircraft(case)
    if is_declarative(ac):
        return build_system(case, ac, free=branch.parameter_name)
    free = branch.parameter_name if branch.parameter_name in CONTROL_NAMES else "delta_stab"
    return build_system(case, ac, free=free, scale=branch.scale)


def directions(case: Case) -> tuple[int, ...]:
    """The continuation directions of the case (+1 forward, -1 backward)."""
    return DIRECTIONS[case.continuation.direction]


def result_branch(file: str, branch: str | None, index: int, state_names, *, case: Case, key: str) -> Branch:
    """Branch `branch` (default the first) of a result file, checked to hold point `index` and the states
    of this model; bad references are `CaseError`s at `key` (e.g. ``start.from_result``)."""
    from f4bif.io.hdf5 import read_results  # deferred: h5py, which checking a case does not need

    res = read_results(file)
    b = res.branch(branch) if branch is not None else (res.branches[0] if res.branches else None)
    if b is None:
        raise CaseError("the result file holds no branch", file=case.path, key=f"{key}.file")
    if not -b.n_points <= index < b.n_points:
        raise CaseError(f"branch {b.id} has {b.n_points} points", file=case.path, key=f"{key}.index", value=index)
    if tuple(b.state_names) != tuple(state_names):
        raise CaseError(f"branch {b.id} has states {', '.join(b.state_names)}; this model has "
                        f"{', '.join(state_names)}", file=case.path, key=f"{key}.file")
    return b


def labelled_points(res) -> list[tuple[Branch | PeriodicBranch, SpecialPoint]]:
    """Every special point of a result with its branch, in LAB order (LAB = position + 1), as `f4bif
    points` numbers them: the equilibrium branches first, then the periodic families, then the curves of
    cycle bifurcations, in file order."""
    return [(b, sp) for b in list(res.branches) + list(res.periodic) + list(res.cycle_curves)
            for sp in b.special_points]


def point_by_label(file: str, label: int, *, key: str, case_file: str | None = None,
                   periodic: bool = False) -> tuple[Branch | PeriodicBranch, SpecialPoint]:
    """(branch, special point) with LAB `label` of result `file`; a bad label is a `CaseError` at `key`.
    `periodic=False`: the point must lie on an equilibrium branch."""
    from f4bif.io.hdf5 import read_results  # deferred: h5py, which checking a case does not need

    res = read_results(file)
    pts = labelled_points(res)
    if not 1 <= label <= len(pts):
        raise CaseError(f"the result has special points with LAB 1..{len(pts)} (see `f4bif points {file}`)",
                        file=case_file, key=key, value=label)
    b, sp = pts[label - 1]
    if not isinstance(b, Branch) and not periodic:
        what = f"the periodic family {b.id}" if isinstance(b, PeriodicBranch) else f"the {b.kind} {b.id}"
        raise CaseError(f"LAB {label} is a {sp.type.value} point of {what}; this needs a point "
                        "of an equilibrium branch", file=case_file, key=key, value=label)
    return b, sp


def from_result_start(case: Case, state_names, key: str = "start.from_result") -> tuple[np.ndarray, Branch, float]:
    """(state, branch, parameter value) of the case's `start.from_result` point: the special point with
    LAB `label`, or point `index` of branch `branch` (internal units; the parameter as stored, unscaled)."""
    st = case.start
    if st.label is not None:
        b, sp = point_by_label(st.file, st.label, key=f"{key}.label", case_file=case.path)
        if tuple(b.state_names) != tuple(state_names):
            raise CaseError(f"branch {b.id} has states {', '.join(b.state_names)}; this model has "
                            f"{', '.join(state_names)}", file=case.path, key=f"{key}.file")
        return np.array(sp.state, dtype=float), b, float(b.parameter[sp.index])
    b = result_branch(st.file, st.branch, st.index, state_names, case=case, key=key)
    return np.array(b.states[st.index], dtype=float), b, float(b.parameter[st.index])


def set_states(names, values: dict, x: np.ndarray, key: str, case: Case) -> np.ndarray:
    """x with the named states set from `values`; a name that is not a state is a `CaseError` at key.name."""
    x = np.array(x, dtype=float)
    for k, v in values.items():
        if k not in names:
            raise CaseError(f"is not a state of this model (states: {', '.join(names)})", file=case.path,
                            key=f"{key}.{k}")
        x[list(names).index(k)] = v
    return x


def start_point(case: Case, ac: Aircraft, system: Any) -> tuple[np.ndarray, np.ndarray]:
    """(x0, par0) in internal units. A trim request is solved here (raises TrimError with its message)."""
    case.require("start", "continue")
    if is_declarative(ac):
        return _declarative_start(case, ac, system)
    par0 = np.array(system.meta.get("par0", [case.controls[n] for n in system.par_names]), dtype=float)
    ifree = system.par_index(case.free.name)
    st = case.start
    names = tuple(system.state_names)
    if st.kind == "from_result":
        x0, b, p = from_result_start(case, names)
        if b.parameter_name == case.free.name:
            par0[ifree] = p
        return x0, par0
    alpha = st.state.get("alpha", 5.0 * np.pi / 180.0)
    u = par0.copy()
    u[ifree] *= case.free.scale
    # A stand-in aircraft (a user's own model object) may lack the F-4's default state and trim.
    default = ac.default_state(alpha=alpha, u=u) if hasattr(ac, "default_state") else np.zeros(system.n)
    key = "start.trim.guess" if st.kind == "trim" else "start.state"
    x0 = set_states(names, st.state, default, key, case)
    if st.kind == "trim" and st.condition:
        return condition_trim(case, ac, system, u, par0, x0)
    if st.kind == "trim" and not case.schedules and hasattr(ac, "trim"):
        # the case's guess first, exactly as a plain trim; other starts only when it fails (the F-4 model;
        # a stand-in model's own trim is called as it is)
        kw = {"search": True} if isinstance(ac, Aircraft) else {}
        x0 = np.asarray(ac.trim(u, x_guess=x0, **kw), dtype=float)
    return x0, par0


def condition_trim(case: Case, ac: Aircraft, system: Any, u: np.ndarray, par0: np.ndarray,
                   guess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The trim at the flight condition of `start.trim` (V, gamma_deg, theta_deg; with turn_rate_deg_s a
    coordinated turn, `Aircraft.trim_turn`), solving the controls of `start.trim.solve_for` (default: the
    free parameter, then thrust; in a turn delta_a and delta_r first). A solved control other than the
    free parameter becomes that control's value for the whole run: it is written into par0 and into
    system.meta['par0'] (which branch discovery starts from)."""
    st = case.start
    if case.schedules:
        raise CaseError("a trim at a stated flight condition needs a case without schedules", file=case.path,
                        key="start.trim")
    free = case.free.name
    turn = "turn_rate" in st.condition
    lateral = ("delta_a", "delta_r") if turn else ()
    unknowns = st.solve_for or tuple(dict.fromkeys(lateral + (free, "thrust", "delta_stab")))
    names = list(system.state_names)
    a0 = float(guess[names.index("alpha")]) if "alpha" in st.state else None
    try:
        if turn:
            cond = st.condition
            x, uu, solved = ac.trim_turn(u, V=cond.get("V"), gamma=cond.get("gamma"), turn_rate=cond["turn_rate"],
                                         unknowns=unknowns, alpha_guess=a0)
        else:
            x, uu, solved = ac.trim_condition(u, unknowns=unknowns, alpha_guess=a0, **st.condition)
    except DataError as err:
        raise CaseError.wrap(err, file=case.path, prefix="start.trim") from None
    for c in (c for c in solved if c != free):      # the free parameter is checked against min ... max
        lo, hi = CONTROL_TRAVEL[c]
        v = float(to_display(c, uu[CONTROL_NAMES.index(c)]))
        if not lo <= v <= hi:
            raise CaseError(f"the trim needs {c} = {v:.5g}, outside its travel {lo:g} ... {hi:g}",
                            file=case.path, key="start.trim")
    par0 = par0.copy()
    meta_par0 = system.meta.get("par0")
    for c in solved:
        j = system.par_index(c)
        par0[j] = uu[CONTROL_NAMES.index(c)] / (case.free.scale if c == free else 1.0)
        if c != free and meta_par0 is not None:
            meta_par0[j] = par0[j]
    if free in solved:
        p = par0[system.par_index(free)]
        if not case.free.min <= p <= case.free.max:
            raise CaseError(f"the trim puts {free} at {to_display(free, p * case.free.scale):.5g}, outside "
                            "free_parameter.min ... max", file=case.path, key="start.trim")
    return x, par0


def _declarative_start(case: Case, ac: DeclarativeAircraft, system: Any) -> tuple[np.ndarray, np.ndarray]:
    """(x0, par0) of a declarative aircraft: its trim, an explicit state or a result point."""
    st = case.start
    names = tuple(system.state_names)
    par0 = np.array(system.meta["par0"], dtype=float)
    if st.kind == "from_result":
        b = result_branch(st.file, st.branch, st.index, names, case=case, key="start.from_result")
        if b.parameter_name == case.free.name:
            par0[0] = float(b.parameter[st.index])
        return np.array(b.states[st.index], dtype=float), par0
    if st.kind == "trim":
        return ac.x_trim.copy(), par0
    return np.array([st.state[n] for n in names], dtype=float), par0


def label_branch(b, case: Case, scale: float | None = None) -> None:
    """The case's label for the branch (`continuation.labels`) and the scale of its parameter."""
    b.label = case.continuation.labels.get(b.id, b.label)
    b.options.setdefault("scale", case.free.scale if scale is None else scale)


def trim(case: Case, u: np.ndarray, x_guess: np.ndarray) -> np.ndarray:
    """The trim of the case's aircraft at controls `u` (internal units) from `x_guess`."""
    return np.asarray(build_aircraft(case).trim(u, x_guess=x_guess), dtype=float)


def table_meta(ac) -> dict:
    """/meta attributes naming the aerodynamic tables used: coefficient -> SHA-256 of its file, the
    coefficients taken from the shipped set and the scaled ones (empty for a stand-in model)."""
    t = getattr(getattr(ac, "aero", None), "tables", None)
    if t is None or not getattr(t, "files", None):
        return {}
    return {"table_sha256": t.sha256(), "table_source": t.source, "table_fallbacks": list(t.fallbacks),
            "table_scale": dict(t.scale)}
