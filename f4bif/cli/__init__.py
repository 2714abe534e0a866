"""The `f4bif` command line: a click group (`group.py`); each command lives in its own module, which adds
itself to the group when imported here."""

from f4bif.cli import (  # noqa: F401  (commands)
                       basins,
                       check,
                       continue_,
                       export_auto,
                       info,
                       periodic,
                       plot,
                       points,
                       simulate,
                       sweep,
                       tailor,
)
from f4bif.cli.group import main

__all__ = ["main"]
