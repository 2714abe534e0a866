"""Figure 12 (not in the paper): the wing-rock torus continued in two parameters. The NS curve through the
torus point of figure 2 in (delta_stab, delta_a) with its Chenciner points (CH, where the torus changes
criticality), the LPC curve through the 1:1 resonance (R1) where it ends, and the LPC and PD curves through
whatever fold and flip points the wing-rock family of figure 2 meets in delta_stab. The family is figure
2's (read from its result file when that still matches the case and the model, else continued over the
whole delta_stab range again); its torus, fold and flip points carry their normal-form coefficients
(criticality). Curves are drawn solid where their orbits have no other unstable multiplier, dashed where
they have, the family's points as circles."""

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
    res = run_cycle_curves(case, SECOND, (lo, hi), whole_family=True, family_curves=True,
                           family_file=str(results_dir / "fig2_wing_rock.h5"))
    fam_pts = [sp for sp in res.family.special_points if sp.type in (PointType.NS, PointType.LPC, PointType.PD)]
    path = save_cycle_curves(str(results_dir / "fig12_cycles2.png"), res.curves, starts=fam_pts, by_stability=True,
                             title="Wing-rock torus (NS), folds (LPC) and flips (PD) of cycles")
    dt = time.perf_counter() - t0
    rows = []
    ns = next((c for c in res.curves if c.kind == "NS curve"), None)
    if ns is None:
        return [ReportRow("T12a", "NS curve of the wing-rock torus in (delta_stab, delta_a)",
                          f"through delta_stab = {PAPER_TORUS_DEG} deg at delta_a = 0", "no torus point on the family",
                          "", False, dt, res.family.stop_reason)]
    a, b = ns.parameter_names
    at0 = ns.pa[abs(ns.pb).argmin()]
    rows.append(ReportRow(
        "T12a", "NS curve of the wing-rock torus in (delta_stab, delta_a)",
        f"through delta_stab = {PAPER_TORUS_DEG} deg at delta_a = 0",
        f"{ns.n_points} points, delta_stab {_deg(a, ns.pa.min()):.2f} to {_deg(a, ns.pa.max()):.2f} deg, delta_a "
        f"{_deg(b, ns.pb.min()):.2f} to {_deg(b, ns.pb.max()):.2f} deg; delta_stab = {_deg(a, at0):.3f} deg at "
        f"delta_a = 0; angle {max(ns.theta.min(), 0.0):.3f} to {ns.theta.max():.3f} rad",
        f"±{TOL_TORUS_DEG} deg", abs(_deg(a, at0) - PAPER_TORUS_DEG) <= TOL_TORUS_DEG, dt,
        f"ends: {ns.stop_reason}; {_codim2(ns)}; figure {path}"))
    timings = ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}" for k, v in res.timings.items())
    lpcs = [c for c in res.curves if c.kind == "LPC curve" and c.id.startswith("LPC") and not c.id.startswith("LPCF")]
    for k, lpc in enumerate(lpcs):
        rows.append(ReportRow(
            "T12b" if k == 0 else f"T12b{k + 1}", "fold of cycles (LPC) curve through an R1 where the NS curve ends",
            "not in the paper", f"{lpc.n_points} points, delta_stab {_deg(a, lpc.pa.min()):.2f} to "
            f"{_deg(a, lpc.pa.max()):.2f} deg; {_codim2(lpc)}", "", None, None,
            f"ends: {lpc.stop_reason}; timings (s) {timings}"))
    ns_pts = [sp for sp in fam_pts if sp.type == PointType.NS]
    torus = ns_pts[0] if ns_pts else None
    rows.append(ReportRow(
        "T12c", "criticality of the wing-rock torus (NS normal form, Re d < 0: supercritical)", "not in the paper",
        _nf(torus, res.family.parameter_name) if torus is not None else "no torus point",
        "", None, None, "Re d of the periodic normal form, int_0^T <v, v> dt = 1 (MatCont's convention)"))
    met = [sp for sp in fam_pts if sp is not torus]
    family_curves = [c for c in res.curves if c.id.startswith(("LPCF", "PD"))]
    fam_name = res.family.parameter_name
    lo_f, hi_f = (_deg(fam_name, v) for v in (res.family.parameter.min(), res.family.parameter.max()))
    rows.append(ReportRow(
        "T12d", "LPC, PD and further NS points of the wing-rock family in delta_stab, continued in "
        "(delta_stab, delta_a)", "not in the paper",
        "; ".join(_nf(sp, fam_name) for sp in met) or "none besides the torus",
        "", None, None,
        f"family over delta_stab {lo_f:.2f} to {hi_f:.2f} deg ({res.family.stop_reason}; "
        f"{res.timings.get('family_source')}); curves: "
        + ("; ".join(f"{c.kind} {c.id}: {c.n_points} points, {_codim2(c)}, ends: {c.stop_reason}"
                     for c in family_curves) or "none")))
    return rows


def _codim2(c) -> str:
    return ("; ".join(f"{sp.type.value} {_where(sp, c.parameter_names)} {sp.status.value}" for sp in c.special_points)
            or "no codim-2 point")


def _nf(sp, name: str) -> str:
    """`TYPE at delta_stab = x deg: coefficient (criticality)` of a family point."""
    sym = {"NS": "Re d", "PD": "c", "LPC": "b"}[sp.type.value]
    where = f"{sp.type.value} at {name} = {_deg(name, sp.parameter[name]):.3f} deg"
    if "normal_form" not in sp.data:
        return f"{where} ({sp.status.value}; no normal form)"
    crit = sp.data.get("criticality")
    return f"{where}: {sym} = {sp.data['normal_form']:.4g}" + (f" ({crit})" if crit else "")
