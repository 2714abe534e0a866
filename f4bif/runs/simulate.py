"""`f4bif simulate`: case -> aircraft, schedules, initial state -> time history -> HDF5 + plots."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from f4bif.errors import CaseError, stop_words
from f4bif.io.case import Case
from f4bif.io.hdf5 import read_results, write_results
from f4bif.io.schema_simulate import SimulateSection
from f4bif.model.trim import newton
from f4bif.plot.time_history import DEFAULT_SERIES, save_projection, save_time_history
from f4bif.runs import build
from f4bif.runs.common import Progress, ShortRepr, incomplete_meta, say_nothing, step_progress
from f4bif.runs.declarative import DeclarativeAircraft
from f4bif.simulate.feedback import actuators_from_data, feedback_from_data
from f4bif.simulate.integrate import SimulationOptions, SimulationResult, simulate
from f4bif.simulate.metrics import departure, transition
from f4bif.simulate.programs import ControlPrograms, programs_from_data
from f4bif.simulate.store import simulation_group


@dataclass(repr=False)
class SimulateResult(ShortRepr):
    result: SimulationResult
    x0: np.ndarray
    h5_path: str | None
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    tables: dict = field(default_factory=dict)     # the /meta entries naming the tables (build.table_meta)

    def _summary(self) -> str:
        r = self.result
        return (f"t = {r.t[0]:g} .. {r.t[-1]:g} s, {r.t.size} samples, {r.message or 'end reached'}, "
                f"h5={self.h5_path!r}, {self.runtime_s:.2f} s")


def _periodic_start(sec: SimulateSection, ac, case: Case) -> tuple[np.ndarray, dict]:
    """State on a periodic orbit of a result file at the given phase; the orbit's parameter as a control."""
    fp = sec.from_periodic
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


def _equilibrium_start(st, ac, case: Case) -> tuple[np.ndarray, dict]:
    x0, b, p = build.from_result_start(case, ac.state_names)
    return x0, {b.parameter_name: p * b.scale}


