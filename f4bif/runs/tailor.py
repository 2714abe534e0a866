"""`f4bif tailor`: the state-control swap that writes a control schedule (paper §5 step 4, fig. 7), and
its two companions on a special point of a result: the modal report and the two-parameter curve."""

from __future__ import annotations

import logging
import os
import time
import warnings
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from f4bif import units
from f4bif.continuation.codim2 import continue_hopf
from f4bif.continuation.codim2.curves import curve_from_point
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions, as_options
from f4bif.errors import CaseError
from f4bif.facts import CONTROL_TRAVEL
from f4bif.io.case import Case
from f4bif.io.hdf5 import read_results, write_results
from f4bif.io.schedule_files import read_schedule, write_schedule
from f4bif.model import Aircraft
from f4bif.plot.modal import save_modal_plot
from f4bif.plot.schedule import save_schedule_plot
from f4bif.plot.two_parameter import save_two_parameter
from f4bif.results import Branch, SpecialPoint
from f4bif.runs import build
from f4bif.runs.common import Progress, ShortRepr, say_nothing
from f4bif.runs.continue_ import ContinueResult, run_continue
from f4bif.tailoring.analysis import TransitionSummary, transition_summary
from f4bif.tailoring.modal import ControlSensitivity, ModalReport, modal_at_point
from f4bif.tailoring.placement import drag_eigenvalue
from f4bif.tailoring.schedule import Schedule, ScheduleTravelError
from f4bif.tailoring.scheduled import scheduled_system
from f4bif.tailoring.swap import SwapStopped, compute_schedule

log = logging.getLogger("f4bif.tailor")


@dataclass(repr=False)
class TailorResult(ShortRepr):
    schedule: Schedule
    branch: Branch
    h5_path: str
    csv_path: str
    plot_paths: list[str]
    start_state: np.ndarray
    travel_exceeded: list[float]            # state values (internal) where |control| > travel
    runtime_s: float
    messages: list[str] = field(default_factory=list)

    def value_at(self, xi: float) -> float:
        """Scheduled control at state value xi (internal units)."""
        return float(np.real(self.schedule.value(xi)))

    def _summary(self) -> str:
        s = self.schedule
        return (f"{s.control}({s.state}), {s.breakpoints.size} breakpoints, h5={self.h5_path!r}, "
                f"csv={self.csv_path!r}, {self.runtime_s:.2f} s")


def _swap_options(case: Case):
    """The case's step settings for the swap continuation (the state is free: no parameter range, no
    eigenvectors or sensitivities)."""
    return replace(case.continuation.options, p_min=-np.inf, p_max=np.inf, eigenvectors=False,
                   sensitivities=False)


def _prescribed(case: Case, system) -> dict:
    """{control: fun(x)} from `tailor.prescribed`: each control follows its schedule file (the original
    value below the schedule's start)."""
    out = {}
    for j, pr in enumerate(case.tailor.prescribed):
        try:
            s = read_schedule(pr["table"], kind=pr.get("interpolation")).bind(system.state_names, system.par_names)
        except (ValueError, OSError) as err:
            raise CaseError(str(err), file=case.path, key=f"tailor.prescribed[{j}].table") from None
        if s.control != pr["control"]:
            raise CaseError(f"the file schedules {s.control}, not {pr['control']}", file=case.path,
                            key=f"tailor.prescribed[{j}].table")
        base = float(np.asarray(system.meta["par0"])[system.par_index(s.control)])
        out[s.control] = (lambda sch, b: (lambda x: sch.control_at(x, b)))(s, base)
    return out


def _start_trim(case: Case, ac, u0: np.ndarray, system) -> np.ndarray:
    """The trim at the case controls, guessed at `tailor.start_guess` (for alpha) and `start` states."""
    tl = case.tailor
    if build.is_declarative(ac):
        # the case's start (a trim at a speed, a state or a result point) as the guess, at the case controls
        x0 = ac.equilibrium(system, u0, build.start_point(case, ac, system)[0], what="tailoring start")
    else:
        guess = ac.default_state(alpha=tl.start_guess if tl.state == "alpha" else 5.0 * np.pi / 180, u=u0)
        if case.start is not None and case.start.state:
            for k, v in case.start.state.items():
                if k in ac.state_names:
                    guess[ac.state_names.index(k)] = v
        x0 = ac.trim(u0, x_guess=guess)
    xi0 = float(x0[ac.state_names.index(tl.state)])
    tol = 0.5 * np.pi / 180 if tl.state in ("alpha", "beta", "phi", "theta") else 1e-3 * (1 + abs(tl.min))
    if xi0 < tl.min - tol or xi0 >= tl.max:
        raise CaseError(f"the trim at the case controls has {tl.state} = {units.to_display(tl.state, xi0):.4g} "
                        f"{units.display_unit(tl.state)}, outside the tailoring range", file=case.path,
                        key="tailor.min", value=units.to_display(tl.state, tl.min))
    return x0


