"""The `f4bif` click group. Each command lives in a module of its own, imported only when that command
runs (so that `f4bif --version` and `f4bif check` do not load the numerical engines)."""

from __future__ import annotations

import importlib
import logging

import click

from f4bif import __version__

# command name -> (module of f4bif.cli, name of the click command in it), in the order `--help` lists them
COMMANDS: dict[str, tuple[str, str]] = {
    "check": ("check", "check"),
    "continue": ("continue_", "continue_cmd"),
    "points": ("points", "points"),
    "plot": ("plot", "plot"),
    "info": ("info", "info"),
    "periodic": ("periodic", "periodic_cmd"),
    "tailor": ("tailor", "tailor_cmd"),
    "simulate": ("simulate", "simulate_cmd"),
    "export-auto": ("export_auto", "export_auto"),
    "aircraft": ("aircraft", "aircraft"),
    "rhs": ("rhs", "rhs"),
    "trim": ("trim", "trim"),
    "basins": ("basins", "basins_cmd"),
    "sweep": ("sweep", "sweep_cmd"),
    "linearize": ("linearize", "linearize"),
    "export": ("export", "export_cmd"),
}


class LazyGroup(click.Group):
    """A group whose commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS) + sorted(set(self.commands) - set(COMMANDS))

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name in self.commands or name not in COMMANDS:
            return self.commands.get(name)
        module, attr = COMMANDS[name]
        command = getattr(importlib.import_module(f"f4bif.cli.{module}"), attr)
        self.add_command(command, name)
        return command


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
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
