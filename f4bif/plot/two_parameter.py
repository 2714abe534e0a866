"""Two-parameter bifurcation diagrams: fold (LP) and Hopf (HB) curves with their codim-2 points."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from f4bif import units
from f4bif.results import Branch
from f4bif.plot import style

CODIM2_MARKERS = {
    "CP": dict(marker="^", markersize=8, markerfacecolor="none", markeredgewidth=1.4),
    "BT": dict(marker="s", markersize=7, markerfacecolor="none", markeredgewidth=1.4),
    "ZH": dict(marker="D", markersize=6, markerfacecolor="none", markeredgewidth=1.4),
    "GH": dict(marker="o", markersize=7, markeredgewidth=1.4),
    "HH": dict(marker="*", markersize=10),
}
CURVE_STYLE = {"LP curve": dict(linestyle="-", linewidth=1.5), "HB curve": dict(linestyle="--", linewidth=1.5)}


def _second(b: Branch) -> str:
    names = [k for k in b.extra if k not in ("omega",) and np.asarray(b.extra[k]).shape == (b.n_points,)]
    if not names:
        raise ValueError(f"branch {b.id} ({b.kind}) carries no second parameter")
    return names[0]


def draw_two_parameter(ax, curves: Sequence[Branch], x: str | None = None, y: str | None = None) -> None:
    """Draw each curve in the (x, y) parameter plane (default: its first and second parameters) with
    its codim-2 points labelled."""
    seen = set()
    for i, b in enumerate(curves):
        xa = x or b.parameter_name
        ya = y or _second(b)
        vals = {b.parameter_name: b.parameter, **b.extra}
        if xa not in vals or ya not in vals:
            raise ValueError(f"branch {b.id} has no {xa!r} or {ya!r}; it has {[b.parameter_name, *b.extra]}")
        xs = units.to_display(xa, np.asarray(vals[xa], float))
        ys = units.to_display(ya, np.asarray(vals[ya], float))
        kw = CURVE_STYLE.get(b.kind, dict(linestyle="-", linewidth=1.0))
        ax.plot(xs, ys, color=style.color(i), label=f"{b.label or b.id} ({b.kind})", **kw)
        for sp in b.special_points:
            t = getattr(sp.type, "value", str(sp.type))
            if t not in CODIM2_MARKERS or xa not in sp.parameter or ya not in sp.parameter:
                continue
            px, py = units.to_display(xa, sp.parameter[xa]), units.to_display(ya, sp.parameter[ya])
            ax.plot([px], [py], color="k", linestyle="none", label=t if t not in seen else None,
                    **CODIM2_MARKERS[t])
            ax.annotate(t, (px, py), textcoords="offset points", xytext=(5, 5), fontsize=8)
            seen.add(t)
        ax.set_xlabel(style.axis_label(xa))
        ax.set_ylabel(style.axis_label(ya))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def save_two_parameter(path: str, curves: Sequence[Branch], x: str | None = None, y: str | None = None,
                       title: str | None = None) -> str:
    """Write a two-parameter diagram (atomically; format from the suffix); returns the path."""
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=style.FIGSIZE)
    draw_two_parameter(ax, curves, x, y)
    style.finish(fig, ax, title)
    return style.save_figure(fig, path)
