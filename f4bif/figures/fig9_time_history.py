"""Figure 9: the pitch-up to the high-alpha branch with delta_tv scheduled, beside the same input unscheduled (T8)."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from f4bif import units
from f4bif.figures import case_path
from f4bif.figures.fig7_tailor import run_tailor_case
from f4bif.io.case import load_case_text
from f4bif.io.hdf5 import read_results
from f4bif.plot.time_history import save_projection, save_time_history
from f4bif.report import ReportRow
from f4bif.runs.simulate import departure_of, run_simulate_pair, transition_of

NAME = "fig9_time_history"
ALPHA_MIN_DEG = 40.0        # paper: "symmetric flight at alpha >= 40 deg"
OVERSHOOT_TOL_DEG = 3.0     # "negligible overshoot"
V_DROP_MIN = 0.20           # "V drops considerably": at least 20 % of the initial speed
SERIES = ("alpha", "beta", "p", "r", "V", "phi", "delta_stab", "delta_tv")


def fig9_case(results_dir: pathlib.Path):
    """cases/fig9_time_history.yaml with its schedule and diagram read from `results_dir` (fig7, fig8)."""
    results_dir = pathlib.Path(results_dir).resolve()
    table = results_dir / "fig7_tailor_schedule.csv"
    if not table.is_file():
        run_tailor_case(results_dir, plots=False)
    p = case_path(NAME)
    text = p.read_text().replace("../results/fig7_tailor_schedule.csv", str(table))
    eq = results_dir / "fig8_scheduled.h5"
    text = text.replace("../results/fig8_scheduled.h5", str(eq)) if eq.is_file() else \
        text.replace("    equilibria: ../results/fig8_scheduled.h5\n", "")
    return load_case_text(text, file=str(p), base_dir=str(p.parent))


def run_pair(results_dir: pathlib.Path, plots: bool = True):
    """Run the scheduled case and its baseline; write results/fig9_time_history.h5 with both groups."""
    results_dir = pathlib.Path(results_dir)
    case = fig9_case(results_dir)
    h5 = str(results_dir / f"{NAME}.h5")
    sched, base = run_simulate_pair(case, output=h5, name=NAME)
    paths = []
    if plots:
        paths = save_plots(results_dir, sched.result, base.result)
    return sched.result, base.result, h5, paths


def save_plots(results_dir: pathlib.Path, sched, base) -> list[str]:
    d = pathlib.Path(results_dir)
    runs = [("delta_tv scheduled + hand-over above 42 deg + q feedback", sched), ("baseline (no schedule)", base)]
    paths = [save_time_history(str(d / f"{NAME}.png"), runs, SERIES,
                               title="delta_stab -2 -> -18 deg with an aileron pulse")]
    for res_name, run, label in (("fig8_scheduled.h5", sched, runs[0][0]), ("fig1_baseline.h5", base, runs[1][0])):
        f = d / res_name
        if f.is_file():
            eq = read_results(f)
            stem = "scheduled" if run is sched else "baseline"
            paths.append(save_projection(str(d / f"{NAME}_{stem}_alpha_vs_delta_stab.png"), [(label, run)],
                                         eq.branches, "delta_stab", "alpha",
                                         title=f"time history over the equilibria of {res_name[:-3]}"))
    return paths


def feedback_note(sched) -> str:
    """When the scheduled run's feedback laws engaged, measured from its events: the pitch-rate law (the
    case's first, feedback[0]) after the transition means once alpha has reached ALPHA_MIN_DEG (the paper's
    "symmetric flight at alpha >= 40 deg"); the others (the hand-over above the schedule's end) by their
    first engagement and, for a law that is not latched, how often it switched off again."""
    ev = [e for e in sched.events if e.kind == "engage"]
    if not ev:
        return "feedback never engaged"
    alpha_at = lambda t: float(units.to_display("alpha", np.interp(t, sched.t, sched.state("alpha"))))  # noqa: E731
    parts = []
    q_ev = [e for e in ev if e.name == "feedback[0]"]
    if q_ev:
        t = q_ev[0].t
        a = alpha_at(t)
        when = "after the transition" if a >= ALPHA_MIN_DEG - 0.05 else f"before alpha reached {ALPHA_MIN_DEG:g} deg"
        parts.append(f"q -> delta_tv feedback engaged at t = {t:.1f} s, alpha {a:.1f} deg ({when})")
    for name in dict.fromkeys(e.name for e in ev if e.name != "feedback[0]"):
        first = next(e for e in ev if e.name == name)
        law = first.message.split(")")[0].split("(")[-1] if "(" in first.message else name
        off = sum(e.kind == "disengage" and e.name == name for e in sched.events)
        parts.append(f"{law} engaged at t = {first.t:.1f} s, alpha {alpha_at(first.t):.1f} deg"
                     + (f", off again {off} time(s)" if off else ""))
    return "; ".join(parts)


def rows_from(sched, base, runtime_s: float | None = None) -> list[ReportRow]:
    """The T8 rows from the two time histories."""
    deg = lambda v: float(units.to_display("alpha", v))  # noqa: E731
    tr = transition_of(sched, alpha_min=units.from_display("alpha", ALPHA_MIN_DEG))
    dep = departure_of(base)
    dep_s = departure_of(sched)
    rows = [
        ReportRow("T8a", "scheduled pitch-up: final state (last 10 s)", "symmetric flight at alpha >= 40 deg",
                  f"alpha {deg(tr.alpha_final):.1f} deg (spread {deg(tr.alpha_spread_final):.2f}), "
                  f"|beta| <= {deg(tr.beta_max_final):.2f} deg, |p| <= {deg(tr.p_max_final):.2f} deg/s"
                  + ("" if sched.status == 0 else f"; run stopped: {sched.message}"),
                  "alpha >= 40 deg, |beta| <= 1 deg, |p|, |r| <= 2 deg/s", tr.reached and tr.symmetric,
                  runtime_s, f"first at 40 deg at t = {tr.t_cross:.1f} s" if np.isfinite(tr.t_cross) else ""),
        ReportRow("T8b", "scheduled pitch-up: alpha overshoot above its final value", "negligible",
                  f"{deg(tr.overshoot):.1f} deg (max alpha {deg(tr.alpha_max):.1f} deg)",
                  f"<= {OVERSHOOT_TOL_DEG:g} deg", bool(sched.status == 0 and deg(tr.overshoot) <= OVERSHOOT_TOL_DEG),
                  None, feedback_note(sched)),
        ReportRow("T8c", "scheduled pitch-up: drop in V (thrust held)", "drops considerably",
                  f"{tr.V0:.1f} -> {tr.V_final:.1f} m/s ({100 * tr.V_drop / tr.V0:.0f} %)",
                  f">= {100 * V_DROP_MIN:.0f} % of V0", bool(sched.status == 0 and tr.V_drop >= V_DROP_MIN * tr.V0)),
        ReportRow("T8d", "same input without the schedule: departure", "wing rock, then spin",
                  ("departed at t = %.1f s (%s)" % (dep.t_departure, dep.reason) if dep.departed else "no departure")
                  + (f"; roll oscillation |p| >= 20 deg/s from t = {dep.t_wing_rock:.1f} s"
                     if np.isfinite(dep.t_wing_rock) else "; no roll oscillation first"),
                  "departure (|beta| >= 15 deg, |r| >= 20 deg/s or the tables left)", dep.departed, None,
                  f"max |p| {deg(dep.p_max):.0f} deg/s, max |beta| {deg(dep.beta_max):.1f} deg, "
                  f"max |r| {deg(dep.r_max):.0f} deg/s"),
        ReportRow("T8e", "same input without the schedule: spin at the end of the run", "spin after the wing rock",
                  ("spin" if dep.spin else "no spin") + f": mean |r| {deg(dep.r_mean_final):.1f} deg/s over the last "
                  f"10 s" + (f"; run stopped: {base.message}" if base.status == 1 else ""),
                  "mean |r| >= 20 deg/s at alpha >= 30 deg, or the tables left", dep.spin),
    ]
    if dep_s.departed:
        rows[0].note += f"; scheduled run departed: {dep_s.reason}"
    return rows


def branch_alpha_at(equilibria: pathlib.Path, delta_stab: float) -> float | None:
    """alpha (deg) of the stable equilibria above ALPHA_MIN_DEG at `delta_stab` (internal units) in a result
    file (fig. 8's scheduled system), linear between the two branch points around it; None if none."""
    if not pathlib.Path(equilibria).is_file():
        return None
    a_min = units.from_display("alpha", ALPHA_MIN_DEG)
    hits = []
    for b in read_results(equilibria).branches:
        if b.kind != "equilibrium" or b.stable is None or "alpha" not in b.state_names:
            continue
        a, p = b.states[:, b.state_names.index("alpha")], b.parameter
        ok = np.asarray(b.stable, bool) & (a >= a_min)
        for i in np.nonzero(ok[:-1] & ok[1:] & ((p[:-1] - delta_stab) * (p[1:] - delta_stab) <= 0))[0]:
            w = 0.0 if p[i + 1] == p[i] else (delta_stab - p[i]) / (p[i + 1] - p[i])
            hits.append(float(units.to_display("alpha", a[i] + w * (a[i + 1] - a[i]))))
    return hits[0] if hits else None


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    sched, base, _, _ = run_pair(results_dir)
    rows = rows_from(sched, base, time.perf_counter() - t0)
    ds = float(sched.control("delta_stab")[-1])
    a8 = branch_alpha_at(pathlib.Path(results_dir) / "fig8_scheduled.h5", ds)
    if a8 is not None:
        rows[0].note += (f"; the stable branch of fig. 8 (nozzle held beyond the schedule's end) is at alpha "
                         f"{a8:.1f} deg at delta_stab {units.to_display('delta_stab', ds):.1f} deg")
    return rows
