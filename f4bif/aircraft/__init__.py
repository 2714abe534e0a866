"""Declarative aircraft definitions (a directory with aircraft.yaml and CSV tables; docs/aircraft-format.md)
and the flat-earth rigid-body model built from them (13 states, trims, an `ODESystem` for continuation).

    from f4bif.aircraft import load, FlightModel
    m = FlightModel(load("f16-lofi"))
    xdot = m.rhs(x13, m.controls({"throttle": 0.9}), m.params({"xcg": 0.4}))
"""

from f4bif.aircraft.definition import STATES, Definition, installed, load, resolve
from f4bif.aircraft.model import REDUCED, FlightModel, TrimError, TrimResult
from f4bif.aircraft.tables import OutsideTable, Table

__all__ = ["REDUCED", "STATES", "Definition", "FlightModel", "OutsideTable", "Table", "TrimError", "TrimResult",
           "installed", "load", "resolve"]
