"""`f4bif export-auto CASE DIR`: write a self-contained AUTO-07p model (C source, constants) of a case's aircraft."""

from __future__ import annotations

import click

from f4bif.cli._common import handle_errors
from f4bif.io.case import load_case
from f4bif.runs.export_auto import run_export_auto


@click.command("export-auto")
@click.argument("case", type=click.Path(dir_okay=False, exists=True))
@click.argument("directory", type=click.Path(file_okay=False))
@click.option("--name", default=None, help="AUTO model name (file stem); default: the case name.")
@handle_errors
def export_auto(case: str, directory: str, name: str | None) -> None:
    """Write CASE's aircraft as an AUTO-07p model into DIRECTORY.

    The C file embeds the aerodynamic tables (the piecewise-polynomial coefficients f4bif interpolates
    with), the equations of motion and the case's start point; c.NAME and c.NAME.m continue the
    equilibria in the free parameter upwards and downwards. README.txt says how to run them.

    Example: f4bif export-auto cases/fig1_baseline.yaml auto/fig1
    """
    exp = run_export_auto(load_case(case), directory, name=name)
    for p in exp.files:
        click.echo(str(p))
