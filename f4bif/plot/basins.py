"""Basin maps (one colour per attractor over a slice of initial conditions, the attractors marked, the
legend by label with each one's share) and the special points of a parameter sweep."""

from __future__ import annotations

import numpy as np

from f4bif.errors import DataError
from f4bif.plot.style import COLORS, FIGSIZE, MARKERS, finish, label_axes, pyplot, save_figure

DEPARTED_COLOR = "#bdbdbd"
UNSETTLED_COLOR = "#f7f7f7"
EXTRA_COLORS = ("#f5b041", "#76d7c4", "#f1948a", "#85c1e9", "#c39bd3", "#a9dfbf", "#f9e79f", "#d7bde2",
                "#aeb6bf", "#edbb99")       # attractors beyond the style's colours (light, unlike COLORS)


def basin_colors(names, kinds) -> list[str]:
    """A colour per label: attractors in the style's order, grey for departed, near-white for unsettled."""
    out, k = [], 0
    for kind in kinds:
        if kind == "departed":
            out.append(DEPARTED_COLOR)
        elif kind == "unsettled":
            out.append(UNSETTLED_COLOR)
        else:
            out.append(COLORS[k] if k < len(COLORS) else EXTRA_COLORS[(k - len(COLORS)) % len(EXTRA_COLORS)])
            k += 1
    return out


def save_basin_map(path: str, data: dict, title: str | None = None) -> str:
    """Draw `data` (see `f4bif.runs.basins.basin_plot_data`): a grid as cells, samples as dots."""
    from matplotlib.colors import ListedColormap  # deferred: matplotlib only when drawing
    from matplotlib.patches import Patch  # deferred: matplotlib only when drawing
    xy, code = np.asarray(data["xy"], float), np.asarray(data["code"], int)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] != code.size:
        raise DataError("basin map needs (N, 2) initial points and N labels", key="xy")
    names, kinds = data["names"], data["kinds"]
    cols = basin_colors(names, kinds)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(FIGSIZE[0] + 1.6, FIGSIZE[1]))
    shape = data.get("grid")
    if shape is not None and len(shape) == 2 and min(shape) > 1:
        X = xy[:, 0].reshape(shape)
        Y = xy[:, 1].reshape(shape)
        ax.pcolormesh(X, Y, code.reshape(shape), cmap=ListedColormap(cols), vmin=-0.5, vmax=len(cols) - 0.5,
                      shading="nearest")
    else:
        ax.scatter(xy[:, 0], xy[:, 1], c=[cols[c] for c in code], s=14, edgecolors="none")
    for mk in data.get("marks", []):
        pts = np.asarray(mk["points"], float)
        c = "k"
        if mk["kind"] in ("new point", "new cycle"):      # found here: a small cross, named in the legend
            ax.plot(pts[:, 0], pts[:, 1], linestyle="none", marker="x", markersize=5, color="0.15")
            continue
        if mk["kind"] == "cycle" and pts.shape[0] > 1:
            ax.plot(pts[:, 0], pts[:, 1], "-", color=c, linewidth=1.2)
        else:
            filled = mk.get("stable") is not False
            ax.plot(pts[:, 0], pts[:, 1], linestyle="none", marker="o", markersize=7, color=c,
                    markerfacecolor=c if filled else "white", markeredgewidth=1.3)
        ax.annotate(mk["label"], pts[0], xytext=(5, 5), textcoords="offset points", fontsize=8)
    frac = data.get("fractions", {})
    handles = [Patch(facecolor=cols[i], edgecolor="0.4", label=f"{n} ({frac.get(n, 0):.0%})")
               for i, n in enumerate(names) if frac.get(n, 0) > 0]
    ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    label_axes(ax, data["axes"][0], data["axes"][1])
    finish(fig, ax, title)
    return save_figure(fig, path)


def save_sweep_plot(path: str, values, points: list[dict], x: str, y: str, title: str | None = None) -> str:
    """Special points against the swept value: `points` rows {run, type, value} (value of `y`), one
    series per point type; `values` are the swept values of the runs."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=FIGSIZE)
    values = np.asarray(values, float)
    types = sorted({p["type"] for p in points})
    for i, t in enumerate(types):
        rows = [p for p in points if p["type"] == t]
        style = dict(MARKERS.get(t, dict(marker="x", markersize=6)))
        style.setdefault("color", COLORS[i % len(COLORS)])
        style.setdefault("markeredgecolor", style["color"])
        ax.plot([values[p["run"]] for p in rows], [p["value"] for p in rows], linestyle="none", label=t, **style)
    if not points:
        ax.text(0.5, 0.5, "no special points", ha="center", va="center", transform=ax.transAxes)
    label_axes(ax, x, y, legend=bool(points))
    finish(fig, ax, title)
    return save_figure(fig, path)
