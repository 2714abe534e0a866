"""Two-parameter diagrams of cycle bifurcations: LPC, PD and NS (torus) curves with their codim-2 points."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from f4bif import units
from f4bif.plot import style

CURVE_STYLE = {"NS curve": dict(linestyle="-", linewidth=1.6), "LPC curve": dict(linestyle="-.", linewidth=1.4),
               "PD curve": dict(linestyle="--", linewidth=1.4),
               "fixed-period curve": dict(linestyle=":", linewidth=1.4)}
POINT_MARKERS = {
    "R1": dict(marker="s", markersize=7, markerfacecolor="none", markeredgewidth=1.4),
    "R2": dict(marker="D", markersize=6, markerfacecolor="none", markeredgewidth=1.4),
    "R3": dict(marker="^", markersize=7, markerfacecolor="none", markeredgewidth=1.4),
    "R4": dict(marker="v", markersize=7, markerfacecolor="none", markeredgewidth=1.4),
    "LPPD": dict(marker="o", markersize=6, markeredgewidth=1.4),
    "LPNS": dict(marker="P", markersize=7),
    "PDNS": dict(marker="X", markersize=7),
    "NSNS": dict(marker="*", markersize=9),
    "NS": dict(marker="o", markersize=6, markerfacecolor="none", markeredgewidth=1.4),
}


def draw_cycle_curves(ax, curves: Sequence, starts: Sequence = ()) -> None:
    """Each curve (`f4bif.periodic.CycleCurve`) in its (first, second) parameter plane in display units,
    its codim-2 points marked and labelled (open markers: bracketed only); `starts`: special points of a
    one-parameter family to mark as well (e.g. the torus point the NS curve starts from)."""
    seen = set()
    for i, c in enumerate(curves):
        xa, ya = c.parameter_names
        xs = units.to_display(xa, np.asarray(c.pa, float))
        ys = units.to_display(ya, np.asarray(c.pb, float))
        ax.plot(xs, ys, color=style.color(i), label=c.kind, **CURVE_STYLE.get(c.kind, {}))
        for sp in list(c.special_points) + list(starts if i == 0 else ()):
            t = getattr(sp.type, "value", str(sp.type))
            if t not in POINT_MARKERS:
                continue
            px = units.to_display(xa, sp.parameter[xa])
            py = units.to_display(ya, sp.parameter.get(ya, _par_value(sp, c, ya)))
            kw = dict(POINT_MARKERS[t])
            if getattr(sp.status, "value", "located") != "located":
                kw["markerfacecolor"] = "none"
            ax.plot([px], [py], color="k", linestyle="none", label=t if t not in seen else None, **kw)
            ax.annotate(t, (px, py), textcoords="offset points", xytext=(5, 5), fontsize=8)
            seen.add(t)
        style.label_axes(ax, xa, ya)
    ax.legend(fontsize=8, loc="best")


def _par_value(sp, curve, name: str) -> float:
    """The value of `name` at a special point of a one-parameter family: from its full parameter vector
    (data['par'], ordered as the curve's `par_order`), else the curve's first point."""
    order = curve.options.get("par_names") or ()
    par = sp.data.get("par")
    if par is not None and name in order:
        return float(np.asarray(par)[list(order).index(name)])
    return float(curve.pb[0])


def save_cycle_curves(path: str, curves: Sequence, starts: Sequence = (), title: str | None = None) -> str:
    """Write the diagram (atomically; format from the suffix); returns the path."""
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=style.FIGSIZE)
    draw_cycle_curves(ax, curves, starts)
    style.finish(fig, ax, title)
    return style.save_figure(fig, path)
