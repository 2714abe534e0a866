"""Time histories against time, and trajectories projected onto an equilibrium diagram (e.g. alpha against delta_stab)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from f4bif import units
from f4bif.errors import DataError
from f4bif.plot import style
from f4bif.plot.diagrams import draw
from f4bif.results import Branch

DEFAULT_SERIES = ("alpha", "beta", "p", "q", "r", "V", "phi", "delta_stab", "delta_tv", "delta_a")
# Trajectories over a diagram: black and magenta, colours no branch of `style.COLORS` has.
TRAJECTORY_COLORS = ("#000000", "#c2185b", "#00838f")
_DERIVED_LABELS = {"n_z": r"$n_z$", "n_y": r"$n_y$", "n_x": r"$n_x$", "gamma": r"$\gamma$ [deg]",
                   "h_dot": r"$\dot h$ [m/s]"}


def _series(res, name: str) -> np.ndarray:
    try:
        v = res.series(name)
    except KeyError:
        have = list(res.state_names) + list(res.control_names) + list(res.derived)
        raise DataError(f"unknown series{style.suggest(name, have)}; the time history has {', '.join(have)}",
                        key="simulate.plots.states", value=name) from None
    return np.asarray(units.to_display("alpha" if name == "gamma" else name, v), float)


def _label(name: str) -> str:
    return _DERIVED_LABELS.get(name) or style.axis_label(name)


def time_history_figure(runs: Sequence[tuple[str, object]], series: Sequence[str], title: str | None = None):
    """One panel per series (shared time axis), one line per run; events that stop a run are marked."""
    plt = style.pyplot()
    ncol = 2 if len(series) > 4 else 1
    nrow = int(np.ceil(len(series) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(style.FIGSIZE[0] * (1.0 + 0.5 * (ncol - 1)), 1.7 * nrow + 0.8),
                             sharex=True, squeeze=False)
    for k, name in enumerate(series):
        ax = axes[k % nrow, k // nrow] if ncol > 1 else axes[k, 0]
        for j, (label, res) in enumerate(runs):
            ax.plot(res.t, _series(res, name), color=style.color(j), linewidth=1.2, label=label or None)
            if res.status == 1 and res.t.size:
                ax.plot([res.t[-1]], [_series(res, name)[-1]], color=style.color(j), marker="x", linestyle="none")
        ax.set_ylabel(_label(name), fontsize=9)
        ax.grid(True, alpha=0.3)
    for k in range(len(series), nrow * ncol):
        axes[k % nrow, k // nrow].set_visible(False)
    for col in range(ncol):                                   # every column's lowest panel says time
        last = max(k % nrow for k in range(len(series)) if k // nrow == col)
        axes[last, col].set_xlabel("time [s]")
        axes[last, col].tick_params(labelbottom=True)
    if any(lab for lab, _ in runs):                      # one legend above the panels, over no trace
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, fontsize=8, loc="upper center", ncol=max(1, len(labels)),
                   bbox_to_anchor=(0.5, 1.0), frameon=False)
    if title:
        fig.suptitle(title, fontsize=10, y=1.04 if any(lab for lab, _ in runs) else 0.98)
    fig.tight_layout(rect=(0, 0, 1, 0.95) if any(lab for lab, _ in runs) else None)
    return fig


def projection_figure(runs: Sequence[tuple[str, object]], branches: Sequence[Branch], x: str = "delta_stab",
                      y: str = "alpha", title: str | None = None):
    """The equilibrium branches (solid stable, dashed unstable) with the trajectories y(t) against x(t)."""
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(style.FIGSIZE[0] + 1.8, style.FIGSIZE[1]))
    draw(ax, branches, x, y, legend=False)
    for j, (label, res) in enumerate(runs):
        xs, ys = _series(res, x), _series(res, y)
        c = TRAJECTORY_COLORS[j % len(TRAJECTORY_COLORS)]      # never a branch's colour
        ax.plot(xs, ys, color=c, linewidth=0.9, alpha=0.9, label=f"time history{': ' + label if label else ''}")
        ax.plot([xs[0]], [ys[0]], color=c, marker=">", markersize=6, linestyle="none",
                label="start" if j == 0 else None)
        ax.plot([xs[-1]], [ys[-1]], color=c, marker="X" if res.status == 1 else "*", markersize=8,
                linestyle="none", label=("end (left the tables)" if res.status == 1 else "end") if j == 0 else None)
    ax.set_xlabel(style.axis_label(x))
    ax.set_ylabel(style.axis_label(y))
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def save_time_history(path: str, runs, series, title: str | None = None) -> str:
    return style.save_figure(time_history_figure(runs, series, title), path)


def save_projection(path: str, runs, branches, x: str = "delta_stab", y: str = "alpha",
                    title: str | None = None) -> str:
    return style.save_figure(projection_figure(runs, branches, x, y, title), path)
