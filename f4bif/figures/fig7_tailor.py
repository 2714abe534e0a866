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
    ]
