"""Plot style of the paper's bifurcation diagrams: axis labels, line styles, markers and colours."""

from __future__ import annotations

import difflib
import os
from collections.abc import Sequence

from f4bif import units
from f4bif.files import atomic_path

# Axis labels (mathtext) for the state and control names of `f4bif.facts`.
SYMBOLS = {
    "p": r"$p$", "q": r"$q$", "r": r"$r$", "alpha": r"$\alpha$", "beta": r"$\beta$", "V": r"$V$",
    "phi": r"$\phi$", "theta": r"$\theta$", "delta_stab": r"$\delta_{stab}$", "delta_a": r"$\delta_a$",
    "delta_r": r"$\delta_r$", "thrust": r"$T$", "delta_tv": r"$\delta_\zeta$",
}

STABLE = dict(linestyle="-", linewidth=1.6)
UNSTABLE = dict(linestyle="--", linewidth=1.0)
# Special points: open circles at Hopf points, filled squares at folds, triangles at branch points.
MARKERS = {
    "HB": dict(marker="o", markersize=7, markerfacecolor="none", markeredgewidth=1.3),
    "LP": dict(marker="s", markersize=5),
    "BP": dict(marker="^", markersize=6),
    "LPC": dict(marker="D", markersize=5, markerfacecolor="none"),
    "PD": dict(marker="v", markersize=6, markerfacecolor="none"),
    "NS": dict(marker="*", markersize=9),
}
CYCLE_STABLE = dict(marker="o", markersize=3.5, linestyle="none")
CYCLE_UNSTABLE = dict(marker="o", markersize=3.5, linestyle="none", markerfacecolor="none")
# Distinct hues (navy, red, green, purple, orange, sky blue, brown, grey): no two branches alike.
COLORS = ("#1f3b73", "#b03a2e", "#1e8449", "#7d3c98", "#d68910", "#2e86c1", "#6e2c00", "#7f8c8d")
FIGSIZE = (6.4, 4.4)
DPI = 150


def axis_label(name: str, scale: float = 1.0) -> str:
    """'$\\alpha$ [deg]'; a scaled free parameter reads '4·$\\delta_{stab}$'-free, shown as the parameter."""
    sym = SYMBOLS.get(name, name)
    if scale != 1.0:
        sym = f"{sym} (control applied: {scale:g}·{sym})"
    u = units.display_unit(name)
    return f"{sym} [{u}]" if u else sym


def suggest(word: str, choices: Sequence[str]) -> str:
    """' (did you mean 'x'?)' for the closest of `choices`, or '' when none is close (the hint that
    case-file errors give too)."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def color(i: int) -> str:
    return COLORS[i % len(COLORS)]


def pyplot():
    """`matplotlib.pyplot`, on the backend named by $MPLBACKEND (default Agg, no display needed)."""
    import matplotlib  # deferred: matplotlib is heavy; only drawing code pays for it
    matplotlib.use(os.environ.get("MPLBACKEND", "Agg"), force=False)
    import matplotlib.pyplot as plt  # deferred: after the backend is chosen
    return plt


def label_axes(ax, x: str | None = None, y: str | None = None, scale: float = 1.0, grid: bool = True,
               legend: bool = False, legend_fontsize: float = 8, outside: bool = False) -> None:
    """Axis labels from state/control names (`axis_label`), a light grid and, if asked, the legend
    (`outside=True`: to the right of the axes, where it covers no data)."""
    if x is not None:
        ax.set_xlabel(axis_label(x, scale))
    if y is not None:
        ax.set_ylabel(axis_label(y))
    if grid:
        ax.grid(True, alpha=0.3)
    if legend and outside:
        ax.legend(fontsize=legend_fontsize, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    elif legend:
        ax.legend(fontsize=legend_fontsize, loc="best")


def finish(fig, ax=None, title: str | None = None) -> None:
    """Set the title of `ax` (when given) and tighten the figure's layout."""
    if title:
        ax.set_title(title)
    fig.tight_layout()


def save_figure(fig, path: str) -> str:
    """Write a figure atomically (`f4bif.files.atomic_path`; format from the suffix, PNG if none) and
    close it; returns path."""
    suffix = os.path.splitext(path)[1] or ".png"
    try:
        with atomic_path(path, suffix=suffix) as tmp:
            fig.savefig(tmp, dpi=DPI)
    finally:
        pyplot().close(fig)
    return path
