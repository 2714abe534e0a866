"""Periodic-orbit figures: cycle amplitude over the equilibrium diagram (figure 2 of the paper) and phase portraits."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from f4bif import units
from f4bif.errors import DataError
from f4bif.plot import style
from f4bif.plot.diagrams import draw, no_rounding_noise
from f4bif.results import Branch, PeriodicBranch


def _check_state(pb: PeriodicBranch, name: str, key: str) -> int:
    if name not in pb.state_names:
        raise DataError(f"unknown state; the periodic branch has {', '.join(pb.state_names)}", key=key, value=name)
    return list(pb.state_names).index(name)


def draw_cycles(ax, pb: PeriodicBranch, y: str, color_index: int = 0, minima: bool = False) -> None:
    """Cycle maxima of y against the free parameter: filled circles stable, open circles unstable
    (the paper's AUTO convention); LPC/PD/NS marked at the maximum of the located orbit."""
    k = _check_state(pb, y, "y")
    x = pb.parameter_name
    xs = units.to_display(x, np.asarray(pb.parameter, float))
    st = np.asarray(pb.stable, bool)
    c = style.color(color_index)
    lab = pb.label or pb.id
    series = [np.asarray(pb.state_max, float)[:, k]] + ([np.asarray(pb.state_min, float)[:, k]] if minima else [])
    for j, v in enumerate(series):
        yv = units.to_display(y, v)
        ax.plot(xs[st], yv[st], color=c, label=f"cycles {lab}, stable" if j == 0 and st.any() else None,
                **style.CYCLE_STABLE)
        ax.plot(xs[~st], yv[~st], color=c, label=f"cycles {lab}, unstable" if j == 0 and (~st).any() else None,
                **style.CYCLE_UNSTABLE)
    for sp in pb.special_points:
        t = getattr(sp.type, "value", str(sp.type))
        smax = sp.data.get("state_max")
        if t in style.MARKERS and x in sp.parameter and smax is not None:
            seen = {ln.get_label() for ln in ax.lines}
            ax.plot([units.to_display(x, sp.parameter[x])], [units.to_display(y, np.asarray(smax)[k])],
                    color="k", linestyle="none", label=None if t in seen else t, **style.MARKERS[t])


def amplitude_figure(branches: Sequence[Branch], periodic: Sequence[PeriodicBranch], y: Sequence[str],
                     title: str | None = None, minima: bool = False):
    """One panel per state in y: equilibrium branches (solid stable, dashed unstable, Hopf circles) with
    the cycle maxima of every periodic branch over them."""
    if not periodic:
        raise ValueError("amplitude_figure needs at least one periodic branch")
    plt = style.pyplot()
    x = periodic[0].parameter_name
    fig, axes = plt.subplots(len(y), 1, figsize=(style.FIGSIZE[0] + 1.6, style.FIGSIZE[1] * (0.6 + 0.4 * len(y))),
                             sharex=True, squeeze=False)
    for r, (ax, yn) in enumerate(zip(axes[:, 0], y)):
        eq = [b for b in branches if b.parameter_name == x]
        draw(ax, eq, x, yn, legend=False)
        for j, pb in enumerate(periodic):
            draw_cycles(ax, pb, yn, len(eq) + j, minima=minima)
        no_rounding_noise(ax)
        ax.set_ylabel(style.axis_label(yn))
        if r == 0:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        if r < len(y) - 1:
            ax.set_xlabel("")
        else:
            ax.set_xlabel(style.axis_label(x))
    _zoom_to_families(axes[-1, 0], periodic)
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig


def _zoom_to_families(ax, periodic: Sequence[PeriodicBranch], margin: float = 0.25) -> None:
    """The parameter axis spans the cycle families (with a margin), so that a family over 0.16 deg is
    not lost on a 60-deg equilibrium diagram."""
    x = periodic[0].parameter_name
    v = np.concatenate([np.asarray(units.to_display(x, np.asarray(pb.parameter, float)), float).ravel()
                        for pb in periodic])
    v = v[np.isfinite(v)]
    if not v.size:
        return
    lo, hi = float(v.min()), float(v.max())
    pad = margin * max(hi - lo, 1e-3 * max(1.0, abs(lo)))
    ax.set_xlim(lo - pad, hi + pad)


def default_orbits(pb: PeriodicBranch, count: int = 6) -> list[int]:
    """Up to `count` orbit indices spread over the branch (skipping the zero-amplitude start)."""
    if pb.n_points <= 1:
        return [0]
    return sorted(set(np.linspace(1, pb.n_points - 1, min(count, pb.n_points - 1)).round().astype(int).tolist()))


def portrait_figure(pb: PeriodicBranch, x: str, y: str, orbits: Sequence[int] | None = None,
                    title: str | None = None):
    """Phase portrait y against x of chosen orbits (solid stable, dashed unstable), labelled by the
    free parameter."""
    ix, iy = _check_state(pb, x, "x"), _check_state(pb, y, "y")
    idx = list(default_orbits(pb) if orbits is None else orbits)
    for i in idx:
        if not -pb.n_points <= i < pb.n_points:
            raise DataError(f"orbit index out of range (the branch has {pb.n_points} orbits)", key="orbits", value=i)
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(style.FIGSIZE[0] + 1.8, style.FIGSIZE[1]))
    pn = pb.parameter_name
    for j, i in enumerate(idx):
        prof = np.asarray(pb.profiles[i], float)
        xv = units.to_display(x, np.append(prof[:, ix], prof[0, ix]))
        yv = units.to_display(y, np.append(prof[:, iy], prof[0, iy]))
        kw = style.STABLE if pb.stable[i] else style.UNSTABLE
        pv = units.to_display(pn, float(pb.parameter[i]))
        u = units.display_unit(pn)
        ax.plot(xv, yv, color=style.color(j), label=f"#{i % pb.n_points}: {style.SYMBOLS.get(pn, pn)} = {pv:.2f} {u}",
                **kw)
    style.label_axes(ax, x, y, legend=True, legend_fontsize=7, outside=True)
    style.finish(fig, ax, title)
    return fig


def save(fig, path: str) -> str:
    """Write a figure atomically (temporary file, then rename) and close it; returns path."""
    return style.save_figure(fig, path)
