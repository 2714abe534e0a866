"""The aircraft model: tables, interpolants, atmosphere, coefficient build-up, equations of motion, `Aircraft`."""

from .aircraft import Aircraft
from .equations import CONTROL_NAMES, STATE_NAMES
from .interp import OutOfTableRange, make_interpolant
from .tables import load_tables
from .trim import TrimError

__all__ = ["Aircraft", "CONTROL_NAMES", "STATE_NAMES", "OutOfTableRange", "TrimError", "make_interpolant",
           "load_tables"]
