"""Figure 6: exact sensitivity of the second-smallest real eigenvalue of branch A to delta_r, against delta_stab."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from f4bif import units
from f4bif.figures.fig1_baseline import CASE, run_labelled
from f4bif.plot import style
from f4bif.report import ReportRow

IMAG_TOL = 1e-8


def second_smallest_real(branch) -> tuple[np.ndarray, np.ndarray]:
    """Per point: index of the real eigenvalue with the second-smallest magnitude (-1 if none) and its value."""
    ev = np.asarray(branch.eigenvalues)
    mag = np.where(np.abs(ev.imag) < IMAG_TOL, np.abs(ev.real), np.inf)
    order = np.argsort(mag, axis=1)
    k = order[:, 1]
    ok = np.isfinite(mag[np.arange(ev.shape[0]), k])
    return np.where(ok, k, -1), np.where(ok, ev.real[np.arange(ev.shape[0]), k], np.nan)


def sensitivity_to(branch, name: str, k: np.ndarray) -> np.ndarray:
    """d lambda_k / d control (1/s per deg) along the branch, from the engine's stored sensitivities."""
    j = list(branch.sensitivity_names).index(name)
    s = np.asarray(branch.sensitivities)[np.arange(branch.n_points), np.maximum(k, 0), j]
    per_deg = 1.0 / float(units.to_display(name, 1.0))
    return np.where(k >= 0, np.real(s) * per_deg, np.nan)


def save_figure(path: str, d_stab_deg, sens, lam, others: dict[str, np.ndarray] | None = None) -> str:
    plt = style.pyplot()
    others = others or {}
    rows = 3 if others else 2
    fig, axes = plt.subplots(rows, 1, figsize=(6.4, 2.8 * rows), sharex=True)
    a1, a2 = axes[0], axes[1]
    a1.plot(d_stab_deg, lam, ".", ms=2.5, color="C1")
    a1.set_ylabel("second-smallest real\neigenvalue [1/s]")
    a1.grid(True, alpha=0.3)
    a2.plot(d_stab_deg, sens, ".", ms=2.5, color="C3")
    a2.set_ylabel(r"$\partial\lambda / \partial\delta_r$" + "\n[1/s per deg]")
    a2.grid(True, alpha=0.3)
    if others:
        a3 = axes[2]
        for i, (name, v) in enumerate(others.items()):
            a3.plot(d_stab_deg, v, ".", ms=2.5, color=f"C{i + 4}",
                    label=r"$\partial\lambda / \partial$" + style.SYMBOLS.get(name, name))
        a3.set_ylabel("sensitivity to the symmetric\ncontrols [1/s per deg]")
        a3.legend(fontsize=8)
        a3.grid(True, alpha=0.3)
    axes[-1].set_xlabel(style.axis_label("delta_stab"))
    a1.set_title(r"Fig. 6: sensitivity of the second-smallest real eigenvalue to $\delta_r$ (branch A, exact)",
                 fontsize=9)
    fig.tight_layout()
    return style.save_figure(fig, path)


def run(results_dir: pathlib.Path) -> list[ReportRow]:
    t0 = time.perf_counter()
    results_dir = pathlib.Path(results_dir)

    def edit(text: str) -> str:
        return text.replace("discover: true", "discover: false").replace("sensitivities: false", "sensitivities: true")

    _, res = run_labelled(CASE, results_dir, text_edit=edit, out_name="fig6_sensitivity")
    a = res.branches[0]
    if a.sensitivities is None or "delta_r" not in a.sensitivity_names:
        return [ReportRow("F6", "eigenvalue sensitivity to delta_r on branch A", "noisy, from differencing",
                          "no sensitivities stored", "", False, time.perf_counter() - t0)]
    k, lam = second_smallest_real(a)
    sens = sensitivity_to(a, "delta_r", k)
    d_stab = units.to_display("delta_stab", a.parameter)
    # beside it, the same eigenvalue's (non-zero, smooth) sensitivity to the symmetric controls
    others = {c: sensitivity_to(a, c, k) for c in ("delta_stab", "delta_tv") if c in a.sensitivity_names}
    save_figure(str(results_dir / "fig6_sensitivity.png"), d_stab, sens, lam, others)
    big = float(np.nanmax(np.abs(sens)))
    lam_scale = float(np.nanmax(np.abs(lam)))
    return [ReportRow("F6", "sensitivity of the second-smallest real eigenvalue to delta_r on branch A",
                      "values with significant numerical noise (simple differencing)",
                      f"max |d lambda/d delta_r| = {big:.2e} 1/s per deg (eigenvalues up to {lam_scale:.3f} 1/s)",
                      "", None, time.perf_counter() - t0,
                      "exact sensitivities from the engine; on an exactly symmetric branch every eigenvalue is an "
                      "even function of the antisymmetric control delta_r, so its first derivative vanishes: the "
                      "computed values are zero to rounding, and the paper's noisy curve reflects its differencing")]
