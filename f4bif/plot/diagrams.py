"""One-parameter bifurcation diagrams in the paper's conventions, drawn only from result objects."""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

from f4bif import units
from f4bif.errors import DataError
from f4bif.plot import style
from f4bif.results import Branch, PeriodicBranch


def _values(b: Branch, name: str) -> np.ndarray | None:
    """Display-unit values of `name` along branch b, or None when the branch does not carry it."""
    if name == b.parameter_name:
        v = b.parameter
    elif name in b.state_names:
        v = b.states[:, list(b.state_names).index(name)]
    elif name in b.extra:
        v = b.extra[name]
    else:
        return None
    return np.asarray(units.to_display(name, np.asarray(v, float)), float)


def _point_value(b: Branch | PeriodicBranch, sp, name: str) -> float | None:
    if name in sp.parameter:
        return float(units.to_display(name, sp.parameter[name]))
    if name in b.state_names:
        s = np.asarray(sp.state, float).ravel()
        i = list(b.state_names).index(name)
        return float(units.to_display(name, s[i])) if i < s.size else None
    return None


def _stability_runs(stable: np.ndarray) -> list[tuple[int, int, bool]]:
    """Maximal runs [i0, i1] (inclusive, overlapping by one point so lines join) of equal stability."""
    runs = []
    i0 = 0
    for i in range(1, stable.size + 1):
        if i == stable.size or stable[i] != stable[i0]:
            runs.append((i0, min(i, stable.size - 1), bool(stable[i0])))
            i0 = i
    return runs


def _mirror_groups(branches: Sequence[Branch]) -> dict[str, tuple[int, str]]:
    """branch id -> (colour index, legend name). Branches of one label (e.g. every 'E' branch) share a
    colour and one legend entry; a mirror image ('<id>m') shares its original's; unlabelled branches
    each get their own."""
    ids = {b.id for b in branches}
    base = {b.id: (b.id[:-1] if b.id.endswith("m") and b.id[:-1] in ids else b.id) for b in branches}
    by_id = {b.id: b for b in branches}
    key: dict[str, str] = {}
    for b in branches:
        root = by_id[base[b.id]]
        key[b.id] = f"label:{root.label}" if root.label else f"id:{root.id}"
    mirrored = {key[b.id] for b in branches if base[b.id] != b.id}
    colour: dict[str, int] = {}
    for b in branches:
        colour.setdefault(key[b.id], len(colour))
    out = {}
    for b in branches:
        k = key[b.id]
        root = by_id[base[b.id]]
        name = root.label or root.id
        out[b.id] = (colour[k], f"{name} (and mirror)" if k in mirrored else name)
    return out


def _thin(points: list[tuple[float, float]], px: float, py: float, spans: tuple[float, float],
          frac: float = 0.012) -> bool:
    """True when (px, py) lies within `frac` of the axis spans of a marker already drawn (no pile-ups)."""
    sx, sy = (max(s, 1e-300) for s in spans)
    return any(abs(px - qx) <= frac * sx and abs(py - qy) <= frac * sy for qx, qy in points)