def _check_travel(case: Case, sched: Schedule) -> tuple[list[float], list[str]]:
    """States where the schedule exceeds the travel, and the warnings said (or a CaseError with
    `on_travel: error`)."""
    tl = case.tailor
    msgs = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            bad = sched.check_travel(tl.travel, action=tl.on_travel)
        except ScheduleTravelError as err:
            raise CaseError(str(err), file=case.path, key="tailor.travel",
                            value=units.to_display(tl.control, tl.travel)) from None
    for w in caught:
        msgs.append(str(w.message))
        log.warning("%s", w.message)
    return bad, msgs


def run_tailor(case: Case, *, output: str | None = None, schedule_csv: str | None = None, plots: bool = True,
               progress: Progress | None = None) -> TailorResult:
    """Schedule `tailor.control` as a function of `tailor.state` with the other controls fixed."""
    say = progress or say_nothing
    case.require("tailor", "tailor")
    tl = case.tailor
    t0 = time.perf_counter()
    say("model")
    ac = build.build_aircraft(case)
    if tl.state not in ac.state_names:
        raise CaseError(f"is not a state of the order-{ac.order} model ({', '.join(ac.state_names)})",
                        file=case.path, key="tailor.state", value=tl.state)
    free = case.free.name if case.free is not None and case.free.name != tl.control else \
        getattr(ac, "pitch_control", "delta_stab")
    system = build.build_system(case, ac, free=free, scale=1.0, schedules=False)
    u0 = np.array(system.meta["par0"], dtype=float)
    say("start trim")
    x0 = _start_trim(case, ac, u0, system)
    lo = min(tl.min, float(x0[ac.state_names.index(tl.state)]))
    prescribed = _prescribed(case, system)
    say("swap continuation")
    try:
        sched, br = compute_schedule(system, x0, u0, tl.state, tl.control, lo, tl.max, _swap_options(case),
                                     prescribed=prescribed, kind=tl.interpolation, blend=tl.blend,
                                     branch_id="schedule", grid=tl.grid, margin=tl.margin)
    except ValueError as err:
        raise CaseError(str(err), file=case.path, key="tailor") from None
    except SwapStopped as err:
        u = units.display_unit(tl.state)
        what = str(err) if err.reached is None else (
            f"the swapped continuation in {tl.state} stopped at {units.to_display(tl.state, err.reached):.4g} {u} "
            f"before {units.to_display(tl.state, err.target):.4g} {u} ({err.reason}; more continuation.max_steps "
            f"or a smaller tailor.max)")
        raise CaseError(what, file=case.path, key="tailor.max", value=units.to_display(tl.state, tl.max)) from None
    sched.meta.update({f"{k}_{units.display_unit(k) or 'si'}".replace("/", "_per_"): float(units.to_display(k, u0[j]))
                       for j, k in enumerate(system.par_names) if k != tl.control})
    sched.meta["source_case"] = case.name
    bad, msgs = _check_travel(case, sched)
    runtime = time.perf_counter() - t0
    say("writing results")
    h5 = output or case.output_h5
    csv = schedule_csv or tl.schedule_csv or os.path.join(os.path.dirname(h5) or ".",
                                                          f"{os.path.splitext(os.path.basename(h5))[0]}_schedule.csv")
    br.label = "schedule"
    write_results(h5, branches=[br], case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "tailor", "runtime_s": runtime, **build.table_meta(ac)})
    write_schedule(sched, h5, group="schedule")
    write_schedule(sched, csv)
    paths = []
    if plots:
        say("plots")
        paths.append(save_schedule_plot(os.path.splitext(h5)[0] + ".png", sched, br, travel=tl.travel))
    return TailorResult(sched, br, h5, csv, paths, x0, bad, time.perf_counter() - t0, msgs)


