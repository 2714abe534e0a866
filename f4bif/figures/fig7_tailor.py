"""Figure 7: the δtv(α) schedule from the state–control swap at δstab = −8° (target T5)."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from f4bif import units
from f4bif.figures import case_path
from f4bif.io.case import load_case
from f4bif.report import ReportRow
from f4bif.runs.tailor import run_hopf_curve, run_placement, run_tailor

PAPER_TV_40 = 17.84     # deg, delta_tv at alpha = 40 deg (paper fig. 7)
TOL_TV_40 = 1.5         # deg
SCHEDULE_CSV = "fig7_tailor_schedule.csv"


def run_tailor_case(results_dir: pathlib.Path, plots: bool = True):
    results_dir = pathlib.Path(results_dir)
    case = load_case(case_path("fig7_tailor"))
    return run_tailor(case, output=str(results_dir / "fig7_tailor.h5"),
                      schedule_csv=str(results_dir / SCHEDULE_CSV), plots=plots)


def hopf_curve(results_dir: pathlib.Path, max_steps: int = 150):
    """The lateral Hopf point of the original symmetric branch (delta_tv = 0), continued in
    (delta_stab, delta_tv); written to <results_dir>/fig7_tailor_hopf_curve.h5 and .png. -> (HB point, curve)."""
    deg = units.from_display("delta_stab", 1.0)
    results_dir = pathlib.Path(results_dir)
    return run_hopf_curve(
        delta_stab0=-2 * deg, alpha_guess=8 * deg,
        branch_options=dict(ds=0.02, ds_max=0.3, max_steps=300, p_min=-21 * deg, p_max=9 * deg),
        curve_options=dict(ds=0.01, ds_max=0.05, max_steps=max_steps, p_min=-21 * deg, p_max=9 * deg),
        second="delta_tv", second_range=(-22 * deg, 22 * deg),
        output=str(results_dir / "fig7_tailor_hopf_curve.h5"), plot=str(results_dir / "fig7_tailor_hopf_curve.png"),
        title="lateral Hopf curve of the original system")


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    res = run_tailor_case(results_dir)
    s = res.schedule
    a40 = units.from_display("alpha", 40.0)
    tv40 = float(units.to_display("delta_tv", res.value_at(a40)))
    a0 = float(units.to_display("alpha", s.start))
    over = res.travel_exceeded
    note = (f"schedule from the trim alpha = {a0:.2f} deg to {units.to_display('alpha', s.end):.1f} deg, "
            f"{s.breakpoints.size} points")
    for xs in s.stationary_points():
        note += (f"; dS/dalpha = 0 at alpha = {units.to_display('alpha', xs):.2f} deg "
                 f"(delta_tv {units.to_display('delta_tv', float(np.real(s.value(xs)))):.2f} deg)")
    if over:
        note += (f"; |delta_tv| > 22 deg for alpha {units.to_display('alpha', min(over)):.1f}"
                 f"-{units.to_display('alpha', max(over)):.1f} deg")
    dt = time.perf_counter() - t0
    i = list(res.branch.state_names).index("delta_tv")
    k = int(np.argmin(np.abs(res.branch.parameter - a40)))
    note += (f"; nearest continuation point alpha = {units.to_display('alpha', res.branch.parameter[k]):.2f} deg,"
             f" delta_tv = {units.to_display('delta_tv', res.branch.states[k, i]):.2f} deg")
    return [
        ReportRow("T5", "tailoring: delta_tv at alpha = 40 deg (delta_stab = -8 deg, alpha free, delta_tv unknown)",
                  f"{PAPER_TV_40:.2f} deg", f"{tv40:.2f} deg", f"±{TOL_TV_40:g} deg",
                  abs(tv40 - PAPER_TV_40) <= TOL_TV_40, dt, note),
        ReportRow("T5a", "tailoring: start of the schedule (trim alpha at delta_stab = -8 deg)", "18.6 deg",
                  f"{a0:.2f} deg", "±0.3 deg", abs(a0 - 18.6) <= 0.3, None),
    ] + _hopf_rows(results_dir) + _placement_rows(results_dir)


def _placement_rows(results_dir, max_steps: int = 200) -> list[ReportRow]:
    """Paper §5 step 4, first approach: drag the smallest real eigenvalue at the delta_stab = -8 deg trim
    to zero with delta_tv as the extra unknown."""
    t0 = time.perf_counter()
    deg = units.from_display("delta_stab", 1.0)
    lam, d = run_placement(delta_stab0=-8 * deg, alpha_guess=18 * deg, control="delta_tv", target=0.0,
                           options=dict(ds=0.005, ds_max=0.2, max_steps=max_steps),
                           output=str(pathlib.Path(results_dir) / "fig7_tailor_placement.h5"))
    tv = np.asarray(units.to_display("delta_tv", d.extra["delta_tv"]), float)
    a = np.asarray(units.to_display("alpha", d.states[:, 3]), float)
    reached = abs(d.parameter[-1]) <= 1e-9
    return [ReportRow("P1", "eigenvalue placement: smallest real eigenvalue dragged to 0 by delta_tv "
                      "(delta_stab = -8 deg)", "no nearby fold; the solution runs off to a distant region",
                      f"Re lambda {lam:.4f} -> {d.parameter[-1]:.4f} 1/s in {d.n_points} points; delta_tv "
                      f"{tv.min():.1f} to {tv.max():.1f} deg, alpha {a.min():.1f}-{a.max():.1f} deg",
                      "", None, time.perf_counter() - t0,
                      ("target reached" if reached else f"target not reached ({d.stop_reason})")
                      + "; |delta_tv| > 22 deg on the way" * bool(np.abs(tv).max() > 22))]


def _hopf_rows(results_dir) -> list[ReportRow]:
    t0 = time.perf_counter()
    hb, curve = hopf_curve(results_dir)
    if curve is None:
        return [ReportRow("C2", "two-parameter Hopf curve (delta_stab, delta_tv)", "—",
                          "no Hopf point on the original branch", "", None)]
    d = lambda n, v: float(units.to_display(n, v))
    a = np.asarray(units.to_display("alpha", curve.states[:, 3]), float)
    tv = np.asarray(units.to_display("delta_tv", curve.extra["delta_tv"]), float)
    d_stab = np.asarray(units.to_display("delta_stab", curve.parameter), float)
    k = int(np.argmin(np.abs(d_stab + 8.0)))
    pts = ", ".join(f"{sp.type.value} at delta_stab {d('delta_stab', sp.parameter['delta_stab']):.2f}, "
                    f"delta_tv {d('delta_tv', sp.parameter['delta_tv']):.2f} deg" for sp in curve.special_points)
    return [ReportRow("C2", "two-parameter Hopf curve (delta_stab, delta_tv) from the first Hopf point",
                      "Hopf governed by alpha (paper §5 step 2)",
                      f"alpha {a.min():.2f}-{a.max():.2f} deg along delta_tv {tv.min():.1f} to {tv.max():.1f} deg",
                      "", None, time.perf_counter() - t0,
                      f"start: HB at delta_stab {d('delta_stab', hb.parameter['delta_stab']):.2f} deg, alpha "
                      f"{d('alpha', hb.state[3]):.2f} deg; crosses delta_stab = -8 deg at delta_tv {tv[k]:.2f} deg; "
                      f"codim-2 points: {pts or 'none'}")]
