"""Figure 2: wing-rock limit cycles from the Hopf point of the symmetric branch to the torus bifurcation (target T2)."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from f4bif import units
from f4bif.figures import case_path
from f4bif.io.case import load_case
from f4bif.report import ReportRow
from f4bif.results import PeriodicBranch, PointType
from f4bif.runs.periodic import run_periodic

PAPER_TORUS_DEG = -11.8
TOL_TORUS_DEG = 0.6
PAPER_ALPHA_RANGE = (21.0, 22.0)     # deg, alpha reached in the cycle at the torus point
PAPER_PHI_AMP = 30.0                 # deg, +-
PAPER_BETA_AMP = 10.0                # deg, +-
TOL_AMP = 0.30                       # relative


def half_range(pb: PeriodicBranch, sp, name: str) -> float:
    """Half the peak-to-peak excursion of a state over the located orbit (display units)."""
    k = list(pb.state_names).index(name)
    return float(units.to_display(name, 0.5 * (np.asarray(sp.data["state_max"])[k] - np.asarray(sp.data["state_min"])[k])))


def wing_rock_summary(eq, pb: PeriodicBranch) -> dict:
    """The numbers of target T2 measured on an equilibrium branch and its Hopf cycle family."""
    hbs = sorted((s for s in eq.special_points if s.type == PointType.HB), key=lambda s: s.index)
    hb = hbs[0] if hbs else None
    name = pb.parameter_name
    lpc = [s for s in pb.special_points if s.type == PointType.LPC]
    ns = [s for s in pb.special_points if s.type == PointType.NS]
    out = {"l1": None if hb is None else hb.data.get("lyapunov"),
           "hopf_deg": None if hb is None else float(units.to_display(name, hb.parameter[name])),
           "lpc_deg": [float(units.to_display(name, s.parameter[name])) for s in lpc],
           "stable_after": bool(pb.stable[1:].any()),
           "born_stable": bool(pb.n_points > 2 and pb.stable[1:3].all()), "torus": None}
    if ns:
        s = ns[0]
        ia = list(pb.state_names).index("alpha")
        amps = {n: half_range(pb, s, n) for n in ("p", "q", "r", "phi", "beta")}
        out["torus"] = dict(delta=float(units.to_display(name, s.parameter[name])),
                            alpha_max=float(units.to_display("alpha", np.asarray(s.data["state_max"])[ia])),
                            alpha_min=float(units.to_display("alpha", np.asarray(s.data["state_min"])[ia])),
                            period=float(s.data["period"]), status=s.status.value, angle=s.data.get("ns_angle"),
                            **{f"{k}_amp": v for k, v in amps.items()})
    return out


def cycle_at(pb: PeriodicBranch, p: float) -> dict | None:
    """Amplitudes (display units) of the computed orbit nearest the parameter value p (internal)."""
    if pb.n_points < 2:
        return None
    k = int(np.argmin(np.abs(pb.parameter[1:] - p))) + 1
    names = list(pb.state_names)
    half = lambda n: float(units.to_display(n, 0.5 * (pb.state_max[k, names.index(n)] - pb.state_min[k, names.index(n)])))
    return dict(delta=float(units.to_display(pb.parameter_name, pb.parameter[k])),
                alpha_max=float(units.to_display("alpha", pb.state_max[k, names.index("alpha")])),
                phi_amp=half("phi"), beta_amp=half("beta"), stable=bool(pb.stable[k]))


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    results_dir = pathlib.Path(results_dir)
    case = load_case(case_path("fig2_wing_rock"))
    res = run_periodic(case, output=str(results_dir / "fig2_wing_rock.h5"), plots=True)
    dt = time.perf_counter() - t0
    eq, pb = res.branches[0], res.periodic[0]
    m = wing_rock_summary(eq, pb)
    l1 = m["l1"]
    super_ok = (l1 is not None and l1 < 0) and m["born_stable"]
    lpc_note = ("LPC at " + ", ".join(f"{v:.5f}" for v in m["lpc_deg"]) + " deg") if m["lpc_deg"] else "no LPC"
    rows = [ReportRow("T2a", "wing-rock Hopf is supercritical (stable cycles born at the Hopf)", "supercritical",
                      f"l1 = {l1:.3g}; first cycles stable: {m['born_stable']}; {lpc_note}" if l1 is not None
                      else "no Hopf point", "l1 < 0, small cycles stable", super_ok, dt,
                      f"{pb.n_points} orbits, NTST={pb.options.get('ntst')}, NCOL={pb.options.get('ncol')}, "
                      f"periodic continuation {res.timings.get('periodic_s', float('nan')):.1f} s")]
    t = m["torus"]
    if t is None:
        rows.append(ReportRow("T2b", "torus bifurcation of the wing-rock cycle", f"delta_stab = {PAPER_TORUS_DEG} deg",
                              f"no NS found ({pb.stop_reason})", f"±{TOL_TORUS_DEG} deg", False))
        c = cycle_at(pb, float(units.from_display(pb.parameter_name, PAPER_TORUS_DEG)))
        if c is not None:
            rows.append(ReportRow("T2c-e", "cycle at the paper's torus delta_stab (no torus found here)",
                                  f"alpha {PAPER_ALPHA_RANGE[0]:g}-{PAPER_ALPHA_RANGE[1]:g} deg, phi ±{PAPER_PHI_AMP:g}, "
                                  f"beta ±{PAPER_BETA_AMP:g} deg",
                                  f"alpha max {c['alpha_max']:.2f} deg, phi ±{c['phi_amp']:.1f}, beta ±{c['beta_amp']:.1f} deg",
                                  "judged at the torus point only", None, None,
                                  f"orbit at delta_stab = {c['delta']:.2f} deg, stable: {c['stable']}"))
        return rows
    lo_a, hi_a = PAPER_ALPHA_RANGE
    rows += [
        ReportRow("T2b", "torus (NS) bifurcation of the wing-rock cycle", f"delta_stab = {PAPER_TORUS_DEG} deg",
                  f"{t['delta']:.2f} deg ({t['status']})", f"±{TOL_TORUS_DEG} deg",
                  abs(t["delta"] - PAPER_TORUS_DEG) <= TOL_TORUS_DEG, None,
                  f"period {t['period']:.3f} s, critical multiplier angle {t['angle']:.3f} rad"),
        ReportRow("T2c", "alpha reached in the cycle at the torus point", f"{lo_a:g}-{hi_a:g} deg",
                  f"{t['alpha_max']:.2f} deg (min {t['alpha_min']:.2f})", "in the range",
                  lo_a <= t["alpha_max"] <= hi_a),
        ReportRow("T2d", "phi amplitude at the torus point", f"±{PAPER_PHI_AMP:g} deg", f"±{t['phi_amp']:.1f} deg",
                  f"±{TOL_AMP:.0%}", abs(t["phi_amp"] - PAPER_PHI_AMP) <= TOL_AMP * PAPER_PHI_AMP),
        ReportRow("T2e", "beta amplitude at the torus point", f"±{PAPER_BETA_AMP:g} deg", f"±{t['beta_amp']:.1f} deg",
                  f"±{TOL_AMP:.0%}", abs(t["beta_amp"] - PAPER_BETA_AMP) <= TOL_AMP * PAPER_BETA_AMP),
        ReportRow("T2f", "the cycle is roll-dominated", "roll rate predominant",
                  f"p ±{t['p_amp']:.0f}, q ±{t['q_amp']:.0f}, r ±{t['r_amp']:.0f} deg/s", "p > q, r",
                  t["p_amp"] > max(t["q_amp"], t["r_amp"])),
    ]
    return rows
