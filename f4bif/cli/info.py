"""`f4bif info`: a summary of the aircraft model, stating that the F-4J data are a reconstruction."""

from __future__ import annotations

import click

from f4bif.cli import main
from f4bif.cli._common import handle_errors

RECONSTRUCTION = ("The F-4J data shipped with f4bif are a documented reconstruction of an F-4J-class data "
                  "set, calibrated to reproduce the dynamics published by Lowenberg (1998); they are not the "
                  "Mitchell, Johnston & Myers (1980) tables.")


@main.command("info")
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
    from f4bif.errors import CaseError, DataError
    import os
    if tables is not None and not os.path.isdir(tables):
        raise CaseError("directory not found", key="--tables", value=tables)
    from f4bif.model import Aircraft
    try:
        ac = Aircraft.from_config(order=int(order), interpolation=interpolation, aero_tables=tables)
    except DataError as err:   # no case file here: the table file (or the directory) names the problem
        raise CaseError.wrap(err) from None
    text = ac.summary()
    click.echo(text)
    if "reconstruction" not in text:
        click.echo(RECONSTRUCTION)
