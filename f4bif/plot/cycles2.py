"""Two-parameter diagrams of cycle bifurcations: LPC, PD and NS (torus) curves with their codim-2 points."""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from f4bif import units
from f4bif.errors import DataError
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
    "CPC": dict(marker="<", markersize=7),
    "GPD": dict(marker=">", markersize=7),
    "CH": dict(marker="h", markersize=8),
    "NS": dict(marker="o", markersize=6, markerfacecolor="none", markeredgewidth=1.4),
    "LPC": dict(marker="o", markersize=6, markerfacecolor="none", markeredgewidth=1.4),
    "PD": dict(marker="o", markersize=6, markerfacecolor="none", markeredgewidth=1.4),
}


def _runs(mask: np.ndarray):
    """(start, stop) index ranges of the runs of equal values of `mask`, each run including the first
    point of the next (so that the drawn pieces join)."""
    cut = np.flatnonzero(mask[1:] != mask[:-1]) + 1
    edges = np.concatenate([[0], cut, [mask.size]])
    return [(int(a), int(min(b + 1, mask.size)), bool(mask[a])) for a, b in zip(edges[:-1], edges[1:])]


def draw_cycle_curves(ax, curves: Sequence, starts: Sequence = (), by_stability: bool = False) -> None:
    """Each curve (`f4bif.periodic.CycleCurve`) in its (first, second) parameter plane in display units,
    its codim-2 points marked and labelled (open markers: bracketed only); `starts`: special points of a
    one-parameter family to mark as well (e.g. the torus point the NS curve starts from). `by_stability`:
    each curve solid where its orbits have no unstable multiplier besides the curve's own (`n_unstable`
    0) and dashed elsewhere, as the paper draws stable and unstable branches (the curves told apart by
    colour)."""
    seen = set()
    for i, c in enumerate(curves):
        xa, ya = c.parameter_names
        xs = units.to_display(xa, np.asarray(c.pa, float))
        ys = units.to_display(ya, np.asarray(c.pb, float))
        if by_stability and c.n_unstable is not None and len(c.n_unstable) == len(xs):
            for k, (a, b, stable) in enumerate(_runs(np.asarray(c.n_unstable) == 0)):
                ax.plot(xs[a:b], ys[a:b], color=style.color(i), linestyle="-" if stable else "--", linewidth=1.5,
                        label=c.kind if k == 0 else None)
        else:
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


def save_cycle_curves(path: str, curves: Sequence, starts: Sequence = (), title: str | None = None,
                      by_stability: bool = False) -> str:
    """Write the diagram (atomically; format from the suffix); returns the path."""
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=style.FIGSIZE)
    draw_cycle_curves(ax, curves, starts, by_stability)
    style.finish(fig, ax, title)
    return style.save_figure(fig, path)


# Measures of the orbits along a curve that `f4bif plot --y` accepts besides the curve's second parameter
CURVE_MEASURES = ("period", "theta", "l2")


def curve_names(curves: Sequence, x: str) -> list[str]:
    """The names `--y` may take against `x` for these curves: the other parameter of each curve that has
    `x`, then period, theta (NS curves), l2 and amplitude:/max:/min: of each state."""
    names: list[str] = []
    for c in curves:
        if x not in c.parameter_names:
            continue
        other = c.parameter_names[1] if x == c.parameter_names[0] else c.parameter_names[0]
        if other not in names:
            names.append(other)
    if names:
        states = list(curves[0].state_names)
        names += list(CURVE_MEASURES) + [f"{k}:{s}" for k in ("amplitude", "max", "min") for s in states]
    return names


