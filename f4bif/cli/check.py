"""`f4bif check CASE...`: validate case files (and load their aircraft tables) without computing anything."""

from __future__ import annotations

import click

from f4bif.cli import main
from f4bif.cli._common import handle_errors
from f4bif.io.case import load_case
from f4bif import units


def describe(case) -> str:
    parts = [f"order {case.model['order']}", f"{case.model['interpolation']} tables"]
    if case.free is not None:
        f = case.free
        lo, hi = units.to_display(f.name, f.min), units.to_display(f.name, f.max)
        u = units.display_unit(f.name)
        sc = f", scale {f.scale:g}" if f.scale != 1.0 else ""
        parts.append(f"free {f.name} {lo:g} ... {hi:g} {u}{sc}")
    if case.start is not None:
        parts.append(f"start {case.start.kind}")
    if case.schedules:
        parts.append(f"{len(case.schedules)} schedule(s)")
    if case.sections:
        parts.append("sections " + ", ".join(sorted(case.sections)))
    parts.append(f"-> {case.output_h5}")
    return ", ".join(parts)


@main.command("check")
@click.argument("cases", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--no-model", is_flag=True, help="Skip loading the aircraft tables (schema check only).")
@handle_errors
def check(cases: tuple[str, ...], no_model: bool) -> None:
    """Validate CASE files: schema, units, ranges, referenced files, and the aircraft tables.

    Prints one line per valid case; the first bad one ends the run with exit status 2.

    Example: f4bif check cases/fig1_baseline.yaml
    """
    for path in cases:
        case = load_case(path)
        if not no_model:
            from f4bif.pipeline import build_aircraft, build_schedules
            build_aircraft(case)
            if case.schedules:
                build_schedules(case)
        click.echo(f"{path}: ok ({describe(case)})")
