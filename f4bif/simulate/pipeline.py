"""The `simulate` run as a library call: case -> aircraft, schedules, initial state -> time history -> HDF5 + plots."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from f4bif.errors import CaseError
from f4bif.simulate.feedback import actuators_from_data, feedback_from_data
from f4bif.simulate.integrate import SimulationOptions, SimulationResult, simulate
from f4bif.simulate.programs import ControlPrograms, programs_from_data


@dataclass
class SimRunResult:
    result: SimulationResult
    x0: np.ndarray
    h5_path: str | None
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0


def _periodic_start(sec: dict, ac, case) -> tuple[np.ndarray, dict]:
    """State on a periodic orbit of a result file at the given phase; the orbit's parameter as a control."""
    from f4bif.io.hdf5 import read_results
    fp = sec["from_periodic"]
    res = read_results(fp["file"])
    if not res.periodic:
        raise CaseError("the result file holds no periodic branch", file=case.path, key="simulate.from_periodic.file")
    if fp.get("branch") is None:
        pb = res.periodic[0]
    else:
        hits = [b for b in res.periodic if fp["branch"] in (b.id, b.label)]
        if not hits:
            raise CaseError(f"no periodic branch {fp['branch']!r}; have {', '.join(b.id for b in res.periodic)}",
                            file=case.path, key="simulate.from_periodic.branch")
        pb = hits[0]
    i = fp["index"]
    if not -pb.n_points <= i < pb.n_points:
        raise CaseError(f"periodic branch {pb.id} has {pb.n_points} orbits", file=case.path,
                        key="simulate.from_periodic.index", value=i)
    if tuple(pb.state_names) != tuple(ac.state_names):
        raise CaseError(f"the orbits have states {', '.join(pb.state_names)}; this model has "
                        f"{', '.join(ac.state_names)}", file=case.path, key="simulate.from_periodic.file")
    mesh, prof = np.asarray(pb.mesh[i], float), np.asarray(pb.profiles[i], float)
    x0 = np.array([np.interp(fp["phase"], mesh, prof[:, k]) for k in range(prof.shape[1])])
    return x0, {pb.parameter_name: float(pb.parameter[i])}


def _equilibrium_start(st, ac, case) -> tuple[np.ndarray, dict]:
    from f4bif.io.hdf5 import read_results
    res = read_results(st.file)
    b = res.branch(st.branch) if st.branch is not None else (res.branches[0] if res.branches else None)
    if b is None:
        raise CaseError("the result file holds no branch", file=case.path, key="start.from_result.file")
    if not -b.n_points <= st.index < b.n_points:
        raise CaseError(f"branch {b.id} has {b.n_points} points", file=case.path, key="start.from_result.index",
                        value=st.index)
    if tuple(b.state_names) != tuple(ac.state_names):
        raise CaseError(f"branch {b.id} has states {', '.join(b.state_names)}; this model has "
                        f"{', '.join(ac.state_names)}", file=case.path, key="start.from_result.file")
    scale = float(b.options.get("scale", 1.0)) if isinstance(b.options, dict) else 1.0
    return np.array(b.states[st.index], float), {b.parameter_name: float(b.parameter[st.index]) * scale}


