"""The `continue` run as a library call: case -> aircraft -> system -> start point -> branches -> HDF5 + plots."""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from f4bif.results import Branch
from f4bif.io.case import Case
from f4bif.errors import CaseError, DataError

log = logging.getLogger(__name__)

Progress = Callable[[str], None]


@dataclass
class RunResult:
    """What a continuation run produced (branches in internal units) and where it was written."""

    branches: list[Branch]
    h5_path: str | None
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)


def build_aircraft(case: Case):
    """`Aircraft.from_config` from the case's `model` section."""
    from f4bif.model import Aircraft
    try:
        return Aircraft.from_config(**case.model)
    except DataError as err:
        raise CaseError.wrap(err, file=case.path, prefix="model") from None


def build_schedules(case: Case) -> list:
    """The case's schedules as `f4bif.tailoring.Schedule` objects (file metadata such as start kept)."""
    from f4bif.tailoring.schedule import Schedule
    out = []
    for i, sc in enumerate(case.schedules):
        try:
            s = Schedule.load(sc.source, kind=sc.interpolation)
        except (ValueError, OSError) as err:
            raise CaseError(str(err), file=case.path, key=f"schedules[{i}]") from None
        if (s.state, s.control) != (sc.state, sc.control):
            raise CaseError(f"{sc.source} schedules {s.control}({s.state}), not {sc.control}({sc.state})",
                            file=case.path, key=f"schedules[{i}]")
        out.append(s)
    return out


def build_system(case: Case, ac: Any):
    """The `ODESystem` of the case: aircraft with the free control (times scale), schedules applied."""
    case.require("free_parameter", "continue")
    system = ac.as_system(free=case.free.name, controls=case.controls, scale=case.free.scale)
    if case.schedules:
        from f4bif.tailoring.scheduled import scheduled_system
        meta = dict(system.meta)
        system = scheduled_system(system, build_schedules(case))
        system.meta = {**meta, **system.meta}
    return system


def _vector(names, values: dict, default: np.ndarray, key: str, case: Case) -> np.ndarray:
    x = np.array(default, dtype=float)
    for k, v in values.items():
        if k not in names:
            raise CaseError(f"is not a state of this model (states: {', '.join(names)})", file=case.path,
                            key=f"{key}.{k}")
        x[list(names).index(k)] = v
    return x


def start_point(case: Case, ac: Any, system: Any) -> tuple[np.ndarray, np.ndarray]:
    """(x0, par0) in internal units. A trim request is solved here (raises TrimError with its message)."""
    case.require("start", "continue")
    par0 = np.array(system.meta.get("par0", [case.controls[n] for n in system.par_names]), dtype=float)
    ifree = system.par_index(case.free.name)
    st = case.start
    names = tuple(system.state_names)
    if st.kind == "from_result":
        from f4bif.io.hdf5 import read_results
        res = read_results(st.file)
        b = res.branch(st.branch) if st.branch is not None else (res.branches[0] if res.branches else None)
        if b is None:
            raise CaseError("the result file holds no branch", file=case.path, key="start.from_result.file")
        if not -b.n_points <= st.index < b.n_points:
            raise CaseError(f"branch {b.id} has {b.n_points} points", file=case.path,
                            key="start.from_result.index", value=st.index)
        if tuple(b.state_names) != names:
            raise CaseError(f"branch {b.id} has states {', '.join(b.state_names)}; this model has "
                            f"{', '.join(names)}", file=case.path, key="start.from_result.file")
        x0 = np.array(b.states[st.index], dtype=float)
        if b.parameter_name == case.free.name:
            par0[ifree] = float(b.parameter[st.index])
        return x0, par0
    alpha = st.state.get("alpha", 5.0 * np.pi / 180.0)
    u = par0.copy()
    u[ifree] *= case.free.scale
    default = ac.default_state(alpha=alpha, u=u) if hasattr(ac, "default_state") else np.zeros(system.n)
    key = "start.trim.guess" if st.kind == "trim" else "start.state"
    x0 = _vector(names, st.state, default, key, case)
    if st.kind == "trim" and not case.schedules and hasattr(ac, "trim"):
        x0 = np.asarray(ac.trim(u, x_guess=x0), dtype=float)
    return x0, par0


def _directions(case: Case) -> tuple[int, ...]:
    return {"both": (+1, -1), "forward": (+1,), "backward": (-1,)}[case.continuation["direction"]]


