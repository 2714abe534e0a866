"""`f4bif aircraft list`: the installed declarative aircraft definitions, with provenance."""

from __future__ import annotations

import json

import click

from f4bif.cli._common import handle_errors
from f4bif.runs.aircraft_cmds import run_aircraft_list


@click.group("aircraft")
def aircraft() -> None:
    """Declarative aircraft definitions (docs/aircraft-format.md)."""


@aircraft.command("list")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@handle_errors
def list_(as_json: bool) -> None:
    """List the installed aircraft (name, title, directory, provenance).

    Example: f4bif aircraft list
    """
    items = run_aircraft_list()
    if as_json:
        click.echo(json.dumps(items, indent=2))
        return
    click.echo("built-in (default of the case-file commands): the compiled F-4J-class model, see f4bif info; "
               "f4 below is the same model as a definition")
    for it in items:
        click.echo(f"{it['name']}: {it['title']}\n  {it['directory']}\n  provenance: {it['provenance']}")
