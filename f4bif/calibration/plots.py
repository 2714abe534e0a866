"""Plots of every reconstructed coefficient against alpha (knots marked) for docs/reconstruction.md."""

from __future__ import annotations

import argparse
import os
import pathlib

import numpy as np

from f4bif.calibration import knots as K
from f4bif.calibration import reconstruct as R

GROUPS = {
    "lift_drag": ("CL_0", "CL_de", "CL_q", "CD_0", "CD_de"),
    "side_force": ("CY_beta", "CY_da", "CY_dr", "CY_p", "CY_r"),
    "rolling": ("Cl_beta", "Cl_da", "Cl_dr", "Cl_p", "Cl_r"),
    "pitching": ("Cm_0", "Cm_de", "Cm_q", "Cm_adot"),
    "yawing": ("Cn_beta", "Cn_da", "Cn_dr", "Cn_p", "Cn_r"),
}


def _plt():
    import matplotlib  # deferred: matplotlib is heavy; only plotting needs it
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"), force=False)
    import matplotlib.pyplot as plt  # deferred: matplotlib is heavy; only plotting needs it
    return plt


def group_figure(names, tab, ks, draft):
    plt = _plt()
    fig, axes = plt.subplots(len(names), 1, figsize=(7.0, 1.9 * len(names)), sharex=True)
    a = R.ALPHA_GRID_DEG
    for ax, n in zip(np.atleast_1d(axes), names):
        v = tab[n] if tab[n].ndim == 1 else tab[n][:, int(np.argmin(np.abs(R.grids()[n][1])))]   # 2-D: s = 0
        ax.plot(a, v, "-", color="C0", lw=1.4, label="table (2-deg samples)")
        ka, kv = np.array(ks[n]).T
        ax.plot(ka, kv, "o", color="C0", ms=3.5, label="knots")
        moved = [(x, y) for (x, y), (_, y0) in zip(ks[n], draft[n]) if y != y0]
        if moved:
            ma, mv = np.array(moved).T
            ax.plot(ma, mv, "o", color="C3", ms=5, mfc="none", label="fitted knots")
            d = R.curve(draft[n])(a)
            ax.plot(a, d, ":", color="C7", lw=1.0, label="draft before the fit")
        ax.axhline(0.0, color="k", lw=0.5)
        for x in (19.4, 40.0, 53.0):
            ax.axvline(x, color="0.85", lw=0.6, zorder=0)
        ax.set_ylabel(f"{n}\n[{K.UNITS[n]}]", fontsize=8)
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="best")
    np.atleast_1d(axes)[-1].set_xlabel("alpha [deg]")
    np.atleast_1d(axes)[-1].set_xlim(-90, 110)
    fig.tight_layout()
    return fig


def beta_figure(tab):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    b = R.grids()["Cl_beta"][1]
    for alpha in (0, 10, 19.4, 25, 40, 60):
        row = np.array([np.interp(alpha, R.ALPHA_GRID_DEG, tab["Cl_beta"][:, j]) for j in range(b.size)])
        ax.plot(b, row * np.radians(b), "-o", ms=3, label=f"alpha = {alpha:g} deg")
    ax.set_xlabel("beta [deg]")
    ax.set_ylabel("Cl_beta(alpha, beta) * beta")
    ax.set_title("rolling moment due to sideslip (dihedral effect saturating at large |beta|)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def write_all(out_dir: pathlib.Path) -> list[pathlib.Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    ks, draft, tab = R.knot_set(), R.knot_set(use_fit=False), R.tables()
    paths = []
    for gname, names in GROUPS.items():
        fig = group_figure(names, tab, ks, draft)
        p = out_dir / f"coeff_{gname}.png"
        fig.savefig(p, dpi=110)
        paths.append(p)
    fig = beta_figure(tab)
    p = out_dir / "coeff_Cl_beta_vs_beta.png"
    fig.savefig(p, dpi=110)
    paths.append(p)
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("out", nargs="?", default="docs/img", type=pathlib.Path)
    for p in write_all(ap.parse_args(argv).out):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
