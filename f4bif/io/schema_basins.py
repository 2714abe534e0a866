"""The `basins:` case-file section: initial conditions (a grid on a slice, or Sobol points in a box), the
attractors they are judged against, the run length, the tolerances, and where the chunks run."""

from __future__ import annotations

from dataclasses import dataclass, field

from f4bif import units
from f4bif.facts import STATE_NAMES
from f4bif.io.schema import List, Mapping, Path, Scalar
from f4bif.io.sections import StateMapping

BATCH_METHODS = ("dopri5", "dop853", "rk4")
_NUM = lambda **kw: Scalar(float, **kw)  # noqa: E731
_STATE_AXES = Mapping(values=List(_NUM(), min_len=2, max_len=3), keys=STATE_NAMES)

ATTRACTOR = Mapping({
    "branch": Scalar(str, doc="equilibrium branch id or label in the result file"),
    "periodic": Scalar(str, doc="periodic branch id or label in the result file"),
    "file": Path(suffixes=(".h5", ".hdf5"), doc="result file (default: basins.results)"),
    "index": Scalar(int, doc="point (orbit) on the branch; default: where the branch crosses the case's "
                             "value of its parameter (an orbit: the nearest one)"),
    "near": StateMapping(allow_extra=False, doc="of several crossings, the one nearest these states"),
    "label": Scalar(str, doc="name in the map and the legend (default: the branch label or id)"),
}, one_of=[("branch", "periodic")])

BASINS = Mapping({
    "grid": _STATE_AXES,
    "sobol": Mapping({"n": Scalar(int, min=1, required=True), "seed": Scalar(int, min=0, default=0),
                      "box": Mapping(values=List(_NUM(), min_len=2, max_len=2), keys=STATE_NAMES,
                                     required=True)}),
    "segment": Mapping({
        "from": Scalar(str, required=True, doc="label of the attractor at s = 0"),
        "to": Scalar(str, required=True, doc="label of the attractor at s = 1"),
        "s": List(_NUM(), min_len=3, max_len=3, required=True,
                  doc="[lo, hi, points] along the line from `from` (s = 0) to `to` (s = 1)"),
        "offset": Mapping(values=List(_NUM(), min_len=3, max_len=3), keys=STATE_NAMES,
                          doc="one state shifted by [lo, hi, points] (display units) from every point of the "
                              "line: the plane through both attractors"),
    }),
    "reference": Mapping({
        "attractor": Scalar(str, doc="label of the attractor whose state fills the other states "
                                     "(default: the first)"),
        "state": StateMapping(allow_extra=False, doc="states set on top of it (display units)"),
    }),
    "results": Path(suffixes=(".h5", ".hdf5"), doc="result file the attractors come from"),
    "attractors": List(ATTRACTOR, default=list),
    "t_end": _NUM(positive=True, default=30.0, unit="s"),
    "tail": _NUM(positive=True, default=10.0, unit="s", doc="a trajectory is judged over its last `tail` s"),
    "sample_rate": _NUM(positive=True, default=10.0, unit="Hz"),
    "method": Scalar(str, choices=BATCH_METHODS, default="dopri5"),
    "rtol": _NUM(positive=True, max=0.1, default=1e-6),
    "atol": _NUM(positive=True, max=1.0, default=1e-8),
    "dt": _NUM(positive=True, default=0.01, unit="s", doc="rk4 step"),
    "range_margin": _NUM(min=0.0, max=10.0, default=0.5, unit="deg"),
    "tol": _NUM(positive=True, default=1.0, doc="distance (in units of `scale`) that counts as on an attractor"),
    "period_tol": _NUM(positive=True, default=0.1, doc="relative period mismatch allowed for a cycle"),
    "scale": Mapping({"angle": _NUM(positive=True, default=2.0, unit="deg"),
                      "rate": _NUM(positive=True, default=5.0, unit="deg/s"),
                      "V": _NUM(positive=True, default=5.0, unit="m/s")}, default={}),
    "feedback": Scalar(bool, default=True, doc="use the feedback laws and actuators of the `simulate` section"),
    "chunk": Scalar(int, min=1, default=32, doc="trajectories per chunk of work"),
    "scheduler": Scalar(str, doc="address of a running Dask scheduler (tcp://host:8786)"),
    "workers": Scalar(int, min=1, doc="local Dask worker processes (default: run in this process)"),
    "plot": Mapping({"file": Scalar(str), "title": Scalar(str)}, default={}),
}, one_of=[("grid", "sobol", "segment")], default=None)

_RATES = ("p", "q", "r")


@dataclass(frozen=True)
class AttractorRef:
    """One entry of `basins.attractors` (file resolved; `near` in internal units)."""

    kind: str                       # equilibrium | cycle
    branch: str
    file: str
    index: int | None
    near: dict[str, float]
    label: str | None


@dataclass(frozen=True)
class BasinsSection:
    """`basins`: samples, attractors and run settings in internal units."""

    mode: str                                       # grid | sobol | segment
    axes: dict[str, tuple]                          # grid: state -> (lo, hi, n); sobol: state -> (lo, hi);
                                                    # segment: "s" -> (lo, hi, n), then the offset state
    n_sobol: int
    seed: int
    reference_attractor: str | None
    reference_state: dict[str, float]
    attractors: tuple[AttractorRef, ...]
    t_end: float
    tail: float
    sample_rate: float
    batch: dict
    tol: float
    period_tol: float
    scale: dict[str, float]                         # per state name
    feedback: bool
    chunk: int
    scheduler: str | None
    workers: int | None
    plot: dict = field(default_factory=dict)
    segment: tuple[str, str] | None = None          # segment: the labels of the attractors at s = 0 and 1


