"""The `periodic:` case-file section: which Hopf point starts the cycle family, collocation and step settings."""

from __future__ import annotations

from dataclasses import dataclass

from f4bif import units
from f4bif.facts import STATE_NAMES
from f4bif.io.schema import List, Mapping, Path, Scalar
from f4bif.io.sections import plot_suffix
from f4bif.periodic.options import PeriodicOptions

PERIODIC_TYPES = ("LPC", "PD", "NS", "BP")
DEFAULT_DETECT = ("LPC", "PD", "NS")      # BP of cycles on request (it costs a determinant per step)

PERIODIC = Mapping({
    "label": Scalar(int, min=1, doc="LAB of the HB point that starts the family, as `f4bif points` numbers "
                                    "the points of `equilibria` (or of this run's equilibrium branch)"),
    "hopf": Scalar(int, min=0, default=0, doc="older form of `label`: which HB point of the equilibrium "
                                               "branch (0: the first along the branch) starts the family"),
    "equilibria": Path(suffixes=(".h5", ".hdf5"), doc="result of `f4bif continue` holding the equilibrium "
                                                       "branch (default: continue it now)"),
    "branch": Scalar(str, doc="branch id in `equilibria` (default: the first)"),
    "ntst": Scalar(int, min=2, max=2000, default=50),
    "ncol": Scalar(int, min=2, max=7, default=4),
    "ds": Scalar(float, positive=True, default=0.01, doc="pseudo-arclength step (internal units)"),
    "ds_min": Scalar(float, positive=True, default=1e-7),
    "ds_max": Scalar(float, positive=True, default=0.2),
    "max_steps": Scalar(int, min=1, max=1_000_000, default=200),
    "direction": Scalar(int, choices=(1, -1), default=1),
    "min": Scalar(float, doc="free-parameter lower bound (display units; default free_parameter.min)"),
    "max": Scalar(float, doc="free-parameter upper bound (display units; default free_parameter.max)"),
    "period_max": Scalar(float, positive=True, doc="stop when the period exceeds this (s)"),
    "newton_tol": Scalar(float, positive=True, max=1.0, default=1e-9),
    "residual_tol": Scalar(float, positive=True, max=1.0, default=1e-8),
    "newton_max_iter": Scalar(int, min=1, max=100, default=10),
    "adapt_mesh": Scalar(int, min=0, default=3, doc="re-distribute the mesh every k steps (0: never)"),
    "detect": List(Scalar(str, choices=PERIODIC_TYPES), default=lambda: list(DEFAULT_DETECT)),
    "stop_on": List(Scalar(str, choices=PERIODIC_TYPES), default=list),
    "locate_tol": Scalar(float, positive=True, max=1.0, default=1e-7),
    "user_points": List(Scalar(float), default=list, doc="free-parameter values (display units) at which "
                                                          "orbits are located and stored (AUTO-07p's UZR)"),
    "pd_branches": Scalar(bool, default=False, doc="also continue the period-doubled family at every "
                                                   "located PD point (branches P1, P2, ...)"),
    "amplitude_plots": List(Scalar(str, choices=STATE_NAMES), default=lambda: ["alpha", "beta", "p"]),
    "portraits": List(Mapping({
        "x": Scalar(str, choices=STATE_NAMES, required=True),
        "y": Scalar(str, choices=STATE_NAMES, required=True),
        "orbits": List(Scalar(int), doc="indices of the orbits drawn (default: up to 6 spread over the branch)"),
        "file": Scalar(str, check=plot_suffix),
    })),
}, default=None)

_OPTION_KEYS = ("ntst", "ncol", "ds", "ds_min", "ds_max", "max_steps", "direction", "newton_tol",
                "residual_tol", "newton_max_iter", "adapt_mesh", "detect", "stop_on", "locate_tol")


@dataclass(frozen=True)
class PeriodicSection:
    """`periodic`: the collocation and step settings as `PeriodicOptions` (internal units), the Hopf point
    that starts the family, and the plots."""

    options: PeriodicOptions
    hopf: int                         # index of the HB point along the equilibrium branch (older form)
    equilibria: str | None            # result file holding the equilibrium branch (None: continue it now)
    branch: str | None
    amplitude_plots: tuple[str, ...]
    portraits: tuple[dict, ...]
    pd_branches: bool
    label: int | None = None          # LAB of the HB point (as `f4bif points` numbers them); wins over hopf


def convert(value: dict, settings: dict, ctx) -> PeriodicSection:
    """The validated section as a `PeriodicSection` (internal units)."""
    fp = settings.get("free_parameter")
    if not fp:
        raise ctx.error("periodic", "needs a `free_parameter` section (the parameter the cycles are continued in)")
    name = fp["name"]
    lo = value.get("min", fp["min"])
    hi = value.get("max", fp["max"])
    if not lo < hi:
        raise ctx.error("periodic.max", f"must be > periodic.min ({lo:g})", hi)
    if value["ds_min"] > value["ds"]:
        raise ctx.error("periodic.ds_min", f"must be <= periodic.ds ({value['ds']:g})", value["ds_min"])
    if value["ds_max"] < value["ds"]:
        raise ctx.error("periodic.ds_max", f"must be >= periodic.ds ({value['ds']:g})", value["ds_max"])
    missing = sorted(set(value["stop_on"]) - set(value["detect"]))
    if missing:
        raise ctx.error("periodic.stop_on", f"{missing} must also be in periodic.detect", value["stop_on"])
    if "branch" in value and "equilibria" not in value:
        raise ctx.error("periodic.branch", "needs periodic.equilibria (the result file it names a branch of)")
    opts = {k: value[k] for k in _OPTION_KEYS}
    opts["detect"] = frozenset(opts["detect"])
    opts["stop_on"] = frozenset(opts["stop_on"])
    opts["p_min"] = float(units.from_display(name, lo))
    opts["p_max"] = float(units.from_display(name, hi))
    opts["user_points"] = tuple(float(units.from_display(name, v)) for v in value["user_points"])
    if "period_max" in value:
        opts["period_max"] = value["period_max"]
    try:
        options = PeriodicOptions(**opts)
    except ValueError as err:
        raise ctx.error("periodic", str(err)) from None
    return PeriodicSection(options=options, hopf=value["hopf"], equilibria=value.get("equilibria"),
                           branch=value.get("branch"), amplitude_plots=tuple(value["amplitude_plots"]),
                           portraits=tuple(dict(p) for p in value.get("portraits", [])),
                           pd_branches=value["pd_branches"], label=value.get("label"))
