"""Figure 3: the equilibria with the free parameter 4*delta_stab, and the stable high-alpha symmetric branch (target T4)."""

from __future__ import annotations

import pathlib

import numpy as np

from f4bif import units
from f4bif.calibration.branches import stable_alpha_runs_deg
from f4bif.figures.fig1_baseline import labelled_diagram
from f4bif.report import ReportRow

CASE = "fig3_high_alpha"
PAPER_LO, PAPER_HI, TOL = 40.0, 53.0, 2.0


def stable_high_alpha_segment(branch, above_deg: float = 35.0):
    """(alpha_lo, alpha_hi) in deg of the stable run above `above_deg`, its ends taken at the located special
    points nearest to the run's end points; None if there is no such run."""
    runs = [r for r in stable_alpha_runs_deg(branch) if r[1] > above_deg]
    if not runs:
        return None
    lo_pt, hi_pt = runs[0]
    located = [float(units.to_display("alpha", s.state[3])) for s in branch.special_points
               if s.status.value == "located"]
    if not located:
        return lo_pt, hi_pt, len(runs)
    lo = min(located, key=lambda a: abs(a - lo_pt))
    hi = min(located, key=lambda a: abs(a - hi_pt))
    return (lo if abs(lo - lo_pt) < 4 else lo_pt), (hi if abs(hi - hi_pt) < 4 else hi_pt), len(runs)


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    case, res, dt = labelled_diagram(CASE, results_dir, ["alpha", "beta", "p"],
                                     "Fig. 3: equilibria, free parameter 4 delta_stab")
    main = [b for b in res.branches if b.label == "A"]
    seg = stable_high_alpha_segment(main[0]) if main else None
    if seg is None:
        rows = [ReportRow("T4", "stable symmetric branch at high alpha (4 delta_stab)", "40 <= alpha <= 53 deg",
                          "no stable high-alpha run", f"±{TOL} deg each end", False, dt)]
    else:
        lo, hi, n = seg
        rows = [ReportRow("T4", "stable symmetric branch at high alpha (4 delta_stab)", "40 <= alpha <= 53 deg",
                          f"{lo:.2f} <= alpha <= {hi:.2f} deg", f"±{TOL} deg each end",
                          abs(lo - PAPER_LO) <= TOL and abs(hi - PAPER_HI) <= TOL and n == 1, dt,
                          f"{n} stable run(s) above 35 deg on branch A")]
    others = [b for b in res.branches if b.label != "A" and np.degrees(np.max(b.states[:, 3])) > 30.0]
    n_st = sum(int(b.stable.sum()) for b in others)
    rows.append(ReportRow("T4b", "the other high-alpha branches are unstable", "all unstable",
                          f"{len(others)} branches, {n_st} stable points", "no stable point", n_st == 0 and bool(others)))
    return rows