def _draw_points(ax, b: Branch, x: str, y: str, c: str, spans: tuple[float, float], crowd: int = 4) -> None:
    """The special points of a branch. Points of one type that crowd one parameter value (a run of `crowd`
    or more within 0.5 % of the x span, such as the folds a schedule's interpolation leaves on a vertical
    transition) are drawn once, at the middle of the run, with their count; the rest one by one, without
    markers piled on markers."""
    pts: dict[str, list[tuple[float, float]]] = {}
    for sp in b.special_points:
        px, py = _point_value(b, sp, x), _point_value(b, sp, y)
        t = getattr(sp.type, "value", str(sp.type))
        if px is not None and py is not None and t in style.MARKERS:
            pts.setdefault(t, []).append((px, py))
    width = 0.005 * max(spans[0], 1e-300)
    for t, ps in pts.items():
        ps.sort()
        groups: list[list[tuple[float, float]]] = []
        for p in ps:
            if groups and abs(p[0] - groups[-1][0][0]) <= width:
                groups[-1].append(p)
            else:
                groups.append([p])
        placed: list[tuple[float, float]] = []
        for g in groups:
            if len(g) >= crowd:
                ys = sorted(q[1] for q in g)
                mx, my = float(np.mean([q[0] for q in g])), ys[len(ys) // 2]
                ax.plot([mx], [my], color=c, linestyle="none", **style.MARKERS[t])
                ax.annotate(f"{len(g)} {t}", (mx, my), textcoords="offset points", xytext=(6, 0), fontsize=7,
                            va="center", color=c)
                continue
            for px, py in g:
                if not _thin(placed, px, py, spans):
                    placed.append((px, py))
                    ax.plot([px], [py], color=c, linestyle="none", **style.MARKERS[t])


def _span(values: list[np.ndarray]) -> float:
    v = np.concatenate([np.ravel(a) for a in values]) if values else np.zeros(1)
    v = v[np.isfinite(v)]
    return float(np.ptp(v)) if v.size else 0.0


def no_rounding_noise(ax) -> None:
    """A quantity that is zero to rounding along everything drawn (p, r, beta on a symmetric branch) is
    shown on a span of one display unit either side, not as a spike on a 1e-26 axis."""
    lim = ax.dataLim
    if not (np.isfinite(lim.y0) and np.isfinite(lim.y1)):
        return
    ax.set_ylim(auto=True)
    ax.relim()
    ax.autoscale_view()
    lim = ax.dataLim
    if lim.height < 1e-6 * max(1.0, abs(lim.y0), abs(lim.y1)):
        mid = float(np.round(0.5 * (lim.y0 + lim.y1), 6))
        ax.set_ylim(mid - 1.0, mid + 1.0)


# Measures of periodic orbits that `--y` accepts besides a state (whose cycle maximum is drawn):
# period, l2 (AUTO's L2 norm of the orbit, internal units), amplitude:<state> (max - min),
# max:<state>, min:<state>.
CYCLE_MEASURES = ("period", "l2", "amplitude:", "max:", "min:")


def cycle_measure(pb: PeriodicBranch, name: str) -> tuple[np.ndarray, str] | None:
    """(values per orbit, axis label) of a cycle measure, or None when `name` is none for this branch."""
    if name == "period":
        return np.asarray(pb.period, float), "period [s]"
    if name == "l2":
        prof = np.asarray(pb.profiles, float)                  # (N, M, n)
        mesh = np.asarray(pb.mesh, float)                      # (N, M), normalised time in [0, 1]
        sq = np.sum(prof * prof, axis=2)
        dt = np.diff(mesh, axis=1)
        return np.sqrt(np.sum(0.5 * (sq[:, 1:] + sq[:, :-1]) * dt, axis=1)), "L2 norm of the orbit (internal units)"
    kind, _, state = name.partition(":")
    if kind in ("amplitude", "max", "min") and state in pb.state_names:
        k = list(pb.state_names).index(state)
        hi = units.to_display(state, np.asarray(pb.state_max, float)[:, k])
        lo = units.to_display(state, np.asarray(pb.state_min, float)[:, k])
        v = {"amplitude": hi - lo, "max": hi, "min": lo}[kind]
        u = units.display_unit(state)
        word = {"amplitude": "amplitude (max - min) of", "max": "maximum of", "min": "minimum of"}[kind]
        return np.asarray(v, float), f"{word} {style.SYMBOLS.get(state, state)}" + (f" [{u}]" if u else "")
    return None


def known_names(branches: Iterable[Branch], periodic: Iterable[PeriodicBranch] = ()) -> list[str]:
    names: list[str] = []
    for b in list(branches) + list(periodic):
        for n in (b.parameter_name, *b.state_names, *getattr(b, "extra", {}).keys()):
            if n not in names:
                names.append(n)
    if list(periodic):
        pb = list(periodic)[0]
        names += ["period", "l2"] + [f"{k}:{s}" for k in ("amplitude", "max", "min") for s in pb.state_names]
    return names


def draw(ax, branches: Sequence[Branch], x: str, y: str, periodic: Sequence[PeriodicBranch] = (),
         legend: bool = True) -> int:
    """Draw branches (solid stable, dashed unstable), special points (HB open circle, LP square,
    BP triangle) and cycle maxima (filled stable, open unstable) of y against x. Returns lines drawn."""
    drawn = 0
    scale = 1.0
    groups = _mirror_groups(branches)
    legend_done: set[int] = set()
    xs_all = [v for b in branches if (v := _values(b, x)) is not None]
    ys_all = [v for b in branches if (v := _values(b, y)) is not None and _values(b, x) is not None]
    spans = (_span(xs_all), _span(ys_all))
    for b in branches:
        xs, ys = _values(b, x), _values(b, y)
        if xs is None or ys is None or b.n_points == 0:
            continue
        scale = float(b.options.get("scale", 1.0)) if x == b.parameter_name else scale
        gi, gname = groups[b.id]
        c = style.color(gi)
        stable = np.asarray(b.stable, bool) if b.stable is not None else np.zeros(b.n_points, bool)
        if gi not in legend_done:                                  # one solid legend entry per group
            ax.plot([], [], color=c, label=gname, **style.STABLE)
            legend_done.add(gi)
        for i0, i1, st in _stability_runs(stable):
            kw = style.STABLE if st else style.UNSTABLE
            ax.plot(xs[i0:i1 + 1], ys[i0:i1 + 1], color=c, **kw)
        drawn += 1
        _draw_points(ax, b, x, y, c, spans)
    for j, pb in enumerate(periodic):
        measure = cycle_measure(pb, y) if x == pb.parameter_name else None
        if measure is not None and y not in pb.state_names:
            xs = units.to_display(x, np.asarray(pb.parameter, float))
            st = np.asarray(pb.stable, bool)
            c = style.color(len({v[0] for v in groups.values()}) + j)
            lab = pb.label or pb.id
            ax.plot(xs[st], measure[0][st], color=c, label=f"{lab}, stable" if st.any() else None,
                    **style.CYCLE_STABLE)
            ax.plot(xs[~st], measure[0][~st], color=c, label=f"{lab}, unstable" if (~st).any() else None,
                    **style.CYCLE_UNSTABLE)
            ax.set_ylabel(measure[1])
            drawn += 1
            continue
        if x != pb.parameter_name or y not in pb.state_names:
            continue
        k = list(pb.state_names).index(y)
        xs = units.to_display(x, np.asarray(pb.parameter, float))
        ymax = units.to_display(y, np.asarray(pb.state_max, float)[:, k])
        st = np.asarray(pb.stable, bool)
        c = style.color(len({v[0] for v in groups.values()}) + j)
        lab = pb.label or pb.id
        ax.plot(xs[st], ymax[st], color=c, label=f"{lab} (cycle max)", **style.CYCLE_STABLE)
        ax.plot(xs[~st], ymax[~st], color=c, label=None if st.any() else f"{lab} (cycle max)",
                **style.CYCLE_UNSTABLE)
        for sp in pb.special_points:
            t = getattr(sp.type, "value", str(sp.type))
            if t in style.MARKERS and x in sp.parameter:
                s = np.asarray(sp.state, float).ravel()
                ax.plot([units.to_display(x, sp.parameter[x])], [units.to_display(y, s[k])], color=c,
                        linestyle="none", **style.MARKERS[t])
        drawn += 1
    no_rounding_noise(ax)
    measured = any(cycle_measure(pb, y) is not None and y not in pb.state_names for pb in periodic)
    style.label_axes(ax, x, None if measured else y, scale, legend=bool(legend and drawn), outside=True)
    return drawn


def eigenvalue_figure(branches: Sequence[Branch], x: str, locus: bool = False, title: str | None = None):
    """The eigenvalues along every branch that stores them: real parts against x (one colour per branch,
    filled where the point is stable), or the root locus (imaginary against real part, coloured by x)."""
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(style.FIGSIZE[0] + 1.6, style.FIGSIZE[1]))
    have = [b for b in branches if b.eigenvalues is not None and b.n_points and _values(b, x) is not None]
    if not have:
        raise DataError("no branch of the result stores eigenvalues against this variable", key="--x", value=x)
    groups = _mirror_groups(have)
    sc = None
    for b in have:
        ev = np.asarray(b.eigenvalues)
        xs = _values(b, x)
        gi, gname = groups[b.id]
        if locus:
            sc = ax.scatter(ev.real.ravel(), ev.imag.ravel(), c=np.repeat(xs, ev.shape[1]), s=3, cmap="viridis")
        else:
            ax.plot(np.repeat(xs, ev.shape[1]), ev.real.ravel(), ".", markersize=2, color=style.color(gi),
                    label=gname)
    if locus:
        ax.axvline(0.0, color="0.3", linewidth=0.8)
        ax.set_xlabel(r"Re $\lambda$ [1/s]")
        ax.set_ylabel(r"Im $\lambda$ [rad/s]")
        fig.colorbar(sc, ax=ax, label=style.axis_label(x))
    else:
        ax.axhline(0.0, color="0.3", linewidth=0.8, label="stability boundary")
        ax.set_xlabel(style.axis_label(x))
        ax.set_ylabel(r"Re $\lambda$ [1/s]")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.grid(True, alpha=0.3)
    style.finish(fig, ax, title)
    return fig


