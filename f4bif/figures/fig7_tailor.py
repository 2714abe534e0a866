"""Figure 7: the δtv(α) schedule from the state–control swap at δstab = −8° (target T5)."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from f4bif import units
from f4bif.figures import case_path
from f4bif.report import ReportRow

PAPER_TV_40 = 17.84     # deg, delta_tv at alpha = 40 deg (paper fig. 7)
TOL_TV_40 = 1.5         # deg (issue 7)
SCHEDULE_CSV = "fig7_tailor_schedule.csv"


def run_tailor_case(results_dir: pathlib.Path, plots: bool = True):
    from f4bif.io.case import load_case
    from f4bif.tailoring.run import run_tailor
    results_dir = pathlib.Path(results_dir)
    case = load_case(case_path("fig7_tailor"))
    return run_tailor(case, output=str(results_dir / "fig7_tailor.h5"),
                      schedule_csv=str(results_dir / SCHEDULE_CSV), plots=plots)


def hopf_curve(results_dir: pathlib.Path, max_steps: int = 150):
    """The lateral Hopf point of the original symmetric branch (delta_tv = 0), continued in
    (delta_stab, delta_tv); written to <results_dir>/fig7_tailor_hopf_curve.h5 and .png. -> (HB point, curve)."""
    from f4bif.continuation.codim2 import continue_hopf
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.continuation.options import ContinuationOptions
    from f4bif.io.hdf5 import write_results
    from f4bif.model import Aircraft
    from f4bif.plot.two_parameter import save_two_parameter
    deg = units.from_display("delta_stab", 1.0)
    ac = Aircraft.from_config(order=8)
    system = ac.as_system(free="delta_stab", controls={"delta_stab": -2 * deg})
    u = np.array(system.meta["par0"], dtype=float)
    x0 = ac.trim(u, ac.default_state(alpha=8 * deg, u=u))
    o = ContinuationOptions(ds=0.02, ds_max=0.3, max_steps=300, p_min=-21 * deg, p_max=9 * deg)
    br = continue_equilibrium(system, x0, u, "delta_stab", o, directions=(-1,))
    hbs = [sp for sp in br.special_points if sp.type.value == "HB"]
    if not hbs:
        return None, None
    hb = max(hbs, key=lambda sp: sp.parameter["delta_stab"])     # the first Hopf on the way nose-up
    par = u.copy()
    par[0] = hb.parameter["delta_stab"]
    o2 = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=max_steps, p_min=-21 * deg, p_max=9 * deg)
    curve = continue_hopf(system, hb.state, par, ("delta_stab", "delta_tv"), o2,
                          omega0=hb.data["frequency"], p2_range=(-22 * deg, 22 * deg), branch_id="HB_tv")
    curve.label = "HB(delta_stab, delta_tv)"
    results_dir = pathlib.Path(results_dir)
    write_results(str(results_dir / "fig7_tailor_hopf_curve.h5"), branches=[curve],
                  meta={"case_name": "fig7_tailor_hopf_curve", "command": "codim2"})
    save_two_parameter(str(results_dir / "fig7_tailor_hopf_curve.png"), [curve],
                       title="lateral Hopf curve of the original system")
    return hb, curve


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
    from f4bif.continuation.options import ContinuationOptions
    from f4bif.io.hdf5 import write_results
    from f4bif.model import Aircraft
    from f4bif.tailoring.placement import drag_eigenvalue
    t0 = time.perf_counter()
    deg = units.from_display("delta_stab", 1.0)
    ac = Aircraft.from_config(order=8)
    system = ac.as_system(free="delta_stab", controls={"delta_stab": -8 * deg})
    u = np.array(system.meta["par0"], dtype=float)
    x0 = ac.trim(u, ac.default_state(alpha=18 * deg, u=u))
    w = np.linalg.eigvals(system.dfdx(x0, u))
    real = w[np.abs(w.imag) <= 1e-12 * (1 + np.abs(w))].real
    lam = float(real[np.argmin(np.abs(real))])
    o = ContinuationOptions(ds=0.005, ds_max=0.2, max_steps=max_steps)
    d = drag_eigenvalue(system, x0, u, "delta_tv", 0.0, o, select=lam, branch_id="placement")
    write_results(str(pathlib.Path(results_dir) / "fig7_tailor_placement.h5"), branches=[d],
                  meta={"case_name": "fig7_tailor_placement", "command": "placement"})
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
    ds = np.asarray(units.to_display("delta_stab", curve.parameter), float)
    k = int(np.argmin(np.abs(ds + 8.0)))
    pts = ", ".join(f"{sp.type.value} at delta_stab {d('delta_stab', sp.parameter['delta_stab']):.2f}, "
                    f"delta_tv {d('delta_tv', sp.parameter['delta_tv']):.2f} deg" for sp in curve.special_points)
    return [ReportRow("C2", "two-parameter Hopf curve (delta_stab, delta_tv) from the first Hopf point",
                      "Hopf governed by alpha (paper §5 step 2)",
                      f"alpha {a.min():.2f}-{a.max():.2f} deg along delta_tv {tv.min():.1f} to {tv.max():.1f} deg",
                      "", None, time.perf_counter() - t0,
                      f"start: HB at delta_stab {d('delta_stab', hb.parameter['delta_stab']):.2f} deg, alpha "
                      f"{d('alpha', hb.state[3]):.2f} deg; crosses delta_stab = -8 deg at delta_tv {tv[k]:.2f} deg; "
                      f"codim-2 points: {pts or 'none'}")]
