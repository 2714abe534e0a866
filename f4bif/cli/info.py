"""`f4bif info`: a summary of the aircraft model, stating that the F-4J data are a reconstruction."""

from __future__ import annotations

import os

import click

from f4bif.cli._common import handle_errors
from f4bif.errors import CaseError
from f4bif.runs.check import run_info

RECONSTRUCTION = ("The F-4J data shipped with f4bif are a documented reconstruction of an F-4J-class data "
                  "set, calibrated to reproduce the dynamics published by Lowenberg (1998); they are not the "
                  "Mitchell, Johnston & Myers (1980) tables.")


@click.command("info")
@click.option("--order", type=click.Choice(["5", "7", "8", "10"]), default="8", show_default=True)
@click.option("--interpolation", type=click.Choice(["cubic", "linear", "pchip", "akima"]), default="cubic",
              show_default=True)
@click.option("--tables", type=click.Path(file_okay=False), default=None,
              help="Directory of your own <NAME>.csv tables.")
@handle_errors
def info(order: str, interpolation: str, tables: str | None) -> None:
    """Summarise the aircraft model: states, mass and geometry, flight condition, table source.

    Example: f4bif info --order 8
    """
    if tables is not None and not os.path.isdir(tables):
        raise CaseError("directory not found", key="--tables", value=tables)
    text = run_info(order=int(order), interpolation=interpolation, tables=tables)
    click.echo(text)
    if tables is None and "reconstruction" not in text:
        click.echo(RECONSTRUCTION)