def _trimmed(ac, schedules, u0: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """The equilibrium near x0 with the schedules applied to the controls."""
    def g(z):
        u = np.broadcast_to(u0, z.shape[:-1] + (u0.size,))
        for s in schedules:
            u = s.apply(z, u)
        return ac.f(z, u)
    return newton(g, x0, names=tuple(ac.state_names), what="simulate start trim (schedules applied)")


def initial_state(case: Case, ac, schedules, u0: np.ndarray, sec: SimulateSection) -> tuple[np.ndarray, np.ndarray]:
    """(x0, u0) with u0 updated by a result point's parameter; a trim is solved with the schedules on."""
    u0 = np.array(u0, float)
    names = tuple(ac.state_names)
    if sec.from_periodic:
        x0, par = _periodic_start(sec, ac, case)
    elif case.start.kind == "from_result":
        x0, par = _equilibrium_start(case.start, ac, case)
    elif isinstance(ac, DeclarativeAircraft):
        x0 = ac.x_trim.copy() if case.start.kind == "trim" else \
            np.array([case.start.state[n] for n in names], dtype=float)
        par = {}
    else:
        st = case.start
        x0 = build.set_states(names, st.state, ac.default_state(alpha=st.state.get("alpha", 5.0 * np.pi / 180),
                                                                u=u0), "start.state", case)
        par = {}
        if st.kind == "trim":
            x0 = _trimmed(ac, schedules, u0, x0)
    for k, v in par.items():
        if k in ac.control_names:
            u0[list(ac.control_names).index(k)] = v
    for k, v in sec.perturb.items():
        if k not in names:
            raise CaseError(f"is not a state of this model (states: {', '.join(names)})", file=case.path,
                            key=f"simulate.perturb.{k}")
        x0[names.index(k)] += v
    return x0, u0


def run_simulate(case: Case, *, output: str | None = None, plots: bool = True, use_schedules: bool | None = None,
                 use_feedback: bool = True, progress: Progress | None = None,
                 group: str = "simulation", write: bool = True) -> SimulateResult:
    """Simulate the case's `simulate` section; write `group` of the result file and the plots.

    `use_schedules=False` and `use_feedback=False` give the same inputs on the original aircraft.
    """
    say = progress or say_nothing
    case.require("simulate", "simulate")
    sec = case.simulate
    t_start = time.perf_counter()
    say("aircraft")
    ac = build.build_aircraft(case)
    on = sec.use_schedules if use_schedules is None else use_schedules
    schedules = [s.bind(ac.state_names, ac.control_names) for s in build.build_schedules(case)] if on else []
    controls = ac.controls_si if isinstance(ac, DeclarativeAircraft) else case.controls
    u0 = np.array([controls[c] for c in ac.control_names], float)
    say("initial state")
    x0, u0 = initial_state(case, ac, schedules, u0, sec)
    progs = ControlPrograms(tuple(ac.control_names), tuple(u0), programs_from_data(sec.programs))
    h5 = output or case.output_h5
    tables = build.table_meta(ac)       # hashes of the table files: read once, written with every save

    def save(res: SimulationResult, more: dict) -> None:
        extra = {group: simulation_group(res)}
        extra[group]["@attrs"]["schedules"] = bool(schedules)
        extra[group]["@attrs"]["feedback"] = bool(use_feedback and sec.feedback)
        write_results(h5, extra_groups=extra, case_text=case.text, settings=case.settings,
                      meta={"case_name": case.name, "command": "simulate",
                            "runtime_s": time.perf_counter() - t_start, **tables, **more})

    say("integrate")
    try:
        res = simulate(ac, x0, progs, sec.t_span, schedules=schedules,
                       feedback=feedback_from_data(sec.feedback) if use_feedback else (),
                       actuators=actuators_from_data(sec.actuators), options=SimulationOptions(**sec.options),
                       progress=step_progress(progress, "integrate", "s"))
    except KeyboardInterrupt as err:
        part = getattr(err, "partial", None)
        if write and part is not None:
            reason = f"{stop_words(err)} at t = {part.t[-1]:.4g} s of {sec.t_span[0]:g} .. {sec.t_span[1]:g} s"
            save(part, incomplete_meta(reason))
            err.kept = f"the time history so far written to {h5}, marked incomplete ({reason})"
        raise
    runtime = time.perf_counter() - t_start
    if not write:
        return SimulateResult(res, x0, None, [], runtime, tables)
    say("write")
    save(res, {} if res.success else incomplete_meta(f"numerical stop: {res.message}"))
    paths = []
    if plots:
        say("plots")
        paths = save_plots(h5, res, sec.plots, label=case.name)
    return SimulateResult(res, x0, h5, paths, runtime, tables)


def save_plots(h5: str, res: SimulationResult, plot: dict, label: str = "") -> list[str]:
    """The time history of the plotted series and, with `plots.equilibria`, the projection on its branches."""
    stem = os.path.splitext(h5)[0]
    series = plot.get("states") or [s for s in DEFAULT_SERIES if s in res.state_names or s in res.control_names]
    paths = [save_time_history(f"{stem}_time_history.png", [(label, res)], series)]
    if plot.get("equilibria"):
        eq = read_results(plot["equilibria"])
        paths.append(save_projection(f"{stem}_{plot['y']}_vs_{plot['x']}.png", [(label, res)], eq.branches,
                                     plot["x"], plot["y"]))
    return paths


def run_simulate_pair(case: Case, *, output: str, name: str | None = None) -> tuple[SimulateResult, SimulateResult]:
    """The case with its schedules and feedback, and the same inputs on the original aircraft (baseline);
    both written to one result file (groups `simulation` and `simulation_baseline`)."""
    sched = run_simulate(case, write=False, plots=False)
    base = run_simulate(case, use_schedules=False, use_feedback=False, write=False, plots=False)
    g1, g2 = simulation_group(sched.result), simulation_group(base.result)
    g1["@attrs"].update(schedules=True, feedback=True)
    g2["@attrs"].update(schedules=False, feedback=False)
    write_results(output, extra_groups={"simulation": g1, "simulation_baseline": g2}, case_text=case.text,
                  settings=case.settings, meta={"case_name": name or case.name, "command": "simulate",
                                                "runtime_s": sched.runtime_s + base.runtime_s,
                                                **sched.tables})
    sched.h5_path = base.h5_path = output
    return sched, base


def transition_of(result: SimulationResult, alpha_min: float):
    """The pitch-up transition measures of a time history (`f4bif.simulate.metrics.transition`)."""
    return transition(result, alpha_min=alpha_min)


def departure_of(result: SimulationResult):
    """The departure measures of a time history (`f4bif.simulate.metrics.departure`)."""
    return departure(result)
