"""The `f4bif` command line: a click group; each command lives in its own module and registers itself."""

from __future__ import annotations

import importlib
import logging

import click

from f4bif import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="f4bif")
@click.option("-v", "--verbose", count=True, help="More log output (-v info, -vv debug).")
@click.option("-q", "--quiet", is_flag=True, help="No progress bars, warnings only.")
@click.pass_context
def main(ctx: click.Context, verbose: int, quiet: bool) -> None:
    """f4bif: bifurcation analysis and bifurcation tailoring of nonlinear flight dynamics."""
    level = logging.WARNING if quiet or verbose == 0 else (logging.INFO if verbose == 1 else logging.DEBUG)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    ctx.ensure_object(dict)
    ctx.obj["quiet"] = quiet
    ctx.obj["verbose"] = verbose


# Command modules; each does `from f4bif.cli import main` and `@main.command(...)`.
_COMMANDS = ("check", "continue_", "points", "plot", "info", "periodic", "tailor", "simulate",
             "export_auto")

for _name in _COMMANDS:
    try:
        importlib.import_module(f"f4bif.cli.{_name}")
    except ModuleNotFoundError as _err:  # a command whose module is not there yet
        if _err.name != f"f4bif.cli.{_name}":
            raise
