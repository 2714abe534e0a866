"""Figure 1: every equilibrium branch of the baseline model against delta_stab, labelled A-E (targets T1, T1b, T3)."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from f4bif import units
from f4bif.calibration.branches import (
    NAMES,
    ORDER,
    alpha_range_deg,
    label_branches,
    spin_sense,
)
from f4bif.figures import case_path
from f4bif.io.case import load_case_text
from f4bif.io.hdf5 import read_results
from f4bif.plot.diagrams import save_diagram
from f4bif.report import ReportRow
from f4bif.results import PointType
from f4bif.runs import build
from f4bif.runs.continue_ import run_continue

CASE = "fig1_baseline"
# paper values and the tolerances the report judges them by (display units)
HOPF_DELTA, HOPF_DELTA_TOL = -8.5, 0.3
HOPF_ALPHA, HOPF_ALPHA_TOL = 19.4, 0.5
HOPF_FREQ, HOPF_FREQ_REL = 5.51, 0.05
TRIM_DELTA, TRIM_ALPHA, TRIM_ALPHA_TOL = -8.0, 18.6, 0.5
SPIN_RANGES = {"C": (35.0, 65.0), "D": (65.0, 90.0), "I": (-62.0, -48.0)}


def run_labelled(name: str, results_dir: pathlib.Path, text_edit=None, out_name: str | None = None):
    """Run `f4bif continue` on cases/<name>.yaml with the branches named (A, C, D, E, I) before the HDF5
    result is written; returns (case, ContinueResult)."""
    p = case_path(name)
    text = p.read_text() if text_edit is None else text_edit(p.read_text())
    case = load_case_text(text, file=str(p), base_dir=str(p.parent))
    h5 = str(pathlib.Path(results_dir) / f"{out_name or name}.h5")
    res = run_continue(case, output=h5, plots=False, labeller=label_branches)
    return case, res


def baseline_branch_a(results_dir: pathlib.Path):
    """Branch A of results/fig1_baseline.h5 (written by this figure; run here if absent)."""
    h5 = pathlib.Path(results_dir) / f"{CASE}.h5"
    if not h5.is_file():
        run_labelled(CASE, results_dir)
    res = read_results(str(h5))
    main = [b for b in res.branches if b.label == "A"] or res.branches[:1]
    return main[0]


def first_hopf(branch):
    hb = sorted((s for s in branch.special_points if s.type == PointType.HB), key=lambda s: s.index)
    return hb[0] if hb else None


def lateral_share(branch, sp) -> float:
    """Share of p, r, beta, phi in |eigenvector|^2 (V scaled by the trim speed)."""
    v = np.abs(np.asarray(sp.data["eigenvector"], complex))
    names = list(branch.state_names)
    v[names.index("V")] /= sp.state[names.index("V")]
    return float(sum(v[names.index(n)] ** 2 for n in ("p", "r", "beta", "phi")) / np.sum(v ** 2))


def trim_alpha_deg(case, branch, delta_deg: float) -> float:
    """alpha of the low-alpha trim at delta_stab = delta_deg, solved by Newton from the nearest point of A."""
    d_stab = units.from_display("delta_stab", delta_deg)
    low = branch.states[:, 3] < np.radians(25.0)
    i = int(np.argmin(np.where(low, np.abs(branch.parameter - d_stab), np.inf)))
    u = np.array([d_stab, 0.0, 0.0, case.controls.get("thrust", 60000.0), case.controls.get("delta_tv", 0.0)])
    return float(units.to_display("alpha", build.trim(case, u, branch.states[i])[3]))


def t1_rows(case, main, dt) -> list[ReportRow]:
    hb = first_hopf(main)
    if hb is None:
        return [ReportRow("T1", "first instability of the trim branch: Hopf", "delta_stab -8.5 deg, alpha 19.4 deg",
                          "no Hopf point", "", False, dt)]
    d_stab = float(units.to_display("delta_stab", hb.parameter["delta_stab"]))
    al = float(units.to_display("alpha", hb.state[3]))
    w = float(hb.data["frequency"])
    share = lateral_share(main, hb)
    a8 = trim_alpha_deg(case, main, TRIM_DELTA)
    return [
        ReportRow("T1a", "Hopf point on the trim branch A: delta_stab", f"{HOPF_DELTA} deg", f"{d_stab:.3f} deg",
                  f"±{HOPF_DELTA_TOL} deg", abs(d_stab - HOPF_DELTA) <= HOPF_DELTA_TOL, dt, f"status {hb.status.value}"),
        ReportRow("T1b", "Hopf point: alpha", f"{HOPF_ALPHA} deg", f"{al:.3f} deg", f"±{HOPF_ALPHA_TOL} deg",
                  abs(al - HOPF_ALPHA) <= HOPF_ALPHA_TOL),
        ReportRow("T1c", "Hopf point: frequency of the critical pair", f"{HOPF_FREQ} rad/s", f"{w:.3f} rad/s",
                  f"±{HOPF_FREQ_REL:.0%}", abs(w - HOPF_FREQ) <= HOPF_FREQ_REL * HOPF_FREQ),
        ReportRow("T1d", "Hopf mode is lateral-directional (p, r, beta, phi dominate)", "lateral-directional",
                  f"p, r, beta, phi carry {share:.4f} of |v|^2", "> 0.95", share > 0.95),
        ReportRow("T1e", "trim alpha at delta_stab = -8 deg", f"{TRIM_ALPHA} deg", f"{a8:.3f} deg",
                  f"±{TRIM_ALPHA_TOL} deg", abs(a8 - TRIM_ALPHA) <= TRIM_ALPHA_TOL),
    ]


def located_folds(branch) -> list[tuple[float, float]]:
    """(delta_stab, alpha) in deg of the located folds (LP points) on a branch, in branch order."""
    return [(float(units.to_display("delta_stab", next(iter(sp.parameter.values())))),
             float(units.to_display("alpha", sp.state[3])))
            for sp in sorted(branch.special_points, key=lambda sp: sp.index)
            if sp.type == PointType.LP and sp.status.value == "located"]


def folds_note(brs) -> str:
    """The located folds of the branches turning one way (their mirror images have the same ones)."""
    folds = [f for b in brs if spin_sense(b) == 1 for f in located_folds(b)]
    if not folds:
        return ""
    return ("located folds (LP), delta_stab/alpha (deg): " + "; ".join(f"{d:.2f}/{a:.2f}" for d, a in folds)
            + " (the mirror images have the same)")


def t3_rows(groups) -> list[ReportRow]:
    rows = []
    for lab, paper in (("C", "steep spin, alpha ~35-65 deg, unstable, with mirror"),
                       ("D", "flat spin, alpha ~65-90 deg, unstable, with mirror"),
                       ("E", "autorotation at low alpha, p != 0, unstable"),
                       ("I", "inverted spin near alpha -55 ± 7 deg, unstable")):
        brs = groups.get(lab, [])
        if not brs:
            rows.append(ReportRow(f"T3{lab}", NAMES[lab], paper, "not found", "", False))
            continue
        lo = min(alpha_range_deg(b)[0] for b in brs)
        hi = max(alpha_range_deg(b)[1] for b in brs)
        p = max(float(np.degrees(np.max(np.abs(b.states[:, 0])))) for b in brs)
        unstable = all(not b.stable.any() for b in brs)
        mirror = {spin_sense(b) for b in brs} == {1, -1}
        ok = unstable and mirror
        if lab in SPIN_RANGES:
            ok = ok and SPIN_RANGES[lab][0] <= lo and hi <= SPIN_RANGES[lab][1]
        else:
            # the target asks for an autorotation branch at low alpha: at least one E branch lies within
            # |alpha| <= 30 deg; every E branch's range is listed, so a further rotating branch shows too
            ok = ok and any(max(abs(a) for a in alpha_range_deg(b)) <= 30.0 for b in brs)
        ranges = sorted({f"{alpha_range_deg(b)[0]:.1f} ... {alpha_range_deg(b)[1]:.1f}" for b in brs})
        notes = [f"branch alpha ranges (deg): {'; '.join(ranges)}" if len(ranges) > 1 else "",
                 folds_note(brs) if lab in SPIN_RANGES else ""]
        rows.append(ReportRow(f"T3{lab}", NAMES[lab], paper,
                              f"alpha {lo:.1f} ... {hi:.1f} deg, |p| up to {p:.0f} deg/s, "
                              f"{'all unstable' if unstable else 'HAS STABLE POINTS'}, "
                              f"{'with' if mirror else 'no'} mirror image ({len(brs)} branches)", "", ok,
                              note="; ".join(n for n in notes if n)))
    return rows


def labelled_diagram(name: str, results_dir: pathlib.Path, ys: list[str], title: str):
    """Run cases/<name>.yaml with labelled branches and draw them, A first, against delta_stab into
    <results_dir>/<name>.png; returns (case, RunResult, run time in s)."""
    t0 = time.perf_counter()
    results_dir = pathlib.Path(results_dir)
    case, res = run_labelled(name, results_dir)
    dt = time.perf_counter() - t0
    branches = sorted(res.branches, key=lambda b: (ORDER.index(b.label), b.id))
    save_diagram(str(results_dir / f"{name}.png"), branches, "delta_stab", ys, title=title)
    return case, res, dt


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    case, res, dt = labelled_diagram(CASE, results_dir, ["alpha", "beta", "p", "r"],
                                     "Fig. 1: equilibria (A trim, C/D spins, E autorotation, I inverted)")
    groups: dict = {}
    for b in res.branches:
        groups.setdefault(b.label, []).append(b)
    rows = t1_rows(case, groups["A"][0] if "A" in groups else res.branches[0], dt)
    rows += t3_rows(groups)
    return rows
