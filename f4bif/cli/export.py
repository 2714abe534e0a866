"""`f4bif export RESULT --format mat|csv [-o OUT]`: branches and special points for MATLAB or a spreadsheet."""

from __future__ import annotations

import click

from f4bif.cli._common import handle_errors
from f4bif.runs.export import FORMATS, run_export


@click.command("export")
@click.argument("result", type=click.Path(dir_okay=False, exists=True))
@click.option("--format", "fmt", type=click.Choice(FORMATS), required=True)
@click.option("-o", "--output", default=None,
              help="mat: the file (default RESULT.mat); csv: the folder (default RESULT_csv/).")
@handle_errors
def export_cmd(result: str, fmt: str, output: str | None) -> None:
    """Write the equilibrium branches and special points of RESULT in display units: one .mat file
    (struct `branches` with a data matrix and column names per branch, struct `points`), or CSV files (one
    per branch and points.csv, a header row naming each column with its unit).

    Example: f4bif export results/fig1_baseline.h5 --format csv
    """
    for p in run_export(result, fmt, output):
        click.echo(p)
