"""The `f4bif` command line: a click group (`group.py`) whose commands, one module each, are imported when
they run."""

from f4bif.cli.group import main

__all__ = ["main"]
