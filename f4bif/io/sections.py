"""Schemas of the core case-file sections (model, controls, free_parameter, start, schedules, continuation, output)."""

from __future__ import annotations

from f4bif.facts import (
    CONTROL_NAMES,
    SAS_KEYS,
    SAS_STATE_NAMES,
    STATE_NAMES,
    STATE_RANGES,
)
from f4bif.model.tables import COEFFICIENTS
from f4bif.io.schema import Context, List, Mapping, Path, Scalar, Spec, suggest
from f4bif.units import display_unit

INTERPOLATION = ("cubic", "linear", "pchip", "akima")
SAS_MAX = 1e6      # |SAS gain or time constant|: larger values overflow the model's arithmetic
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
DETECTABLE = ("LP", "HB", "BP")


def _state_value(name: str) -> Scalar:
    lo, hi = STATE_RANGES.get(name, (None, None))
    return Scalar(float, min=lo, max=hi, unit=display_unit(name))


class StateMapping(Spec):
    """A mapping state name -> value (display units): the 8 rigid-body states and, with `allow_extra`,
    the two SAS states of order 10 (checked against the model order when the start point is built)."""

    def __init__(self, *, allow_extra: bool = True, **kw):
        super().__init__(**kw)
        self.allow_extra = allow_extra

    def validate(self, value, path, ctx: Context):
        if not isinstance(value, dict):
            raise ctx.error(path, f"must be a mapping state name -> value, not {type(value).__name__}", value)
        out = {}
        for k, v in value.items():
            sub = f"{path}.{k}"
            if k in STATE_RANGES:
                out[k] = _state_value(k).validate(v, sub, ctx)
            elif self.allow_extra and k in SAS_STATE_NAMES:
                out[k] = Scalar(float).validate(v, sub, ctx)
            else:
                names = STATE_NAMES + (SAS_STATE_NAMES if self.allow_extra else ())
                raise ctx.error(sub, f"unknown state{suggest(str(k), names)}; states: {', '.join(names)}")
        return self._post(out, path, ctx)


MODEL = Mapping({
    "aircraft": Scalar(str, choices=("f4j",), default="f4j"),
    "order": Scalar(int, choices=(5, 7, 8, 10), default=8),
    "interpolation": Scalar(str, choices=INTERPOLATION, default="cubic"),
    "aero_tables": Path(kind="dir", doc="directory of <NAME>.csv tables in the f4bif table format"),
    "fixed_states": StateMapping(allow_extra=False),
    "sas": Mapping(values=Scalar(float, min=-SAS_MAX, max=SAS_MAX), keys=SAS_KEYS),
    "table_scale": Mapping(values=Scalar(float), keys=COEFFICIENTS,
                           doc="coefficient -> factor its table is multiplied by, e.g. {Cn_beta: 1.1}"),
}, default={})

CONTROLS = Mapping({name: Scalar(float, unit=display_unit(name)) for name in CONTROL_NAMES}, default={})

FREE_PARAMETER = Mapping({
    "name": Scalar(str, choices=CONTROL_NAMES, required=True, doc="the control to continue in"),
    "min": Scalar(float, required=True),
    "max": Scalar(float, required=True),
    "start": Scalar(float),
    "scale": Scalar(float, nonzero=True, default=1.0, min=-100.0, max=100.0),
    "beyond_travel": Scalar(bool, default=False),
})

