"""`f4bif linearize RESULT --case CASE (--label N | --index I [--branch B]) [-o OUT]`: A, B, C, D at a point."""

from __future__ import annotations

import click

from f4bif.cli._common import handle_errors
from f4bif.io.case import load_case
from f4bif.runs.linearize import run_linearize


@click.command("linearize")
@click.argument("result", type=click.Path(dir_okay=False, exists=True))
@click.option("--case", "case_file", required=True, type=click.Path(dir_okay=False, exists=True),
              help="The case file that supplies the model (as `tailor --modal`).")
@click.option("--label", type=int, default=None, help="LAB of a special point (as `f4bif points` numbers them).")
@click.option("--index", type=int, default=None, help="Instead: point index on --branch (negative from the end).")
@click.option("--branch", default=None, help="With --index: the branch id (default: the first).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Write A, B, C, D: .mat (MATLAB linmod names, StateName/InputName), .npz or .json.")
@handle_errors
def linearize(result: str, case_file: str, label: int | None, index: int | None, branch: str | None,
              output: str | None) -> None:
    """The linear model dx' = A dx + B du, y = C dx + D du (C = I, D = 0) at a point of RESULT, internal
    units (rad, rad/s, m/s, N), and its modes (eigenvalue, frequency, damping ratio).

    Example: f4bif linearize results/fig1_baseline.h5 --case cases/fig1_baseline.yaml --label 1 -o hb1.mat
    """
    lin = run_linearize(load_case(case_file), result, label=label, index=index, branch=branch, output=output)
    click.echo(f"linearization at {lin.where}: {lin.A.shape[0]} states ({', '.join(lin.state_names)}), "
               f"{lin.B.shape[1]} inputs ({', '.join(lin.input_names)})")
    click.echo(lin.modal_table())
    if lin.path:
        click.echo(f"  -> {lin.path}")
