"""Figure 4: alpha against delta_stab on branch A, with its smallest real eigenvalue and least-damped complex pair."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from f4bif import units
from f4bif.figures.fig1_baseline import baseline_branch_a, first_hopf
from f4bif.plot import style
from f4bif.report import ReportRow

IMAG_TOL = 1e-8      # 1/s: |Im| below this counts as a real eigenvalue


def smallest_eigenvalues(branch) -> tuple[np.ndarray, np.ndarray]:
    """Per point: the real eigenvalue of smallest magnitude, and the largest real part among the complex
    eigenvalues (the least-damped pair). As in the paper no eigenvalue is tracked, hence the jumps."""
    ev = np.asarray(branch.eigenvalues)
    real = np.where(np.abs(ev.imag) < IMAG_TOL, ev.real, np.nan)
    cplx = np.where(np.abs(ev.imag) >= IMAG_TOL, ev.real, np.nan)
    k_r = np.nanargmin(np.where(np.isnan(real), np.inf, np.abs(real)), axis=1)
    k_c = np.nanargmax(np.where(np.isnan(cplx), -np.inf, cplx), axis=1)
    rows = np.arange(ev.shape[0])
    return real[rows, k_r], cplx[rows, k_c]


def save_figure(path: str, branch, lam_r, re_c) -> str:
    plt = style.pyplot()
    d_stab = units.to_display("delta_stab", branch.parameter)
    al = units.to_display("alpha", branch.states[:, 3])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    st = np.asarray(branch.stable, bool)
    for mask, kw in ((st, style.STABLE), (~st, style.UNSTABLE)):
        a1.plot(np.where(mask, d_stab, np.nan), np.where(mask, al, np.nan), color="C0", **kw)
    hb = first_hopf(branch)
    if hb is not None:
        a1.plot([units.to_display("delta_stab", hb.parameter["delta_stab"])], [units.to_display("alpha", hb.state[3])],
                color="C0", linestyle="none", **style.MARKERS["HB"])
    a1.set_ylabel(style.axis_label("alpha"))
    a1.set_title("Fig. 4a: symmetric branch A", fontsize=9)
    a2.plot(d_stab, lam_r, ".", ms=2.5, color="C1", label="smallest real eigenvalue")
    a2.plot(d_stab, re_c, ".", ms=2.5, color="C2", label="real part of least-damped complex pair")
    a2.axhline(0.0, color="k", lw=0.6)
    real_ends = np.nonzero(np.isfinite(lam_r))[0]
    if real_ends.size and real_ends.size < lam_r.size:       # say where the real eigenvalue is gone
        gone = d_stab[~np.isfinite(lam_r)]
        a2.text(0.01, 0.03, f"no real eigenvalue on branch A for delta_stab {np.nanmin(gone):.1f} ... "
                f"{np.nanmax(gone):.1f} deg\n(every eigenvalue there is one of a complex pair)",
                transform=a2.transAxes, fontsize=7, va="bottom",
                bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9))
    a2.set_ylabel("eigenvalue [1/s]")
    a2.set_xlabel(style.axis_label("delta_stab"))
    a2.set_ylim(-0.6, 0.4)
    a2.legend(fontsize=8)
    a2.set_title("Fig. 4b: eigenvalues nearest the imaginary axis", fontsize=9)
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    return style.save_figure(fig, path)


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    results_dir = pathlib.Path(results_dir)
    a = baseline_branch_a(results_dir)
    lam_r, re_c = smallest_eigenvalues(a)
    save_figure(str(results_dir / "fig4_eigenvalues.png"), a, lam_r, re_c)
    d_stab = units.to_display("delta_stab", a.parameter)
    # where the least-damped complex pair crosses zero (first crossing from the low-alpha end)
    order = np.argsort(a.states[:, 3])
    s = np.sign(re_c[order])
    k = np.nonzero((s[:-1] < 0) & (s[1:] > 0))[0]
    cross = f"{d_stab[order][k[0]]:.2f} ... {d_stab[order][k[0] + 1]:.2f} deg (between points)" if k.size else "none"
    low = a.states[:, 3] < np.radians(15.0)
    return [ReportRow("F4", "least-damped complex pair on branch A crosses zero (the Hopf of T1)",
                      "at delta_stab = -8.5 deg", cross, "", None, time.perf_counter() - t0,
                      f"smallest real eigenvalue below alpha 15 deg: {np.nanmax(lam_r[low]):.4f} ... "
                      f"{np.nanmin(lam_r[low]):.4f} 1/s")]
