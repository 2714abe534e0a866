"""Figure 12 (not in the paper): the wing-rock torus continued in two parameters. The NS curve through the
torus point of figure 2 in (delta_stab, delta_a), and the LPC curve through the 1:1 resonances (R1) where
it ends."""

from __future__ import annotations

import pathlib
import time

from f4bif import units
from f4bif.figures import case_path
from f4bif.io.case import load_case
from f4bif.plot.cycles2 import save_cycle_curves
from f4bif.report import ReportRow
from f4bif.results import PointType
from f4bif.runs.cycles2 import run_cycle_curves

SECOND = "delta_a"
SECOND_RANGE_DEG = (-10.0, 10.0)
PAPER_TORUS_DEG = -11.8          # the torus of figure 2 (delta_a = 0)
TOL_TORUS_DEG = 0.6


def _deg(name: str, v: float) -> float:
    return float(units.to_display(name, v))


def _where(sp, names) -> str:
    a, b = names
    return f"({_deg(a, sp.parameter[a]):.3f}, {_deg(b, sp.parameter[b]):.3f}) deg"


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    results_dir = pathlib.Path(results_dir)
    case = load_case(case_path("fig2_wing_rock"))
    lo, hi = (float(units.from_display(SECOND, v)) for v in SECOND_RANGE_DEG)
    res = run_cycle_curves(case, SECOND, (lo, hi))
    torus = [sp for sp in res.family.special_points if sp.type == PointType.NS]
    path = save_cycle_curves(str(results_dir / "fig12_cycles2.png"), res.curves, starts=torus,
                             title="Wing-rock torus (NS) and fold of cycles (LPC) in two parameters")
    dt = time.perf_counter() - t0
    rows = []
    ns = next((c for c in res.curves if c.kind == "NS curve"), None)
    if ns is None:
        return [ReportRow("T12a", "NS curve of the wing-rock torus in (delta_stab, delta_a)",
                          f"through delta_stab = {PAPER_TORUS_DEG} deg at delta_a = 0", "no torus point on the family",
                          "", False, dt, res.family.stop_reason)]
    a, b = ns.parameter_names
    at0 = ns.pa[abs(ns.pb).argmin()]
    r1 = [sp for sp in ns.special_points if sp.type == PointType.R1]
    rows.append(ReportRow(
        "T12a", "NS curve of the wing-rock torus in (delta_stab, delta_a)",
        f"through delta_stab = {PAPER_TORUS_DEG} deg at delta_a = 0",
        f"{ns.n_points} points, delta_stab {_deg(a, ns.pa.min()):.2f} to {_deg(a, ns.pa.max()):.2f} deg, delta_a "
        f"{_deg(b, ns.pb.min()):.2f} to {_deg(b, ns.pb.max()):.2f} deg; delta_stab = {_deg(a, at0):.3f} deg at "
        f"delta_a = 0; angle {max(ns.theta.min(), 0.0):.3f} to {ns.theta.max():.3f} rad",
        f"±{TOL_TORUS_DEG} deg", abs(_deg(a, at0) - PAPER_TORUS_DEG) <= TOL_TORUS_DEG, dt,
        f"ends: {ns.stop_reason}; R1: " + ("; ".join(f"{_where(sp, ns.parameter_names)} {sp.status.value}"
                                           for sp in r1) or "none") + f"; figure {path}"))
    timings = ", ".join(f"{k} {v:.1f}" for k, v in res.timings.items())
    for k, lpc in enumerate(c for c in res.curves if c.kind == "LPC curve"):
        pts = ("; ".join(f"{sp.type.value} {_where(sp, lpc.parameter_names)} {sp.status.value}"
                         for sp in lpc.special_points) or "no codim-2 point")
        rows.append(ReportRow(
            f"T12{'bcd'[k]}", "fold of cycles (LPC) curve through an R1 where the NS curve ends", "not in the paper",
            f"{lpc.n_points} points, delta_stab {_deg(a, lpc.pa.min()):.2f} to {_deg(a, lpc.pa.max()):.2f} deg; {pts}",
            "", None, None, f"ends: {lpc.stop_reason}; timings (s) {timings}"))
    return rows