START = Mapping({
    "trim": Mapping({
        "alpha_guess_deg": Scalar(float, min=-90.0, max=110.0, unit="deg"),
        "guess": StateMapping(),
        "V": Scalar(float, positive=True, max=1000.0, unit="m/s", doc="speed of the trimmed flight"),
        "gamma_deg": Scalar(float, min=-90.0, max=90.0, unit="deg", doc="flight-path angle (theta = alpha + gamma)"),
        "theta_deg": Scalar(float, min=-180.0, max=180.0, unit="deg", doc="pitch attitude held in the trim"),
        "turn_rate_deg_s": Scalar(float, min=-90.0, max=90.0, unit="deg/s",
                                  doc="turn rate psi-dot of a coordinated turn (beta = 0; positive turns right)"),
        "solve_for": List(Scalar(str, choices=CONTROL_NAMES), min_len=1, max_len=4,
                          doc="controls the trim solves, in order (default: the free parameter, then thrust; in "
                              "a turn delta_a and delta_r first)"),
    }),
    "state": StateMapping(),
    "from_result": Mapping({
        "file": Path(suffixes=(".h5", ".hdf5"), required=True),
        "branch": Scalar(str),
        "index": Scalar(int, default=0, doc="point index on the branch"),
        "label": Scalar(int, min=1, doc="LAB of a special point, as `f4bif points` numbers them (instead of branch and index)"),
    }),
}, one_of=[("trim", "state", "from_result")])

SCHEDULE = Mapping({
    "control": Scalar(str, choices=CONTROL_NAMES, required=True),
    "state": Scalar(str, choices=STATE_NAMES, required=True),
    "table": Path(suffixes=(".csv",)),
    "from_result": Path(suffixes=(".csv", ".h5", ".hdf5")),
    "interpolation": Scalar(str, choices=INTERPOLATION),
}, one_of=[("table", "from_result")])
SCHEDULES = List(SCHEDULE, default=list)

CONTINUATION = Mapping({
    "ds": Scalar(float, positive=True, default=0.01),
    "ds_min": Scalar(float, positive=True, default=1e-6),
    "ds_max": Scalar(float, positive=True, default=0.1),
    "max_steps": Scalar(int, min=1, max=10_000_000, default=500),
    "newton_tol": Scalar(float, positive=True, max=1.0, default=1e-10),
    "newton_max_iter": Scalar(int, min=1, max=1000, default=8),
    "locate_tol": Scalar(float, positive=True, max=1.0, default=1e-9),
    "detect": List(Scalar(str, choices=DETECTABLE), default=lambda: list(DETECTABLE)),
    "direction": Scalar(str, choices=("both", "forward", "backward"), default="both"),
    "discover": Scalar(bool, default=False),
    "discovery": Mapping({
        "n_seeds": Scalar(int, min=1, max=100_000, default=64),
        "n_par": Scalar(int, min=1, max=1000, default=5),
        "seed": Scalar(int, min=0, default=0),
        "max_branches": Scalar(int, min=1, max=1000, default=40),
        "mirrors": Scalar(bool, default=True),
        "switch": Scalar(bool, default=True),
        "dedup_tol": Scalar(float, positive=True, default=1e-3),
        "bounds": Mapping(values=List(Scalar(float), min_len=2, max_len=2), keys=STATE_NAMES),
    }, default={}),
    "labels": Mapping(values=Scalar(str)),
    "eigenvectors": Scalar(bool, default=False),
    "sensitivities": Scalar(bool, default=False),
}, default={})

def plot_suffix(value, path: str, ctx: Context) -> None:
    """A plot file must end with a suffix the figure writer knows."""
    if not value.lower().endswith(PLOT_SUFFIXES) or value.endswith(("/", "\\")):
        raise ctx.error(path, f"a plot file must end with {', '.join(PLOT_SUFFIXES)}", value)


PLOT = Mapping({
    "x": Scalar(str, required=True),
    "y": Scalar(str, required=True),
    "file": Scalar(str, check=plot_suffix),
    "title": Scalar(str),
})

OUTPUT = Mapping({
    "h5": Scalar(str, doc="HDF5 result path, relative to the working directory"),
    "plots": List(PLOT),
    "dir": Scalar(str, default="results"),
}, default={})

CORE_SECTIONS: dict[str, Spec] = {
    "name": Scalar(str),
    "description": Scalar(str),
    "model": MODEL,
    "controls": CONTROLS,
    "free_parameter": FREE_PARAMETER,
    "start": START,
    "schedules": SCHEDULES,
    "continuation": CONTINUATION,
    "output": OUTPUT,
}
