"""`f4bif plot RESULT.h5 --x NAME --y NAME`: bifurcation diagrams in the paper's conventions."""

from __future__ import annotations

import os

import click

from f4bif.cli._common import handle_errors
from f4bif.errors import CaseError
from f4bif.io.hdf5 import read_results
from f4bif.io.sections import PLOT_SUFFIXES
from f4bif.plot.diagrams import save_diagram


@click.command("plot")
@click.argument("result", type=click.Path(dir_okay=False))
@click.option("--x", "x", required=True, help="Horizontal axis: the free parameter or a state.")
@click.option("--y", "y", required=True, multiple=True, help="Vertical axis (repeat for stacked panels).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Image file (default: RESULT_<y>_vs_<x>.png beside RESULT).")
@click.option("--branch", "branch_ids", multiple=True, help="Only this branch (id or label); repeatable.")
@click.option("--no-periodic", is_flag=True, help="Leave out cycle maxima of periodic branches.")
@click.option("--title", default=None, help="Figure title.")
@handle_errors
def plot(result: str, x: str, y: tuple[str, ...], output: str | None, branch_ids: tuple[str, ...],
         no_periodic: bool, title: str | None) -> None:
    """Draw y against x for every branch of RESULT: solid stable, dashed unstable, open circles at Hopf
    points, squares at folds, triangles at branch points; cycle maxima filled (stable) or open
    (unstable). Angles in degrees, rates in deg/s.

    Example: f4bif plot results/fig1_baseline.h5 --x delta_stab --y alpha --y p
    """
    path = output or f"{os.path.splitext(result)[0]}_{'_'.join(y)}_vs_{x}.png"
    if not path.lower().endswith(PLOT_SUFFIXES):
        raise CaseError(f"an image file must end with {', '.join(PLOT_SUFFIXES)}", key="--output", value=path)
    if os.path.isdir(path):
        raise CaseError("is a directory", key="--output", value=path)
    res = read_results(result)
    br, pr = res.branches, [] if no_periodic else res.periodic
    if branch_ids:
        br = [b for b in br if b.id in branch_ids or b.label in branch_ids]
        pr = [b for b in pr if b.id in branch_ids or b.label in branch_ids]
    save_diagram(path, br, x=x, y=list(y), periodic=pr, title=title)
    click.echo(path)
