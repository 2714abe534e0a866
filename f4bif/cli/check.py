"""`f4bif check CASE...`: validate case files (and load their aircraft tables) without computing anything."""

from __future__ import annotations

import sys

import click

from f4bif import units
from f4bif.cli._common import EXIT_BAD_INPUT, handle_errors, input_errors, output_options
from f4bif.io.case import load_case
from f4bif.runs.check import run_check
from f4bif.runs.outputs import check_outputs


def describe(case) -> str:
    m = case.model
    if case.declarative:
        parts = [f"aircraft {m['aircraft']}", f"order {m['order']}", f"altitude {m['altitude']:g} m"]
    else:
        parts = [f"order {m['order']}", f"{m['interpolation']} tables"]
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


@click.command("check")
@click.argument("cases", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--no-model", is_flag=True, help="Skip loading the aircraft tables (schema check only).")
@output_options
@handle_errors
def check(cases: tuple[str, ...], no_model: bool, output_dir: str | None, allow_outside: bool) -> None:
    """Validate CASE files: schema, units, ranges, referenced files, the aircraft tables and schedules.

    Prints one line per case ('ok (...)' on stdout, 'error: ...' on stderr); exit status 2 if any case
    is bad. The output paths are checked as the commands that write them check them (same options).
    Nothing is computed or written.

    Example: f4bif check cases/*.yaml
    """
    bad = 0
    for path in cases:
        try:
            case = load_case(path)
            check_outputs(case, "check", output_dir=output_dir, allow_outside=allow_outside)
            run_check(case, model=not no_model)
        except input_errors() as err:
            click.echo(f"error: {' '.join(str(err).splitlines())}", err=True)
            bad += 1
            continue
        click.echo(f"{path}: ok ({describe(case)})")
    if bad:
        sys.exit(EXIT_BAD_INPUT)
