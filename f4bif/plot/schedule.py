"""Schedule plots (paper fig. 7): the scheduled control against the state, with stability and travel limits."""

from __future__ import annotations

import dataclasses

import numpy as np

from f4bif import units
from f4bif.plot import style
from f4bif.plot.diagrams import draw


def draw_schedule(ax, schedule, branch=None, travel: float | None = None) -> None:
    """The schedule (interpolant) and, when given, the continuation points it came from, drawn solid
    where the original system (control frozen) is stable and dashed where it is not."""
    s, c = schedule.state, schedule.control
    grid = np.linspace(schedule.start, schedule.end, 400)
    vals = np.array([float(np.real(schedule.value(g))) for g in grid])
    ax.plot(units.to_display(s, grid), units.to_display(c, vals), color="k", linewidth=0.9, linestyle=":",
            zorder=4, label=f"schedule ({schedule.kind} interpolant)")
    if branch is not None and branch.n_points:
        xs = units.to_display(s, branch.parameter)
        ys = units.to_display(c, branch.states[:, list(branch.state_names).index(c)])
        stable = np.asarray(branch.stable, bool) if branch.stable is not None else np.zeros(xs.size, bool)
        first = {True: True, False: True}
        i0 = 0
        for i in range(1, xs.size + 1):
            if i == xs.size or stable[i] != stable[i0]:
                j = min(i, xs.size - 1)
                st = bool(stable[i0])
                lab = ("original system stable" if st else "original system unstable") if first[st] else None
                first[st] = False
                kw = dict(style.STABLE if st else style.UNSTABLE)
                kw["linewidth"] = kw["linewidth"] * 2.0                  # under the schedule's dotted line
                ax.plot(xs[i0:j + 1], ys[i0:j + 1], color=style.color(1), alpha=0.75, label=lab, **kw)
                i0 = i
        _mark_points(ax, branch, s, c)
    if travel is not None:
        t = float(units.to_display(c, travel))
        for v in (t, -t):
            ax.axhline(v, color="0.4", linewidth=0.8, linestyle=":")
        ax.text(float(units.to_display(s, schedule.start)), t, f" travel ±{t:g}", va="bottom", fontsize=8)
    style.label_axes(ax, s, c, legend=True)


def _mark_points(ax, branch, s: str, c: str) -> None:
    """The special points of the swap continuation (Hopf circles, fold squares) at (state, control)."""
    ic = list(branch.state_names).index(c)
    seen = set()
    for sp in branch.special_points:
        t = getattr(sp.type, "value", str(sp.type))
        if t not in style.MARKERS or s not in sp.parameter:
            continue
        ax.plot([units.to_display(s, sp.parameter[s])], [units.to_display(c, np.asarray(sp.state)[ic])],
                color=style.color(1), linestyle="none", zorder=5, label=None if t in seen else t,
                **style.MARKERS[t])
        seen.add(t)


def save_schedule_plot(path: str, schedule, branch=None, travel: float | None = None,
                       title: str | None = None) -> str:
    """Write the schedule figure (atomically, format from the suffix); returns the path."""
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=style.FIGSIZE)
    draw_schedule(ax, schedule, branch, travel)
    ax.set_title(title or f"schedule {style.SYMBOLS.get(schedule.control, schedule.control)} "
                          f"({schedule.control}) against {style.SYMBOLS.get(schedule.state, schedule.state)}")
    fig.tight_layout()
    return style.save_figure(fig, path)


def save_transition_eigenvalues(path: str, state: str, values: np.ndarray, ev_s: np.ndarray, ev_o: np.ndarray) -> str:
    """Real parts of the eigenvalues along the transition against the scheduled state (`values`, internal
    units): the scheduled system's (`ev_s`, one row per point) and the original system's with the control
    frozen at S(state) (`ev_o`), as the run layer computed them (`ScheduledResult.transition_eigenvalues`)."""
    plt = style.pyplot()
    s = units.to_display(state, np.asarray(values, float))
    order = np.argsort(s)
    fig, axes = plt.subplots(2, 1, figsize=(style.FIGSIZE[0] + 1.8, style.FIGSIZE[1] * 1.4), sharex=True)
    for ax, ev, title in ((axes[0], ev_s, "scheduled system"), (axes[1], ev_o, "original system, control frozen")):
        for j in range(ev.shape[1]):
            ax.plot(s[order], ev[order, j].real, ".", markersize=2.5, color=style.color(j),
                    label="Re $\\lambda$ (one colour per eigenvalue, sorted)" if j == 0 else None)
        ax.axhline(0.0, color="0.3", linewidth=0.8, label="stability boundary")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        ax.set_ylabel(r"Re $\lambda$ [1/s]")
        ax.set_title(title, fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[1].set_xlabel(style.axis_label(state))
    fig.tight_layout()
    return style.save_figure(fig, path)


def save_scheduled_diagram(path: str, branches, summary, schedule, x: str = "delta_stab", y: str = "alpha",
                           title: str | None = None) -> str:
    """Bifurcation diagram of a scheduled system (paper figs. 8 and 10): the LPs located on the transition
    (interpolation-scale wiggles of the schedule) are summarised in one note instead of drawn one by one."""
    plt = style.pyplot()
    main = branches[0]
    i = list(main.state_names).index(schedule.state)
    lo, hi = summary.state_range
    width = max(summary.p_spread * 10, 1e-9)

    def on_transition(sp):
        return (getattr(sp.type, "value", str(sp.type)) == "LP"
                and min(lo, schedule.start) - 1e-9 <= sp.state[i] <= max(hi, schedule.end) + 1e-9
                and abs(sp.parameter.get(main.parameter_name, np.inf) - summary.p_fixed) <= width)

    shown = [dataclasses.replace(main, special_points=[sp for sp in main.special_points if not on_transition(sp)])]
    shown += list(branches[1:])
    fig, ax = plt.subplots(figsize=(style.FIGSIZE[0] + 1.6, style.FIGSIZE[1]))
    draw(ax, shown, x, y)
    if summary.n_lp_on_transition:
        xt = float(units.to_display(x, summary.p_fixed))
        ax.text(0.99, 0.02, f"transition at {xt:g}°: {summary.n_lp_on_transition} LPs within "
                f"{units.to_display(x, summary.p_spread):.1g}° (schedule wiggles), not drawn",
                transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
                bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9))
    style.finish(fig, ax, title)
    return style.save_figure(fig, path)