def state_scale(name: str, sc: dict) -> float:
    """The distance unit of a state (internal units) from the section's angle / rate / V scales."""
    if name in _RATES:
        return float(units.from_display(name, sc["rate"]))
    if name == "V":
        return float(sc["V"])
    return float(units.from_display("alpha", sc["angle"]))


def convert(value: dict, settings: dict, ctx) -> BasinsSection:
    """The validated section as a `BasinsSection` (internal units)."""
    conv = lambda k, v: float(units.from_display(k, v))  # noqa: E731
    axes: dict[str, tuple] = {}
    if "grid" in value:
        mode, raw = "grid", value["grid"]
        if len(raw) < 1 or len(raw) > 2:
            raise ctx.error("basins.grid", f"needs one or two states (a slice), has {len(raw)}")
        for k, ax in raw.items():
            if len(ax) != 3 or ax[2] != int(ax[2]):
                raise ctx.error(f"basins.grid.{k}", "needs [lo, hi, points]", ax)
            if int(ax[2]) < 1:
                raise ctx.error(f"basins.grid.{k}", "needs at least one point", ax)
            if not ax[1] > ax[0]:
                raise ctx.error(f"basins.grid.{k}", "needs lo < hi", ax)
            axes[k] = (conv(k, ax[0]), conv(k, ax[1]), int(ax[2]))
        n_sobol, seed = 0, 0
    elif "segment" in value:
        mode, seg = "segment", value["segment"]
        lo, hi, m = seg["s"]
        if m != int(m) or int(m) < 1:
            raise ctx.error("basins.segment.s", "needs [lo, hi, points] with at least one point", seg["s"])
        if not hi > lo:
            raise ctx.error("basins.segment.s", "needs lo < hi", seg["s"])
        if seg["from"] == seg["to"]:
            raise ctx.error("basins.segment.to", "must differ from basins.segment.from", seg["to"])
        axes["s"] = (float(lo), float(hi), int(m))
        off = seg.get("offset") or {}
        if len(off) > 1:
            raise ctx.error("basins.segment.offset", f"takes one state, has {len(off)}", sorted(off))
        for k, ax in off.items():
            if ax[2] != int(ax[2]) or int(ax[2]) < 1:
                raise ctx.error(f"basins.segment.offset.{k}", "needs [lo, hi, points] with at least one point", ax)
            if not ax[1] > ax[0]:
                raise ctx.error(f"basins.segment.offset.{k}", "needs lo < hi", ax)
            axes[k] = (conv(k, ax[0]), conv(k, ax[1]), int(ax[2]))
        n_sobol, seed = 0, 0
    else:
        mode, sob = "sobol", value["sobol"]
        for k, ax in sob["box"].items():
            if not ax[1] > ax[0]:
                raise ctx.error(f"basins.sobol.box.{k}", "needs lo < hi", ax)
            axes[k] = (conv(k, ax[0]), conv(k, ax[1]))
        if not axes:
            raise ctx.error("basins.sobol.box", "needs at least one state")
        n_sobol, seed = sob["n"], sob["seed"]
    if not value["tail"] <= value["t_end"]:
        raise ctx.error("basins.tail", f"must be <= basins.t_end ({value['t_end']:g} s)", value["tail"])
    refs = []
    for i, a in enumerate(value["attractors"]):
        f = a.get("file", value.get("results"))
        if f is None:
            raise ctx.error(f"basins.attractors[{i}].file", "needs a result file (here or basins.results)")
        kind = "equilibrium" if "branch" in a else "cycle"
        refs.append(AttractorRef(kind, a.get("branch", a.get("periodic")), f, a.get("index"),
                                 {k: conv(k, v) for k, v in (a.get("near") or {}).items()}, a.get("label")))
    if value["feedback"] and "simulate" not in settings:
        feedback = False
    else:
        feedback = value["feedback"]
    batch = dict(method=value["method"], rtol=value["rtol"], atol=value["atol"], dt=value["dt"],
                 range_margin=conv("alpha", value["range_margin"]))
    ref = value.get("reference") or {}
    return BasinsSection(
        mode=mode, axes=axes, n_sobol=n_sobol, seed=seed, reference_attractor=ref.get("attractor"),
        reference_state={k: conv(k, v) for k, v in (ref.get("state") or {}).items()},
        attractors=tuple(refs), t_end=value["t_end"], tail=value["tail"], sample_rate=value["sample_rate"],
        batch=batch, tol=value["tol"], period_tol=value["period_tol"],
        scale={k: state_scale(k, value["scale"]) for k in STATE_NAMES}, feedback=feedback,
        chunk=value["chunk"], scheduler=value.get("scheduler"), workers=value.get("workers"),
        plot=dict(value.get("plot") or {}),
        segment=(value["segment"]["from"], value["segment"]["to"]) if mode == "segment" else None)
