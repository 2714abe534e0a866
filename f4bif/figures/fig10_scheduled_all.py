"""Figure 10: every equilibrium branch of the scheduled system — does part of the steep-spin branch become stable (target T7)?"""

from __future__ import annotations

import pathlib
import re
import time

import numpy as np

from f4bif import units
from f4bif.calibration.branches import ORDER, label_branches
from f4bif.figures import case_path
from f4bif.figures.fig1_baseline import located_folds
from f4bif.figures.fig8_scheduled import run_scheduled_case, scheduled_case
from f4bif.io.case import load_case_text
from f4bif.plot.diagrams import save_diagram
from f4bif.plot.schedule import save_scheduled_diagram
from f4bif.report import ReportRow
from f4bif.runs.common import plot_file
from f4bif.runs.continue_ import run_continue

SPIN_RATE = 5.0 * np.pi / 180      # |p| or |r| above this (rad/s) on a branch at alpha > 0: a spin branch


def spin_branches(branches, min_rate: float = SPIN_RATE):
    """Branches at positive alpha with a sustained rotation (median |p| + |r| > min_rate)."""
    out = []
    for b in branches:
        names = list(b.state_names)
        a = b.states[:, names.index("alpha")]
        rate = np.abs(b.states[:, names.index("p")]) + np.abs(b.states[:, names.index("r")])
        if b.n_points and np.median(a) > 0 and np.median(rate) > min_rate:
            out.append(b)
    return out


def describe(b) -> dict:
    names = list(b.state_names)
    deg = lambda n, v: np.asarray(units.to_display(n, v), float)
    a = deg("alpha", b.states[:, names.index("alpha")])
    p = deg("p", b.states[:, names.index("p")])
    d = deg(b.parameter_name, b.parameter)
    st = np.asarray(b.stable, bool)
    max_re = np.max(b.eigenvalues.real, axis=1) if b.eigenvalues is not None else np.full(b.n_points, np.nan)
    out = {"id": b.id, "label": b.label, "alpha": (a.min(), a.max()), "p": (p.min(), p.max()), "n_stable": int(st.sum()),
           "min_max_re": float(np.min(max_re)),
           "folds": located_folds(b)}
    if st.any():
        out.update(stable_alpha=(a[st].min(), a[st].max()), stable_par=(d[st].min(), d[st].max()))
    return out


def _folds_text(head: str, folds, tail: str = "") -> str:
    """`head` + "delta_stab/alpha, ..." (deg) + `tail` for a list of folds; empty without folds."""
    return head + ", ".join(f"{d:.2f}/{a:.2f}" for d, a in folds) + tail if folds else ""


def _in_letter_order(branches):
    """Branches in the order of their letters (A, C, D, E, I), so that each letter keeps its colour."""
    return sorted(branches, key=lambda b: (ORDER.index(b.label) if b.label in ORDER else len(ORDER), b.id))


def _redraw_case_plots(res, results_dir: pathlib.Path) -> None:
    """The case's own diagrams again, now with the branch letters (the result file keeps its ids)."""
    case = scheduled_case("fig10_scheduled_all", results_dir)
    branches = _in_letter_order(res.branches)
    for p in case.plots:
        save_diagram(plot_file(res.h5_path, p, f"{p['y']}_vs_{p['x']}"), branches, x=p["x"], y=[p["y"]],
                     title=p.get("title"))


def original_spins(results_dir: pathlib.Path) -> list[dict]:
    """The same discovery on the original system (schedule off), for comparison; written to
    <results_dir>/fig10_original_all.h5."""
    p = case_path("fig10_scheduled_all")
    text = re.sub(r"(?m)^schedules:\n(?:  - [^\n]*\n)+", "", p.read_text())
    if "schedules:" in text or "discover: true" not in text:
        raise ValueError("could not derive the unscheduled case from fig10_scheduled_all.yaml")
    text = text.replace("name: fig10_scheduled_all", "name: fig10_original_all")
    case = load_case_text(text, file=str(p), base_dir=str(p.parent))
    res = run_continue(case, output=str(pathlib.Path(results_dir) / "fig10_original_all.h5"), plots=False)
    return [describe(b) for b in spin_branches(res.branches)]


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    # A trim, C steep spin, D flat spin, E autorotation, I inverted: the labels are written to the result file
    study = run_scheduled_case("fig10_scheduled_all", results_dir, labeller=label_branches)
    res, sched = study.run, study.schedule
    _redraw_case_plots(res, results_dir)
    spins = [describe(b) for b in spin_branches(res.branches)]
    try:
        t = study.transition(units.from_display("delta_stab", -8.0))
        for yname in ("alpha", "p"):
            save_scheduled_diagram(str(pathlib.Path(results_dir) / f"fig10_scheduled_all_{yname}.png"),
                                   res.branches[:1] + _in_letter_order(res.branches[1:]), t, sched, y=yname,
                                   title="scheduled system, all branches (paper fig. 10)")
    except ValueError:       # the main branch has no transition: the case's own plots remain
        pass
    dt = time.perf_counter() - t0
    nb = len(res.branches)
    if not spins:
        return [ReportRow("T7", "scheduled system, all branches: part of the steep-spin branch becomes stable",
                          "part of the steep spin stable, near the new high-alpha region",
                          f"no spin branch found among {nb} branches", "a stable spin segment", False, dt)]
    stable = [s for s in spins if s["n_stable"] and s["label"] == "C"]
    desc = "; ".join(f"branch {s['id']} ({s['label']}): alpha {s['alpha'][0]:.1f}-{s['alpha'][1]:.1f} deg, p {s['p'][0]:.0f} to "
                     f"{s['p'][1]:.0f} deg/s, min over the branch of max Re lambda {s['min_max_re']:.3f} 1/s"
                     + _folds_text(", located folds (LP) delta_stab/alpha (deg) ", s["folds"])
                     for s in spins)
    try:
        orig = original_spins(results_dir)
        desc += "; original system (schedule off): " + ("; ".join(
            f"alpha {o['alpha'][0]:.1f}-{o['alpha'][1]:.1f} deg, min max Re lambda {o['min_max_re']:.3f} 1/s, "
            f"{o['n_stable']} stable points" for o in orig) or "no spin branch found")
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as err:   # a note; the row stands without it
        desc += f"; original-system comparison failed ({type(err).__name__}: {err})"
    if stable:
        s = stable[0]
        (a0, a1), (d0, d1) = s["stable_alpha"], s["stable_par"]
        ours = (f"steep spin C (branch {s['id']}) stable for alpha {a0:.1f}-{a1:.1f} deg, "
                f"delta_stab {d0:.1f} to {d1:.1f} deg")
        inside = [f for f in s["folds"] if a0 - 1.0 <= f[1] <= a1 + 1.0]
        ours += _folds_text(", next to the folds (LP) at ", inside, " deg")
    else:
        others = ", ".join(str(s["label"]) for s in spins if s["n_stable"])
        ours = (f"no stable segment on the steep spin C ({len(spins)} spin branch(es)"
                + (f"; stable points on {others}" if others else ", all unstable") + ")")
    return [ReportRow("T7", "scheduled system, all branches: part of the steep-spin branch becomes stable",
                      "part of the steep spin stable, near the new high-alpha region", ours,
                      "a stable spin segment", bool(stable), dt, f"{nb} branches; {desc}")]
