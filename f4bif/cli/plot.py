"""`f4bif plot RESULT.h5 --x NAME --y NAME`: bifurcation diagrams in the paper's conventions."""

from __future__ import annotations

import os

import click

from f4bif.cli._common import handle_errors
from f4bif.errors import CaseError
from f4bif.io.hdf5 import read_results
from f4bif.io.sections import PLOT_SUFFIXES
from f4bif.plot import style
from f4bif.plot.cycles2 import curve_names, cycle_curve_figure
from f4bif.plot.diagrams import eigenvalue_figure, save_diagram


@click.command("plot")
@click.argument("results", metavar="RESULT...", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--x", "x", required=True, help="Horizontal axis: the free parameter or a state.")
@click.option("--y", "y", multiple=True,
              help="Vertical axis (repeat for stacked panels): a state or parameter; for periodic branches also "
                   "period, l2, amplitude:STATE, max:STATE, min:STATE.")
@click.option("--eigenvalues", type=click.Choice(["real", "locus"]), default=None,
              help="Instead: the eigenvalues along the branches (real parts against --x, or the root locus).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Image file (default: RESULT_<y>_vs_<x>.png beside the first RESULT).")
@click.option("--branch", "branch_ids", multiple=True, help="Only this branch (id or label); repeatable.")
@click.option("--no-periodic", is_flag=True, help="Leave out the periodic branches.")
@click.option("--title", default=None, help="Figure title.")
@handle_errors
def plot(results: tuple[str, ...], x: str, y: tuple[str, ...], eigenvalues: str | None, output: str | None,
         branch_ids: tuple[str, ...], no_periodic: bool, title: str | None) -> None:
    """Draw y against x for every branch of RESULT (several results: overlaid, each branch named
    FILE:branch): solid stable, dashed unstable, open circles at Hopf points, squares at folds, triangles
    at branch points; cycles as filled (stable) or open (unstable) circles. Angles in degrees, rates in
    deg/s.

    Also: --y period --y amplitude:phi for cycle families, two result files overlaid, --eigenvalues real.
    For the curves of `periodic --curve` (LPC, PD, NS): --x and --y their two parameters (the curves with
    their codim-2 points, as in figure 12), or --y period, theta, l2, amplitude:STATE, max:STATE, min:STATE.

    Example: f4bif plot results/fig1_baseline.h5 --x delta_stab --y alpha --y p
    """
    if not y and eigenvalues is None:
        raise CaseError("give at least one --y (or --eigenvalues)", key="--y")
    what = f"eigenvalues_{eigenvalues}" if eigenvalues else "_".join(y).replace(":", "-")
    path = output or f"{os.path.splitext(results[0])[0]}_{what}_vs_{x}.png"
    if not path.lower().endswith(PLOT_SUFFIXES):
        raise CaseError(f"an image file must end with {', '.join(PLOT_SUFFIXES)}", key="--output", value=path)
    if os.path.isdir(path):
        raise CaseError("is a directory", key="--output", value=path)
    br, pr, cc = [], [], []
    for k, result in enumerate(results):
        res = read_results(result)
        b_k, p_k, c_k = res.branches, [] if no_periodic else res.periodic, res.cycle_curves
        if branch_ids:
            b_k = [b for b in b_k if b.id in branch_ids or b.label in branch_ids]
            p_k = [b for b in p_k if b.id in branch_ids or b.label in branch_ids]
            c_k = [b for b in c_k if b.id in branch_ids or b.label in branch_ids]
        if len(results) > 1:                       # one name space for the overlay: FILE:branch
            stem = os.path.splitext(os.path.basename(result))[0]
            for b in b_k + p_k + c_k:
                b.label = f"{stem}:{b.label or b.id}"
                b.id = f"{k}:{b.id}"
        br += b_k
        pr += p_k
        cc += c_k
    # curves of cycle bifurcations: their parameter plane or the measures of their orbits
    if cc and not eigenvalues and (not (br or pr) or all(v in curve_names(cc, x) for v in y)):
        style.save_figure(cycle_curve_figure(cc, x, list(y), title=title), path)
        click.echo(path)
        return
    if eigenvalues:
        style.save_figure(eigenvalue_figure(br, x, locus=eigenvalues == "locus", title=title), path)
    else:
        save_diagram(path, br, x=x, y=list(y), periodic=pr, title=title)
    click.echo(path)
