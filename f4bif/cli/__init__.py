"""The `f4bif` command line: a click group (`group.py`); each command lives in its own module, which adds
itself to the group when imported here."""

from f4bif.cli import (  # noqa: F401  (commands)
                       aircraft,
                       check,
                       continue_,
                       export_auto,
                       info,
                       periodic,
                       plot,
                       points,
                       rhs,
                       simulate,
                       tailor,
                       trim,
)
from f4bif.cli.group import main

__all__ = ["main"]
