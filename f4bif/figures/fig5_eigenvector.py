"""Figure 5: the eigenvector of the critical complex pair at the Hopf point of branch A (lateral-directional mode)."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from f4bif import units
from f4bif.figures.fig1_baseline import baseline_branch_a, first_hopf, lateral_share
from f4bif.plot import style
from f4bif.report import ReportRow

PAPER_EIG = complex(-0.008, 5.51)


def display_magnitudes(branch, sp) -> tuple[list[str], np.ndarray]:
    """|eigenvector| per state in display units (deg, deg/s; V as a fraction of the trim speed),
    normalised to the largest component."""
    v = np.abs(np.asarray(sp.data["eigenvector"], complex))
    names = list(branch.state_names)
    out = np.array([v[i] / sp.state[i] if n == "V" else abs(units.to_display(n, v[i])) for i, n in enumerate(names)])
    return names, out / np.max(out)


def save_figure(path: str, names, mags, eig) -> str:
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.bar(range(len(names)), mags, color="C0")
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels([n if n != "V" else "V/V0" for n in names])
    ax.set_ylabel("|eigenvector| (deg, deg/s; normalised)")
    ax.set_title(f"Fig. 5: eigenvector of the critical pair {eig.real:+.4f} ± {abs(eig.imag):.3f}i at the Hopf point",
                 fontsize=9)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return style.save_figure(fig, path)


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    results_dir = pathlib.Path(results_dir)
    a = baseline_branch_a(results_dir)
    hb = first_hopf(a)
    if hb is None or "eigenvector" not in hb.data:
        return [ReportRow("F5", "eigenvector of the critical pair at the Hopf point", "lateral-directional",
                          "no Hopf point with an eigenvector", "", False, time.perf_counter() - t0)]
    names, mags = display_magnitudes(a, hb)
    eig = complex(hb.data.get("critical_eigenvalue", complex(0.0, hb.data["frequency"])))
    save_figure(str(results_dir / "fig5_eigenvector.png"), names, mags, eig)
    share = lateral_share(a, hb)
    big = ", ".join(f"{n} {m:.2f}" for n, m in sorted(zip(names, mags), key=lambda t: -t[1]) if m > 0.01)
    return [ReportRow("F5", "critical eigenvalue and mode at the Hopf point of A",
                      f"{PAPER_EIG.real:+.3f} ± {PAPER_EIG.imag:.2f}i, p, r, beta, phi dominate",
                      f"{eig.real:+.1e} ± {abs(eig.imag):.3f}i; {big}", "lateral share > 0.95", share > 0.95,
                      time.perf_counter() - t0, "alpha, theta, V and q components are zero to rounding: the "
                      "reconstruction is exactly symmetric, so the lateral mode decouples at symmetric trim")]
