"""Bar plot of a mode's eigenvector magnitudes (paper fig. 5) from a `f4bif.tailoring.modal.ModalReport`."""

from __future__ import annotations

from f4bif.plot import style
from f4bif.tailoring.modal import ModalReport


def save_modal_plot(path: str, report: ModalReport, title: str | None = None) -> str:
    """Bar plot of the eigenvector magnitudes (dominant states highlighted), written atomically; returns
    the path."""
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=style.FIGSIZE)
    labels = [style.SYMBOLS.get(n, n) for n in report.state_names]
    colors = [style.color(1) if n in report.dominant else style.color(6) for n in report.state_names]
    ax.bar(range(len(labels)), report.magnitudes, color=colors)
    ax.set_xticks(range(len(labels)), labels)
    ax.set_ylabel("|eigenvector component| (internal units)")
    lam = report.eigenvalue
    ax.set_title(title or f"mode {lam.real:.4g} {'+' if lam.imag >= 0 else '-'} {abs(lam.imag):.4g}i ({report.plane})")
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return style.save_figure(fig, path)
