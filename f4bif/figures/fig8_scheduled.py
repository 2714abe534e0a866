"""Figure 8: the scheduled system's symmetric branch with δstab free — the transition at δstab = −8° (target T6)."""

from __future__ import annotations

import pathlib
import time

from f4bif import units
from f4bif.figures import case_path
from f4bif.figures.fig7_tailor import run_tailor_case
from f4bif.io.case import load_case_text
from f4bif.plot.schedule import save_scheduled_diagram, save_transition_eigenvalues
from f4bif.report import ReportRow
from f4bif.runs.tailor import run_scheduled

P_FIXED_DEG = -8.0
PAPER_TOP = 50.0        # deg, "stable up to almost alpha = 50 deg"
TOL_TOP = 3.0           # deg
TOL_VERTICAL = 0.01     # deg: the transition must sit at delta_stab = -8 deg to this
LAST_SUMMARY = None     # the TransitionSummary of the last run (read by tests)
TOL_GAP = 0.1           # deg: the high-alpha branch must turn stable this close to -8 deg


def scheduled_case(name: str, results_dir: pathlib.Path):
    """cases/<name>.yaml with its schedule table read from `results_dir` (written there by fig7)."""
    p = case_path(name)
    table = pathlib.Path(results_dir).resolve() / "fig7_tailor_schedule.csv"
    if not table.is_file() or _stale(table):
        run_tailor_case(results_dir, plots=False)
    text = p.read_text().replace("../results/fig7_tailor_schedule.csv", str(table))
    return load_case_text(text, file=str(p), base_dir=str(p.parent))


def _stale(path: pathlib.Path) -> bool:
    """True when the model code, its data or the tailoring case changed after `path` was written."""
    t = path.stat().st_mtime
    package = pathlib.Path(__file__).resolve().parents[1]
    roots = [package / "model", package / "data"]
    files = [f for r in roots for f in r.rglob("*") if f.is_file() and f.suffix in (".py", ".csv", ".yaml")]
    files.append(case_path("fig7_tailor"))
    return any(f.stat().st_mtime > t for f in files)


def run_scheduled_case(name: str, results_dir: pathlib.Path, plots: bool = True, labeller=None):
    """Run `f4bif continue` on a scheduled case -> `ScheduledResult` (run, schedule, original system, par0)."""
    results_dir = pathlib.Path(results_dir)
    case = scheduled_case(name, results_dir)
    return run_scheduled(case, output=str(results_dir / f"{name}.h5"), plots=plots, labeller=labeller)


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    study = run_scheduled_case("fig8_scheduled", results_dir)
    res, sched = study.run, study.schedule
    main = res.branches[0]
    p_fixed = units.from_display("delta_stab", P_FIXED_DEG)
    global LAST_SUMMARY
    t = study.transition(p_fixed, scheduled=True)
    LAST_SUMMARY = t
    save_scheduled_diagram(str(pathlib.Path(results_dir) / "fig8_scheduled.png"), [main], t, sched,
                           title="scheduled system, delta_stab free (paper fig. 8)")
    save_transition_eigenvalues(str(pathlib.Path(results_dir) / "fig8_scheduled_eigenvalues.png"), sched.state,
                                *study.transition_eigenvalues(t))
    dt = time.perf_counter() - t0
    deg = lambda v: float(units.to_display("alpha", v))
    lo, hi = deg(t.state_range[0]), deg(t.state_range[1])
    spread = deg(t.p_spread)
    rows = [ReportRow("T6", "scheduled system: near-vertical transition at delta_stab = -8 deg",
                      "alpha 18.6 -> 40 deg at delta_stab = -8 deg",
                      f"alpha {lo:.1f} -> {hi:.1f} deg within {spread:.1e} deg of -8 deg",
                      f"|delta_stab + 8| <= {TOL_VERTICAL} deg, alpha to >= 40 deg",
                      spread <= TOL_VERTICAL and hi >= 40.0 and lo <= 19.0, dt,
                      f"{t.n_lp_on_transition} LPs located on it are interpolation-scale wiggles of the "
                      f"schedule (not folds of a generic branch)")]
    if t.high_stable is None:
        rows.append(ReportRow("T6b", "scheduled system: stable range of the new high-alpha branch",
                              "up to almost 50 deg", "no stable high-alpha run found", f"±{TOL_TOP:g} deg", False))
    else:
        a_lo, a_hi = map(deg, t.high_alpha_range)
        p_lo, p_hi = (float(units.to_display("delta_stab", v)) for v in t.high_p_range)
        rows.append(ReportRow("T6b", "scheduled system: upper end of the stable high-alpha branch",
                              f"almost {PAPER_TOP:g} deg", f"{a_hi:.1f} deg", f"±{TOL_TOP:g} deg",
                              abs(a_hi - PAPER_TOP) <= TOL_TOP, None,
                              f"stable for alpha {a_lo:.1f}-{a_hi:.1f} deg, delta_stab {p_hi:.2f} to {p_lo:.2f} deg"))
        gap = float(units.to_display("delta_stab", t.gap))
        rows.append(ReportRow("T6c", "scheduled system: high-alpha branch stable from exactly delta_stab = -8 deg "
                              "(no hysteresis)", "stable from exactly -8 deg, no hysteresis",
                              f"stable from {p_hi:.3f} deg (gap {gap:.3f} deg)",
                              f"no overlap with the low-alpha stable branch, gap <= {TOL_GAP} deg",
                              p_hi <= P_FIXED_DEG + TOL_VERTICAL and gap <= TOL_GAP, None,
                              "between -8 deg and the start of the stable run no stable symmetric equilibrium exists"
                              if gap > TOL_VERTICAL else
                              f"the high-alpha branch turns stable where it leaves the transition, at alpha "
                              f"{a_lo:.2f} deg (the schedule's end, {deg(sched.end):.1f} deg, is held beyond)"))
    if t.stationary:
        stat = "; ".join(f"alpha {deg(a):.2f} deg: min|lambda| {ev:.1e}" for a, ev in t.stationary)
        orig = (f"the schedule is not monotonic: where dS/dalpha = 0 the original system (delta_tv frozen) is "
                f"singular, det f_x = -S' det h_y ({stat})")
    else:
        orig = "the original system's is not (det f_x = -S' det h_y, S' != 0 throughout)"
    rows.append(ReportRow("T6d", "eigenvalues along the transition (paper: 'no real eigenvalues are zero')",
                          "no zero real eigenvalue", f"scheduled Jacobian min|lambda| = {t.min_abs_eig_scheduled:.1e}; "
                          f"original (delta_tv frozen) min|lambda| = {t.min_abs_eig_original:.3f} at the branch points",
                          "", None, None,
                          "the scheduled system has a line of equilibria at delta_stab = -8 deg, so its Jacobian is "
                          f"singular there (zero up to the schedule's interpolation error); {orig}; original max Re = "
                          f"{t.max_re_original:.3f} 1/s, up to {t.max_unstable_scheduled} unstable eigenvalues of "
                          f"the scheduled Jacobian; its eigenvalues jump by up to {t.jump_at_start:.3g} 1/s at the "
                          f"schedule's start and {t.jump_at_end:.3g} 1/s at its end (dS/dalpha switches on/off)"))
    return rows
