"""The `tailor:` case-file section: which state becomes the free parameter, which control the unknown, range and checks."""

from __future__ import annotations

from dataclasses import dataclass

from f4bif import units
from f4bif.facts import CONTROL_NAMES, CONTROL_TRAVEL, STATE_NAMES
from f4bif.io.schema import List, Mapping, Path, Scalar
from f4bif.io.sections import INTERPOLATION

TAILOR = Mapping({
    "state": Scalar(str, choices=STATE_NAMES, required=True, doc="state made the free parameter, e.g. alpha"),
    "control": Scalar(str, choices=CONTROL_NAMES, required=True, doc="control made an unknown, e.g. delta_tv"),
    "min": Scalar(float, required=True, doc="lower end of the state range (display units)"),
    "max": Scalar(float, required=True, doc="upper end of the state range (display units)"),
    "start_guess": Scalar(float, doc="state value of the start trim guess (display units; default min)"),
    "travel": Scalar(float, positive=True, doc="allowed |control| (display units; default its range)"),
    "on_travel": Scalar(str, choices=("error", "warn"), default="warn"),
    "interpolation": Scalar(str, choices=INTERPOLATION, default="cubic"),
    "blend": Scalar(float, min=0.0, default=0.0, doc="C1 blend width at the schedule start (display units)"),
    "grid": Scalar(float, positive=True, doc="breakpoint spacing of the schedule (display units): exact "
                   "equilibria on a uniform grid; default: the continuation points"),
    "margin": Scalar(float, min=0.0, default=0.0, doc="extend the schedule data this far below its start "
                     "(display units), so the spline's end condition lies outside the used range"),
    "schedule_csv": Scalar(str, doc="CSV path of the schedule (default <output.dir>/<name>_schedule.csv)"),
    "prescribed": List(Mapping({
        "control": Scalar(str, choices=CONTROL_NAMES, required=True),
        "table": Path(suffixes=(".csv", ".h5", ".hdf5"), required=True,
                      doc="schedule file (as written by `f4bif tailor`) giving the control as a function of a state"),
        "interpolation": Scalar(str, choices=INTERPOLATION),
    }), default=list, doc="controls given as functions of the states instead of held fixed"),
}, default=None)


@dataclass(frozen=True)
class TailorSection:
    """`tailor`: the state made the free parameter, the control made an unknown, range and checks
    (internal units)."""

    state: str
    control: str
    min: float
    max: float
    start_guess: float
    travel: float
    on_travel: str                    # error | warn
    interpolation: str
    blend: float
    margin: float
    grid: float | None
    schedule_csv: str | None
    prescribed: tuple[dict, ...]      # {control, table, interpolation?}


def convert(value: dict, settings: dict, ctx) -> TailorSection:
    """Internal units; check the range and that the control is not also the free parameter."""
    st, ctl = value["state"], value["control"]
    if not value["min"] < value["max"]:
        raise ctx.error("tailor.max", f"must be > tailor.min ({value['min']:g})", value["max"])
    fp = settings.get("free_parameter")
    if fp and fp.get("name") == ctl:
        raise ctx.error("tailor.control", "is also the free parameter; the tailoring run keeps the "
                        "original free parameter fixed at its `controls` value", ctl)
    travel = value.get("travel")
    if travel is None:
        travel = max(abs(t) for t in CONTROL_TRAVEL[ctl])
    for j, pr in enumerate(value.get("prescribed", [])):
        if pr["control"] == ctl:
            raise ctx.error(f"tailor.prescribed[{j}].control", "is the control being solved for", ctl)
    conv = lambda name, v: float(units.from_display(name, v))  # noqa: E731
    return TailorSection(state=st, control=ctl, min=conv(st, value["min"]), max=conv(st, value["max"]),
                         start_guess=conv(st, value.get("start_guess", value["min"])),
                         travel=conv(ctl, travel), on_travel=value["on_travel"],
                         interpolation=value["interpolation"], blend=conv(st, value["blend"]),
                         margin=conv(st, value["margin"]),
                         grid=conv(st, value["grid"]) if "grid" in value else None,
                         schedule_csv=value.get("schedule_csv"),
                         prescribed=tuple(dict(pr) for pr in value.get("prescribed", [])))
