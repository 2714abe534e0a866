"""Case-file sections for a declarative aircraft (`model.aircraft` names a definition of f4bif/aircraft,
e.g. `f16-lofi`, or a directory holding an aircraft.yaml): the model, the controls and the free parameter
come from the definition (its control names, units and travel), the start may be a trim at a speed and a
flight-path angle, and `simulate` is the subset that needs no F-4 control laws.

Values are written in the units of case files: angles in deg, rates in deg/s, speeds in m/s, a control in
its own `unit`, a parameter dimensionless; altitude and trim speed may carry a unit ("3000 ft", "150 m/s").
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from f4bif import aircraft, units
from f4bif.aircraft import quantity as qty
from f4bif.aircraft.tables import KINDS
from f4bif.errors import DataError
from f4bif.io.schema import Context, List, Mapping, Path, Scalar, Spec, suggest
from f4bif.io.schema_simulate import METHODS
from f4bif.io.schema_tailor import TAILOR
from f4bif.io.sections import INTERPOLATION

if TYPE_CHECKING:
    from f4bif.aircraft import Definition

POWER = ("lag", "held")           # the engine's power state: a state (order 13) or held at its command (12)
# Display unit and factor (internal -> display) of the states of the reduced system.
STATE_DISPLAY = {"V": ("m/s", 1.0), "alpha": ("deg", units.UNITS["alpha"][1]),
                 "beta": ("deg", units.UNITS["beta"][1]), "phi": ("deg", units.UNITS["phi"][1]),
                 "theta": ("deg", units.UNITS["theta"][1]), "p": ("deg/s", units.UNITS["p"][1]),
                 "q": ("deg/s", units.UNITS["q"][1]), "r": ("deg/s", units.UNITS["r"][1]),
                 "power": ("percent", 1.0)}


class Quantity(Spec):
    """A number in `default_unit`, or a string "NUMBER UNIT" of the dimension `dim`; validated to SI."""

    def __init__(self, dim: tuple, default_unit: str, **kw):
        super().__init__(**kw)
        self.dim, self.default_unit = dim, default_unit

    def validate(self, value: Any, path: str, ctx: Context) -> Any:
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise ctx.error(path, f"must be a number ({self.default_unit}) or 'NUMBER UNIT'", value)
        try:
            return self._post(qty.to_si(value, self.dim, default_unit=self.default_unit), path, ctx)
        except DataError as err:
            raise ctx.error(path, err.message, value) from None


def state_names(order: int) -> tuple[str, ...]:
    """States of the reduced system of a definition at `order` (13: with the engine's power state)."""
    return aircraft.REDUCED + (("power",) if order == 13 else ())


def declare_units(d: Definition) -> None:
    """Make the display units of the definition's controls, parameters and power state known to
    `f4bif.units` (plots, result files and the periodic section read them by name)."""
    for n, (u, f) in STATE_DISPLAY.items():
        units.declare(n, u, f)
    for c in d.controls.values():
        if c.name in units.UNITS:       # an F-4 name (f16-hifi's thrust): shown in the F-4's SI unit
            continue
        unit = "" if c.unit == "1" else c.unit
        units.declare(c.name, unit, 1.0 / c.to_si)
    for p in d.parameters:
        units.declare(p, "", 1.0)


class StateValues(Spec):
    """A mapping state -> value (display units) over the reduced states of a definition."""

    def __init__(self, names: tuple[str, ...], **kw):
        super().__init__(**kw)
        self.names = names

    def validate(self, value, path, ctx: Context):
        if not isinstance(value, dict):
            raise ctx.error(path, f"must be a mapping state name -> value, not {type(value).__name__}", value)
        out = {}
        for k, v in value.items():
            if k not in self.names:
                raise ctx.error(f"{path}.{k}", f"unknown state{suggest(str(k), self.names)}; "
                                f"states: {', '.join(self.names)}")
            out[k] = Scalar(float, unit=STATE_DISPLAY[k][0]).validate(v, f"{path}.{k}", ctx)
        return self._post(out, path, ctx)


def specs(d: Definition) -> dict[str, Spec]:
    """The sections whose keys depend on the definition: model, controls, free_parameter, start, simulate,
    schedules and tailor (their controls the definition's, their states the reduced system's)."""
    names = state_names(13 if d.engine.model == "stevens-lewis" else 12)
    model = Mapping({
        "aircraft": Scalar(str, required=True),
        "altitude": Quantity(qty.LENGTH, "m", doc="altitude held by the continuation (default: the "
                                                     "definition's condition)"),
        "params": Mapping(values=Scalar(float), keys=tuple(d.parameters)),
        "power": Scalar(str, choices=POWER, default="lag", doc="engine power: a state (lag) or held at "
                                                               "its commanded value"),
        "constants": Scalar(str, choices=("exact", "rounded"), default="exact"),
        "interpolation": Scalar(str, choices=KINDS, doc="overrides every table's interpolation"),
    })
    controls = Mapping({c.name: Scalar(float, unit="" if c.unit == "1" else c.unit) for c in d.controls.values()},
                       default={})
    free = Mapping({
        "name": Scalar(str, choices=tuple(d.controls) + tuple(d.parameters), required=True,
                       doc="the control or parameter to continue in"),
        "min": Scalar(float, required=True),
        "max": Scalar(float, required=True),
        "start": Scalar(float),
        "beyond_travel": Scalar(bool, default=False),
    })
    start = Mapping({
        "trim": Mapping({
            "speed": Quantity(qty.SPEED, "m/s", required=True),
            "gamma": Scalar(float, min=-90.0, max=90.0, default=0.0, unit="deg"),
        }),
        "state": StateValues(names),
        "from_result": Mapping({
            "file": Path(suffixes=(".h5", ".hdf5"), required=True),
            "branch": Scalar(str),
            "index": Scalar(int, default=0),
        }),
    }, one_of=[("trim", "state", "from_result")])
    simulate = Mapping({
        "t_end": Scalar(float, positive=True, required=True, unit="s"),
        "t_start": Scalar(float, min=0.0, default=0.0, unit="s"),
        "method": Scalar(str, choices=METHODS, default="DOP853"),
        "rtol": Scalar(float, positive=True, max=0.1, default=1e-8),
        "atol": Scalar(float, positive=True, max=1.0, default=1e-10),
        "max_step": Scalar(float, positive=True, unit="s"),
        "sample_rate": Scalar(float, positive=True, default=50.0, unit="Hz"),
        "perturb": StateValues(names),
        "plots": Mapping({"states": List(Scalar(str, choices=names + tuple(d.controls)))}),
    }, default=None)
    ctl_names = tuple(d.controls)
    schedules = List(Mapping({
        "control": Scalar(str, choices=ctl_names, required=True),
        "state": Scalar(str, choices=names, required=True),
        "table": Path(suffixes=(".csv",)),
        "from_result": Path(suffixes=(".csv", ".h5", ".hdf5")),
        "interpolation": Scalar(str, choices=INTERPOLATION),
    }, one_of=[("table", "from_result")]), default=list)
    tailor = Mapping({**TAILOR.fields,
                      "state": Scalar(str, choices=names, required=True, doc="state made the free parameter"),
                      "control": Scalar(str, choices=ctl_names, required=True, doc="control made an unknown"),
                      "prescribed": List(Mapping({
                          "control": Scalar(str, choices=ctl_names, required=True),
                          "table": Path(suffixes=(".csv", ".h5", ".hdf5"), required=True),
                          "interpolation": Scalar(str, choices=INTERPOLATION),
                      }), default=list)}, default=None)
    return {"model": model, "controls": controls, "free_parameter": free, "start": start, "simulate": simulate,
            "schedules": schedules, "tailor": tailor}
