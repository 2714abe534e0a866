"""Declarative aircraft definitions (a directory with aircraft.yaml and CSV tables; docs/aircraft-format.md)
and the flat-earth rigid-body model built from them (13 states, trims, an `ODESystem` for continuation).

    from f4bif.aircraft import load, FlightModel
    m = FlightModel(load("f16-lofi"))
    xdot = m.rhs(x13, m.controls({"throttle": 0.9}), m.params({"xcg": 0.4}))
"""

from f4bif.lazy import lazy_names

_EXPORTS = {"STATES": "definition", "Definition": "definition", "installed": "definition", "load": "definition",
            "resolve": "definition", "REDUCED": "model", "FlightModel": "model", "TrimError": "model",
            "TrimResult": "model", "OutsideTable": "tables", "Table": "tables"}
# a case file of the built-in F-4 loads none of this package's modules: names are imported on first use
__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, globals())

__all__ = ["REDUCED", "STATES", "Definition", "FlightModel", "OutsideTable", "Table", "TrimError", "TrimResult",
           "installed", "load", "resolve"]