def initial_state(case, ac, schedules, u0: np.ndarray, sec: dict) -> tuple[np.ndarray, np.ndarray]:
    """(x0, u0) with u0 updated by a result point's parameter; a trim is solved with the schedules on."""
    from f4bif.model import CONTROL_NAMES
    u0 = np.array(u0, float)
    names = tuple(ac.state_names)
    if sec.get("from_periodic"):
        x0, par = _periodic_start(sec, ac, case)
    elif case.start.kind == "from_result":
        x0, par = _equilibrium_start(case.start, ac, case)
    else:
        st = case.start
        x0 = ac.default_state(alpha=st.state.get("alpha", 5.0 * np.pi / 180), u=u0)
        for k, v in st.state.items():
            if k not in names:
                raise CaseError(f"is not a state of this model (states: {', '.join(names)})", file=case.path,
                                key=f"start.state.{k}")
            x0[names.index(k)] = v
        par = {}
        if st.kind == "trim":
            from f4bif.model.trim import newton

            def g(z):
                u = np.broadcast_to(u0, z.shape[:-1] + (u0.size,))
                for s in schedules:
                    u = s.apply(z, u)
                return ac.f(z, u)
            x0 = newton(g, x0, names=names, what="simulate start trim (schedules applied)")
    for k, v in par.items():
        if k in CONTROL_NAMES:
            u0[list(CONTROL_NAMES).index(k)] = v
    for k, v in sec.get("perturb", {}).items():
        if k not in names:
            raise CaseError(f"is not a state of this model (states: {', '.join(names)})", file=case.path,
                            key=f"simulate.perturb.{k}")
        x0[names.index(k)] += v
    return x0, u0


def run_simulate(case, *, output: str | None = None, plots: bool = True, use_schedules: bool | None = None,
                 use_feedback: bool = True, progress: Callable[[str], None] | None = None,
                 group: str = "simulation", write: bool = True) -> SimRunResult:
    """Simulate the case's `simulate` section; write `group` of the result file and the plots.

    `use_schedules=False` and `use_feedback=False` give the same inputs on the original aircraft.
    """
    from f4bif.pipeline import build_aircraft, build_schedules
    say = progress or (lambda s: None)
    case.require("simulate", "simulate")
    sec = case.sections["simulate"]
    t_start = time.perf_counter()
    say("aircraft")
    ac = build_aircraft(case)
    on = sec["use_schedules"] if use_schedules is None else use_schedules
    schedules = [s.bind(ac.state_names, ac.control_names) for s in build_schedules(case)] if on else []
    u0 = np.array([case.controls[c] for c in ac.control_names], float)
    say("initial state")
    x0, u0 = initial_state(case, ac, schedules, u0, sec)
    progs = ControlPrograms(tuple(ac.control_names), tuple(u0), programs_from_data(sec["programs"]))
    say("integrate")
    res = simulate(ac, x0, progs, sec["t_span"], schedules=schedules,
                   feedback=feedback_from_data(sec["feedback"]) if use_feedback else (),
                   actuators=actuators_from_data(sec["actuators"]), options=SimulationOptions(**sec["options"]))
    runtime = time.perf_counter() - t_start
    h5 = output or case.output_h5
    if not write:
        return SimRunResult(res, x0, None, [], runtime)
    say("write")
    from f4bif.io.hdf5 import write_results
    from f4bif.simulate.store import simulation_group
    extra = {group: simulation_group(res)}
    extra[group]["@attrs"]["schedules"] = bool(schedules)
    extra[group]["@attrs"]["feedback"] = bool(use_feedback and sec["feedback"])
    write_results(h5, extra_groups=extra, case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "simulate", "runtime_s": runtime})
    paths = []
    if plots:
        say("plots")
        paths = save_plots(h5, res, sec["plots"], label=case.name)
    return SimRunResult(res, x0, h5, paths, runtime)


def save_plots(h5: str, res: SimulationResult, plot: dict, label: str = "") -> list[str]:
    from f4bif.plot.time_history import DEFAULT_SERIES, save_projection, save_time_history
    stem = os.path.splitext(h5)[0]
    series = plot.get("states") or [s for s in DEFAULT_SERIES if s in res.state_names or s in res.control_names]
    paths = [save_time_history(f"{stem}_time_history.png", [(label, res)], series)]
    if plot.get("equilibria"):
        from f4bif.io.hdf5 import read_results
        eq = read_results(plot["equilibria"])
        paths.append(save_projection(f"{stem}_{plot['y']}_vs_{plot['x']}.png", [(label, res)], eq.branches,
                                     plot["x"], plot["y"]))
    return paths