def curve_measure(c, name: str) -> tuple[np.ndarray, str] | None:
    """(values per point, axis label) of a measure of the orbits along curve `c`, or None."""
    if name == "period":
        return np.asarray(c.period, float), "period [s]"
    if name == "theta":
        return np.asarray(c.theta, float), r"NS angle $\theta$ [rad]"
    if name == "l2":
        return c.l2_norm(), "L2 norm of the orbit (internal units)"
    kind, _, state = name.partition(":")
    if kind in ("amplitude", "max", "min") and state in c.state_names:
        k = list(c.state_names).index(state)
        hi = units.to_display(state, np.asarray(c.state_max, float)[:, k])
        lo = units.to_display(state, np.asarray(c.state_min, float)[:, k])
        v = {"amplitude": hi - lo, "max": hi, "min": lo}[kind]
        u = units.display_unit(state)
        word = {"amplitude": "amplitude (max - min) of", "max": "maximum of", "min": "minimum of"}[kind]
        return np.asarray(v, float), f"{word} {style.SYMBOLS.get(state, state)}" + (f" [{u}]" if u else "")
    return None


def _plane(ax, curves: Sequence, x: str, y: str) -> None:
    """The curves that lie in the (x, y) plane, drawn as `draw_cycle_curves` draws them (x first)."""
    flipped = []
    for c in curves:
        if set(c.parameter_names) != {x, y}:
            continue
        if c.parameter_names[0] != x:                  # drawn with x across: swap the two parameters
            c = dataclasses.replace(c, parameter_names=(x, y), pa=c.pb, pb=c.pa)
        flipped.append(c)
    draw_cycle_curves(ax, flipped)


def _against(ax, curves: Sequence, x: str, y: str) -> None:
    """A measure of the orbits along each curve that has `x`, against `x` (codim-2 points marked)."""
    label = y
    for i, c in enumerate(curves):
        m = curve_measure(c, y) if x in c.parameter_names else None
        if m is None:
            continue
        vals, label = m
        xs = units.to_display(x, np.asarray(c.pa if x == c.parameter_names[0] else c.pb, float))
        ax.plot(xs, vals, color=style.color(i), label=f"{c.label or c.id} ({c.kind})",
                **CURVE_STYLE.get(c.kind, {}))
        for sp in c.special_points:
            t = getattr(sp.type, "value", str(sp.type))
            if t in POINT_MARKERS and 0 <= sp.index < c.n_points and x in sp.parameter:
                k = sp.index                    # the point at or just before it
                kw = dict(POINT_MARKERS[t])
                if getattr(sp.status, "value", "located") != "located":
                    kw["markerfacecolor"] = "none"
                ax.plot([units.to_display(x, sp.parameter[x])], [vals[k]], color="k", linestyle="none", **kw)
                ax.annotate(t, (units.to_display(x, sp.parameter[x]), vals[k]), textcoords="offset points",
                            xytext=(5, 5), fontsize=8)
    style.label_axes(ax, x, None, legend=True)
    ax.set_ylabel(label)


def cycle_curve_figure(curves: Sequence, x: str, y: Sequence[str], title: str | None = None):
    """One panel per name in `y` against `x`: the parameter plane of the curves (y their other
    parameter) or a measure of their orbits (`curve_names`). Unknown names raise DataError."""
    names = curve_names(curves, x)
    if not names:
        have = sorted({n for c in curves for n in c.parameter_names})
        raise DataError(f"is not a parameter of the curves of cycle bifurcations ({', '.join(have)})",
                        key="--x", value=x)
    for n in y:
        if n not in names:
            raise DataError(f"unknown variable{style.suggest(n, names)}; the curves have {', '.join(names)}",
                            key="--y", value=n)
    plt = style.pyplot()
    fig, axes = plt.subplots(len(y), 1, figsize=(style.FIGSIZE[0], style.FIGSIZE[1] * (0.6 + 0.4 * len(y))),
                             squeeze=False)
    for ax, yn in zip(axes[:, 0], y):
        if yn in CURVE_MEASURES or ":" in yn:
            _against(ax, curves, x, yn)
        else:
            _plane(ax, curves, x, yn)
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig
