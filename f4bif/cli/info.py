"""`f4bif info`: a summary of the aircraft model, stating that the F-4J data are a reconstruction."""

from __future__ import annotations

import os

import click

from f4bif.cli._common import handle_errors
from f4bif.errors import CaseError
from f4bif.runs.aircraft_cmds import run_aircraft_info
from f4bif.runs.check import kernels_line, run_info

RECONSTRUCTION = ("The F-4J data shipped with f4bif are a documented reconstruction of an F-4J-class data "
                  "set, calibrated to reproduce the dynamics published by Lowenberg (1998); they are not the "
                  "Mitchell, Johnston & Myers (1980) tables.")


@click.command("info")
@click.option("--order", type=click.Choice(["5", "7", "8", "10"]), default="8", show_default=True)
@click.option("--interpolation", type=click.Choice(["cubic", "linear", "pchip", "akima"]), default="cubic",
              show_default=True)
@click.option("--tables", type=click.Path(file_okay=False), default=None,
              help="Directory of your own <NAME>.csv tables.")
@click.option("--aircraft", default=None,
              help="A declarative aircraft (f4bif aircraft list) instead of the built-in F-4.")
@handle_errors
def info(order: str, interpolation: str, tables: str | None, aircraft: str | None) -> None:
    """Summarise the aircraft model: states, mass and geometry, flight condition, table source.

    Example: f4bif info --order 8; f4bif info --aircraft f16-lofi
    """
    if aircraft is not None:
        src = click.get_current_context().get_parameter_source("interpolation")
        chosen = interpolation if src is not None and src.name != "DEFAULT" else None
        click.echo(run_aircraft_info(aircraft, interpolation=chosen))
        return
    if tables is not None and not os.path.isdir(tables):
        raise CaseError("directory not found", key="--tables", value=tables)
    text = run_info(order=int(order), interpolation=interpolation, tables=tables)
    click.echo(text)
    if tables is None and "reconstruction" not in text:
        click.echo(RECONSTRUCTION)
    click.echo(kernels_line())