def figure(branches: Sequence[Branch], x: str, y: Sequence[str], periodic: Sequence[PeriodicBranch] = (),
           title: str | None = None):
    """A matplotlib Figure with one panel per name in y (shared x). Unknown names raise DataError."""
    plt = style.pyplot()
    names = known_names(branches, periodic)
    for key, n in [("--x", x)] + [("--y", v) for v in y]:
        if n not in names:
            raise DataError(f"unknown variable{style.suggest(n, names)}; the result has {', '.join(names)}",
                            key=key, value=n)
    fig, axes = plt.subplots(len(y), 1, figsize=(style.FIGSIZE[0] + 1.6, style.FIGSIZE[1] * (0.6 + 0.4 * len(y))),
                             sharex=True, squeeze=False)
    for k, (ax, yn) in enumerate(zip(axes[:, 0], y)):
        draw(ax, branches, x, yn, periodic, legend=(k == 0))
        if k < len(y) - 1:
            ax.set_xlabel("")
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig


def save_diagram(path: str, branches: Sequence[Branch], x: str, y: Sequence[str],
                 periodic: Sequence[PeriodicBranch] = (), title: str | None = None) -> str:
    """Draw and write a PNG (or any format matplotlib knows from the suffix) atomically; returns path."""
    return style.save_figure(figure(branches, x, y, periodic, title), path)
