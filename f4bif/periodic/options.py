"""`PeriodicOptions`: the validated, frozen settings of a periodic-orbit continuation run."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from f4bif.continuation.options_base import (OptionsMixin, as_point_types, check_integers, check_step_factors,
                                             check_steps, set_numbers, set_positive_floats)
from f4bif.results import PointType

_DETECTABLE = frozenset({PointType.LPC, PointType.PD, PointType.NS, PointType.BP})
_DEFAULT_DETECT = frozenset({PointType.LPC, PointType.PD, PointType.NS})   # BP only when asked for


def _as_point_types(values) -> frozenset:
    return as_point_types(values, _DETECTABLE, "periodic")


@dataclass(frozen=True)
class PeriodicOptions(OptionsMixin):
    """Settings of a periodic-orbit continuation (internal units: radians, SI, seconds).

    ntst, ncol: mesh intervals and Gauss collocation points per interval (AUTO-07p's NTST, NCOL).
    ds, ds_min, ds_max: initial, smallest and largest pseudo-arclength step (in the norm
    sqrt(int_0^1 |u|^2 dt + T^2 + p^2)). max_steps: accepted steps. direction: +1 or -1 (sign of the
    first step in the free parameter for an explicit orbit; sign of the amplitude from a Hopf point).
    p_min, p_max: range of the free parameter; period_max: stop when the period exceeds it.
    newton_tol: corrector tolerance on the max-norm of the Newton step; residual_tol: on the residual.
    newton_max_iter: Newton iterations before a step is rejected and shrunk (the chord iterations on the last
        orbit's factors that may come first are not counted: at most 12, see docs/api.md).
    adapt_mesh: re-distribute the mesh every k accepted steps (0: never).
    detect: special points to look for (LPC, PD, NS by default; BP, a branch point of cycles where the
    extended Jacobian of the collocation system is singular, only when named); locate_tol: arclength width to which they are
    located; locate_max_iter: secant/bisection iterations.
    stop_on: special-point types after whose first location the branch ends (e.g. {NS}: Hopf to torus).
    user_points: values of the free parameter at which an orbit is located and inserted into the branch
    (AUTO-07p's UZR); their indices are listed in the branch's options['user_point_indices'].
    grow, shrink, easy_iter: step factors after an easy step (<= easy_iter iterations) and a failure.
    max_turn_deg: a step whose tangent turns more than this is rejected and shrunk (guards branch jumping).
    weights: (period, parameter) weights of the period and the free parameter in the arclength norm
        (AUTO-07p's THL): sqrt(int_0^1 |u|^2 dt + (w_T T)^2 + (w_p p)^2); (1, 1): as they are.
    period_growth: warn (`LongPeriodWarning`) when the period has grown on every one of the last 5 steps
        to more than this factor times the first orbit's (a family heading for a homoclinic orbit); the
        stop reason at period_max then says so.
    check_jacobian: before the run, compare the system's exact Jacobian with central differences at the
        start state (`ODESystem.check_jacobians`); a mismatch raises ValueError.
    """

    ntst: int = 50
    ncol: int = 4
    ds: float = 0.01
    ds_min: float = 1e-7
    ds_max: float = 0.5
    max_steps: int = 200
    direction: int = 1
    p_min: float = -math.inf
    p_max: float = math.inf
    period_max: float = math.inf
    newton_tol: float = 1e-9
    residual_tol: float = 1e-8
    newton_max_iter: int = 10
    adapt_mesh: int = 3
    detect: frozenset = field(default_factory=lambda: _DEFAULT_DETECT)
    locate_tol: float = 1e-7
    locate_max_iter: int = 40
    stop_on: frozenset = frozenset()
    user_points: tuple = ()
    grow: float = 1.5
    shrink: float = 0.5
    easy_iter: int = 3
    max_turn_deg: float = 45.0
    weights: tuple = (1.0, 1.0)
    period_growth: float = 5.0
    check_jacobian: bool = True

    _where = "periodic"    # key-path prefix of from_dict's messages

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "detect", _as_point_types(self.detect))
        s(self, "stop_on", _as_point_types(self.stop_on))
        try:
            ups = tuple(float(v) for v in self.user_points)
        except (TypeError, ValueError):
            raise ValueError(f"`user_points` ({self.user_points!r}) must be a list of numbers") from None
        if not all(math.isfinite(v) for v in ups):
            raise ValueError(f"`user_points` ({list(ups)}) must be finite")
        s(self, "user_points", ups)
        try:
            w = tuple(float(v) for v in self.weights)
        except (TypeError, ValueError):
            w = ()
        if len(w) != 2 or not all(math.isfinite(v) and v > 0 for v in w):
            raise ValueError(f"`weights` ({self.weights!r}) must be two finite numbers > 0 (period, parameter)")
        s(self, "weights", w)
        if not isinstance(self.check_jacobian, bool):
            raise ValueError(f"`check_jacobian` ({self.check_jacobian!r}) must be true or false")
        if not self.stop_on <= self.detect:
            raise ValueError(f"`stop_on` ({sorted(t.value for t in self.stop_on)}) must be among `detect` "
                             f"({sorted(t.value for t in self.detect)})")
        set_positive_floats(self, ("ds", "ds_min", "ds_max", "newton_tol", "residual_tol", "locate_tol", "grow",
                                   "shrink", "max_turn_deg", "period_growth"))
        check_integers(self, (("ntst", 2), ("ncol", 2), ("max_steps", 1), ("newton_max_iter", 1),
                              ("adapt_mesh", 0), ("locate_max_iter", 1), ("easy_iter", 1)))
        if self.ncol > 7:
            raise ValueError(f"`ncol` ({self.ncol}) must be <= 7 (as in AUTO-07p)")
        if self.direction not in (1, -1):
            raise ValueError(f"`direction` ({self.direction!r}) must be +1 or -1")
        set_numbers(self, ("p_min", "p_max", "period_max"))
        if self.period_max <= 0:
            raise ValueError(f"`period_max` ({self.period_max}) must be > 0")
        check_steps(self)
        check_step_factors(self, ("max_turn_deg", "grow", "shrink"))

    def to_dict(self) -> dict:
        """Plain, serialisable mapping (detect as a sorted list of labels)."""
        d = asdict(self)
        d["detect"] = sorted(t.value for t in self.detect)
        d["stop_on"] = sorted(t.value for t in self.stop_on)
        d["user_points"] = list(self.user_points)
        d["weights"] = list(self.weights)
        return d
