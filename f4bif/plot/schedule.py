"""Schedule plots (paper fig. 7): the scheduled control against the state, with stability and travel limits."""

from __future__ import annotations

import os
import tempfile

import numpy as np

from f4bif import units
from f4bif.plot import style


def draw_schedule(ax, schedule, branch=None, travel: float | None = None) -> None:
    """The schedule (interpolant) and, when given, the continuation points it came from, drawn solid
    where the original system (control frozen) is stable and dashed where it is not."""
    s, c = schedule.state, schedule.control
    grid = np.linspace(schedule.start, schedule.end, 400)
    vals = np.array([float(np.real(schedule.value(g))) for g in grid])
    ax.plot(units.to_display(s, grid), units.to_display(c, vals), color=style.color(0), linewidth=0.8,
            alpha=0.5, label=f"schedule ({schedule.kind})")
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
                ax.plot(xs[i0:j + 1], ys[i0:j + 1], color=style.color(1),
                        **(style.STABLE if st else style.UNSTABLE), label=lab)
                i0 = i
    if travel is not None:
        t = float(units.to_display(c, travel))
        for v in (t, -t):
            ax.axhline(v, color="0.4", linewidth=0.8, linestyle=":")
        ax.text(float(units.to_display(s, schedule.start)), t, f" travel ±{t:g}", va="bottom", fontsize=8)
    ax.set_xlabel(style.axis_label(s))
    ax.set_ylabel(style.axis_label(c))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def save_schedule_plot(path: str, schedule, branch=None, travel: float | None = None,
                       title: str | None = None) -> str:
    """Write the schedule figure (atomically, format from the suffix); returns the path."""
    import matplotlib
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"), force=False)
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=style.FIGSIZE)
    draw_schedule(ax, schedule, branch, travel)
    ax.set_title(title or f"{schedule.control} schedule against {schedule.state}")
    fig.tight_layout()
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    suffix = os.path.splitext(path)[1] or ".png"
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".plot.", suffix=suffix)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=style.DPI)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