def special_point(path: str, label: int) -> tuple[Branch, SpecialPoint]:
    """(branch, point) of the special point with LAB `label` of a result file (as `f4bif points` numbers them)."""
    res = read_results(path)
    pts = [(b, sp) for b in res.branches for sp in b.special_points]
    if not 1 <= label <= len(pts):
        raise CaseError(f"the result has special points 1..{len(pts)}", key="--label", value=label)
    return pts[label - 1]


@dataclass(repr=False)
class CurveResult(ShortRepr):
    """A two-parameter curve (fold or Hopf) through a special point, and where it was written."""

    curve: Branch
    h5_path: str
    plot_paths: list[str]

    def _summary(self) -> str:
        return (f"{self.curve.kind}, {self.curve.n_points} points, {len(self.curve.special_points)} special "
                f"point(s), h5={self.h5_path!r}")


def curve_output(result: str, label: int, output: str | None = None) -> str:
    """Where `run_curve` writes the curve through special point `label` of `result` (its plot beside it)."""
    return output or os.path.splitext(result)[0] + f"_curve{label}.h5"


def modal_plot(result: str, label: int) -> str:
    """Where `run_modal` draws the mode at special point `label` of `result`."""
    return os.path.splitext(result)[0] + f"_mode{label}.png"


def run_curve(case: Case, result: str, label: int, second: str, second_range=None, *,
              output: str | None = None, plots: bool = True) -> CurveResult:
    """The fold (LP) or Hopf (HB) curve through special point `label` of `result`, in the branch's
    parameter and `second` (range in display units; default its travel); written to `output` (default
    RESULT_curveN.h5) and a plot beside it."""
    b, sp = special_point(result, label)
    system = build.system_for_branch(case, b)
    if second not in system.par_names or second == b.parameter_name:
        raise CaseError(f"must be a control other than {b.parameter_name} ({', '.join(system.par_names)})",
                        key="--second", value=second)
    lo, hi = second_range if second_range else CONTROL_TRAVEL[second]
    try:
        curve = curve_from_point(system, system.meta["par0"], b, sp, second, case.continuation.options,
                                 p2_range=(units.from_display(second, lo), units.from_display(second, hi)))
    except ValueError as err:
        raise CaseError(str(err), key="--label", value=label) from None
    out = curve_output(result, label, output)
    write_results(out, branches=[curve], case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "tailor --curve"})
    paths = [save_two_parameter(os.path.splitext(out)[0] + ".png", [curve])] if plots else []
    return CurveResult(curve, out, paths)


@dataclass(repr=False)
class ModalResult(ShortRepr):
    """The mode of the critical eigenvalue at a special point and the controls ranked by its sensitivity."""

    branch: Branch
    point: SpecialPoint
    report: ModalReport
    ranking: list[ControlSensitivity]
    plot_paths: list[str]

    def _summary(self) -> str:
        return f"{self.point.type.value} on branch {self.branch.label or self.branch.id}, dominant {self.report.dominant}"


def run_modal(case: Case, result: str, label: int, *, plots: bool = True) -> ModalResult:
    """Modal report and control ranking at special point `label` of `result` (paper §5 step 3); the case
    supplies the model. The bar plot goes beside the result (RESULT_modeN.png)."""
    b, sp = special_point(result, label)
    system = build.system_for_branch(case, b)
    rep, ranking = modal_at_point(system, system.meta["par0"], b, sp)
    paths = [save_modal_plot(modal_plot(result, label), rep)] if plots else []
    return ModalResult(b, sp, rep, ranking, paths)


@dataclass(repr=False)
class ScheduledResult(ShortRepr):
    """`f4bif continue` on a scheduled case, with the schedule and the original (unscheduled) system."""

    run: ContinueResult
    schedule: Schedule
    original: object                  # the aircraft's ODESystem without the schedule
    par0: np.ndarray

    def _summary(self) -> str:
        return f"{self.schedule.control}({self.schedule.state}) scheduled; {self.run._summary()}"

    def scheduled(self):
        """The scheduled system (the original with the schedule applied)."""
        return scheduled_system(self.original, self.schedule)

    def transition_eigenvalues(self, summary: TransitionSummary, branch: Branch | None = None):
        """Along the transition of `summary`: the scheduled state's values, the scheduled system's
        eigenvalues (from the branch) and the original system's with the control frozen at S(state),
        each row sorted. -> (values, ev_scheduled, ev_original)."""
        b = self.run.branches[0] if branch is None else branch
        idx = summary.indices
        i = list(b.state_names).index(self.schedule.state)
        ifree = self.original.par_index(b.parameter_name)
        bound = self.schedule.bind(self.original.state_names, self.original.par_names)
        ev_o = []
        for k in idx:
            par = np.array(self.par0, dtype=float)
            par[ifree] = b.parameter[k]
            ev_o.append(np.sort_complex(np.linalg.eigvals(self.original.dfdx(b.states[k],
                                                                              bound.apply(b.states[k], par)))))
        ev_s = np.array([np.sort_complex(w) for w in b.eigenvalues[idx]])
        return b.states[idx, i], ev_s, np.array(ev_o)

    def transition(self, p_fixed: float, branch: Branch | None = None, scheduled: bool = False) -> TransitionSummary:
        """The transition of `branch` (default the main one) at the fixed parameter value `p_fixed`."""
        b = self.run.branches[0] if branch is None else branch
        kw = {"scheduled": self.scheduled()} if scheduled else {}
        return transition_summary(b, self.schedule, self.original, p_fixed, self.par0, **kw)


