"""Figure 11 (beyond the paper): basins of the new high-alpha branch and the steep spin of the scheduled
F-4 in the plane through both: the line from the high-alpha equilibrium to the steep spin in all states, and p
offset from it (cases/fig10_basins.yaml). The paper could not compute this (§6); the fractions are reported,
not judged. 91 trajectories of 60 s: a few seconds on one core."""

from __future__ import annotations

import pathlib
import time

from f4bif.figures import case_path
from f4bif.io.case import load_case_text
from f4bif.report import ReportRow
from f4bif.runs.basins import run_basins


def basins_case(results_dir: pathlib.Path):
    """cases/fig10_basins.yaml with the schedule (fig7) and the branches (fig10) read from `results_dir`."""
    p = case_path("fig10_basins")
    rd = pathlib.Path(results_dir).resolve()
    text = p.read_text()
    for name in ("fig7_tailor_schedule.csv", "fig10_scheduled_all.h5"):
        text = text.replace(f"../results/{name}", str(rd / name))
    return load_case_text(text, file=str(p), base_dir=str(p.parent))


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    case = basins_case(results_dir)
    out = run_basins(case, output=str(pathlib.Path(results_dir) / "fig10_basins.h5"))
    dt = time.perf_counter() - t0
    fr = out.fractions
    known = {a.label: a for a in out.attractors}
    rows = []
    for i, (name, f) in enumerate(fr.items()):
        a = known.get(name)
        what = (f"share of the plane through A and C ending on {name}" + (
            f" ({'stable' if a.stable else 'unstable'} {a.kind})" if a is not None else ""))
        rows.append(ReportRow(f"B{i + 1}", what, "not computed in the paper (§6)", f"{f:.1%}", "", None,
                              dt if i == 0 else None,
                              f"{out.n} trajectories, {case.basins.t_end:g} s each" if i == 0 else ""))
    return rows