def run_continue(case: Case, *, output: str | None = None, plots: bool = True,
                 progress: Progress | None = None) -> RunResult:
    """Run `f4bif continue` for a validated case; writes the HDF5 result and the case's plots."""
    from f4bif.continuation.equilibria import continue_equilibrium
    say = progress or (lambda msg: None)
    case.require("free_parameter", "continue")
    case.require("start", "continue")
    t0 = time.perf_counter()
    timings: dict[str, float] = {}

    say("model")
    ac = build_aircraft(case)
    system = build_system(case, ac)
    say("start point")
    x0, par0 = start_point(case, ac, system)
    timings["setup_s"] = time.perf_counter() - t0
    options = case.continuation_options()

    say("continuation")
    t1 = time.perf_counter()
    main = continue_equilibrium(system, x0, par0, case.free.name, options, directions=_directions(case),
                                branch_id="0")
    branches = [main]
    timings["continuation_s"] = time.perf_counter() - t1
    if case.continuation["discover"]:
        say("branch discovery")
        t2 = time.perf_counter()
        branches = discover(system, main, options, case)
        timings["discovery_s"] = time.perf_counter() - t2
    for b in branches:
        b.label = case.continuation["labels"].get(b.id, b.label)
        b.options.setdefault("scale", case.free.scale)
    runtime = time.perf_counter() - t0
    log.info("%d branch(es), %d points in %.2f s", len(branches), sum(b.n_points for b in branches), runtime)

    say("writing results")
    from f4bif.io.hdf5 import write_results
    h5 = output or case.output_h5
    write_results(h5, branches=branches, case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "continue", "runtime_s": runtime,
                        "timings": timings})
    plot_paths = []
    if plots and case.plots:
        say("plots")
        from f4bif.plot.diagrams import save_diagram
        stem = os.path.splitext(h5)[0]
        for p in case.plots:
            path = p.get("file") or f"{stem}_{p['y']}_vs_{p['x']}.png"
            if not os.path.isabs(path) and p.get("file"):
                path = os.path.join(os.path.dirname(h5), path)
            plot_paths.append(save_diagram(path, branches, x=p["x"], y=[p["y"]], title=p.get("title")))
    return RunResult(branches, h5, plot_paths, time.perf_counter() - t0, timings)


# Seed box of branch discovery where the model leaves a state unbounded (display units: deg/s, deg, m/s).
DEFAULT_BOUNDS_DISPLAY = {"p": (-200.0, 200.0), "q": (-100.0, 100.0), "r": (-200.0, 200.0),
                          "alpha": (-90.0, 110.0), "beta": (-30.0, 30.0), "V": (20.0, 300.0),
                          "phi": (-180.0, 180.0), "theta": (-90.0, 90.0)}


def discovery_bounds(system: Any, given: dict[str, tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """Finite seed box: the case's bounds, else the model's, else DEFAULT_BOUNDS_DISPLAY; SAS states +-1."""
    from f4bif import units
    n = system.n
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    if system.state_bounds is not None:
        lo, hi = (np.array(b, float) for b in system.state_bounds)
    for i, name in enumerate(system.state_names):
        if name in given:
            lo[i], hi[i] = given[name]
            continue
        d = DEFAULT_BOUNDS_DISPLAY.get(name, (-1.0, 1.0))
        dlo, dhi = (float(units.from_display(name, v)) for v in d)
        lo[i] = max(lo[i], dlo) if np.isfinite(lo[i]) else dlo
        hi[i] = min(hi[i], dhi) if np.isfinite(hi[i]) else dhi
    return lo, hi


def discover(system: Any, main: Branch, options: Any, case: Case) -> list[Branch]:
    """The main branch, the branches switched to at its BPs, then all that `discover_branches` finds.

    Ids: '0' for the main branch, then '1', '2', ... in order of discovery (a mirror image keeps its
    original's number plus 'm').
    """
    from f4bif.continuation.discovery import discover_branches
    from f4bif.continuation.switching import SwitchError, switch_branch
    from f4bif.results import PointType
    d = case.continuation["discovery"]
    known = [main]
    if d["switch"]:
        for sp in main.special_points:
            if sp.type == PointType.BP:
                try:
                    known.append(switch_branch(system, main, sp, options, branch_id=f"s{len(known)}"))
                except SwitchError as err:
                    log.info("no branch switched to at %s (index %d): %s", sp.type.value, sp.index, err)
    par0 = np.array(system.meta["par0"], float)
    stats: dict = {}
    found = discover_branches(system, case.free.name, (case.free.min, case.free.max), options,
                              n_seeds=d["n_seeds"], n_par=d["n_par"], par0=par0,
                              bounds=discovery_bounds(system, d["bounds"]), known=known, seed=d["seed"],
                              mirrors=d["mirrors"], switch=d["switch"], max_branches=d["max_branches"],
                              dedup_tol=d["dedup_tol"], id_prefix="d", stats=stats)
    log.info("discovery: %s", stats)
    out = [main]
    new_id: dict[str, str] = {}
    for b in known[1:] + list(found):
        old = b.id
        if old.endswith("m") and old[:-1] in new_id:
            b.id = new_id[old[:-1]] + "m"
        else:
            b.id = str(len(new_id) + 1)
            new_id[old] = b.id
        b.options["discovery_id"] = old
        out.append(b)
    if out:
        main.options["discovery_stats"] = stats
    return out