def run_scheduled(case: Case, *, output: str | None = None, plots: bool = True,
                  labeller: Callable[[list[Branch]], object] | None = None) -> ScheduledResult:
    """`run_continue` on a case with one schedule, returned with the schedule and the original system."""
    res = run_continue(case, output=output, plots=plots, labeller=labeller)
    ac = build.build_aircraft(case)
    original = build.build_system(case, ac, schedules=False)
    return ScheduledResult(res, build.build_schedules(case)[0], original,
                           np.array(original.meta["par0"], dtype=float))


def run_hopf_curve(*, delta_stab0: float, alpha_guess: float, branch_options: ContinuationOptions | dict,
                   curve_options: ContinuationOptions | dict, second: str, second_range: tuple[float, float],
                   output: str, plot: str, title: str, order: int = 8):
    """The first Hopf point met going nose-up along the trim branch of the default aircraft (from the trim
    at `delta_stab0`, alpha guess `alpha_guess`; internal units), continued in (delta_stab, `second`) over
    `second_range`; written to `output` (HDF5) and `plot`. -> (HB point, curve), or (None, None)."""
    branch_options, curve_options = as_options(branch_options), as_options(curve_options)
    ac = Aircraft.from_config(order=order)
    system = ac.as_system(free="delta_stab", controls={"delta_stab": delta_stab0})
    u = np.array(system.meta["par0"], dtype=float)
    x0 = ac.trim(u, ac.default_state(alpha=alpha_guess, u=u))
    br = continue_equilibrium(system, x0, u, "delta_stab", branch_options, directions=(-1,))
    hbs = [sp for sp in br.special_points if sp.type.value == "HB"]
    if not hbs:
        return None, None
    hb = max(hbs, key=lambda sp: sp.parameter["delta_stab"])     # the first Hopf on the way nose-up
    par = u.copy()
    par[0] = hb.parameter["delta_stab"]
    curve = continue_hopf(system, hb.state, par, ("delta_stab", second), curve_options,
                          omega0=hb.data["frequency"], p2_range=second_range, branch_id=f"HB_{second.removeprefix('delta_')}")
    curve.label = f"HB(delta_stab, {second})"
    write_results(output, branches=[curve], meta={"case_name": os.path.splitext(os.path.basename(output))[0],
                                                   "command": "codim2"})
    save_two_parameter(plot, [curve], title=title)
    return hb, curve


def run_placement(*, delta_stab0: float, alpha_guess: float, control: str, target: float,
                  options: ContinuationOptions | dict, output: str, order: int = 8):
    """Eigenvalue placement at the trim at `delta_stab0`: the real eigenvalue nearest zero dragged to
    `target` with `control` as the extra unknown; written to `output`. -> (start eigenvalue, branch)."""
    ac = Aircraft.from_config(order=order)
    system = ac.as_system(free="delta_stab", controls={"delta_stab": delta_stab0})
    u = np.array(system.meta["par0"], dtype=float)
    x0 = ac.trim(u, ac.default_state(alpha=alpha_guess, u=u))
    w = np.linalg.eigvals(system.dfdx(x0, u))
    real = w[np.abs(w.imag) <= 1e-12 * (1 + np.abs(w))].real
    lam = float(real[np.argmin(np.abs(real))])
    d = drag_eigenvalue(system, x0, u, control, target, as_options(options), select=lam, branch_id="placement")
    write_results(output, branches=[d], meta={"case_name": os.path.splitext(os.path.basename(output))[0],
                                              "command": "placement"})
    return lam, d
