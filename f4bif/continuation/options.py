"""`ContinuationOptions`: the validated, frozen settings of every continuation run (step control, bounds, detection)."""

from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass, field

from .options_base import (OptionsMixin, as_point_types, check_integers, check_step_factors, check_steps,
                           set_numbers, set_positive_floats)
from f4bif.results import PointType


class Detection(str, enum.Enum):
    """How special points are treated: not at all, bracketed only, or located to `locate_tol`."""

    OFF = "off"
    ESTIMATE = "estimate"    # detected by a sign change, reported as bracketed (no location solve)
    LOCATE = "locate"        # detected, then located by a secant/bisection solve to locate_tol


_DETECTABLE = frozenset({PointType.LP, PointType.HB, PointType.BP})


def _as_point_types(values) -> frozenset:
    return as_point_types(values, _DETECTABLE, "equilibrium")


@dataclass(frozen=True)
class ContinuationOptions(OptionsMixin):
    """Settings of a pseudo-arclength continuation run (internal units: radians, SI).

    ds, ds_min, ds_max: initial, smallest and largest arclength step (ds > 0; direction is set elsewhere).
    max_steps: accepted steps per direction. p_min, p_max: range of the free parameter.
    newton_tol: corrector tolerance on the residual max-norm and on the Newton step max-norm.
    newton_max_iter: corrector iterations before a step is rejected and halved.
    detect: point types to look for (LP, HB, BP); detection: OFF / ESTIMATE / LOCATE.
    eigenvectors, sensitivities: store per-point eigenvectors and d lambda / d par in the Branch.
    locate_tol: arclength width to which special points are located.
    check_state_bounds: stop a branch when it leaves `ODESystem.state_bounds`.
    grow, shrink: step factors after an easy step (<= `easy_iter` Newton iterations) and after a failure.
    max_turn_deg: a step whose tangent turns more than this is rejected and halved (guards branch jumping).
    chord: the corrector starts with the previous point's Jacobian (chord iterations), switching to full
        Newton when they contract slowly; an easy step is then <= 2 * easy_iter iterations.
    check_jacobian: before a run, compare the system's exact Jacobian with central differences at the
        start point (`ODESystem.check_jacobians`); a mismatch raises ValueError.
    user_points: values at which the run labels a point UZ (AUTO-07p's UZR), located exactly and added to
        the branch: a number (the free parameter; the first one of a two-parameter run) or a pair
        (parameter name, value). stop_at_user_points: the run ends at the first one it reaches.
    user_functions: mapping name -> g(x, par) -> float; a UZ point is located where g changes sign.
    exact_ends: two-parameter runs end exactly on the second parameter's bound (`p2_range`) and on the
        system's state bounds, as they do on p_min/p_max (False: at the last point inside the range, with
        no state bounds: the behaviour of earlier versions).
    par_scale: the step's scale of a parameter (its unit in the arclength norm: a step ds changes it by at
        most ds * scale): a number (the free parameter; the first of a two-parameter run) or a mapping
        parameter name -> scale. 1: the parameter as it is.
    """

    ds: float = 0.01
    ds_min: float = 1e-6
    ds_max: float = 0.1
    max_steps: int = 500
    p_min: float = -math.inf
    p_max: float = math.inf
    newton_tol: float = 1e-10
    newton_max_iter: int = 8
    detect: frozenset = field(default_factory=lambda: frozenset({PointType.LP, PointType.HB, PointType.BP}))
    eigenvectors: bool = False
    sensitivities: bool = False
    locate_tol: float = 1e-9
    detection: Detection = Detection.LOCATE
    check_state_bounds: bool = True
    grow: float = 1.5
    shrink: float = 0.5
    easy_iter: int = 3
    max_turn_deg: float = 45.0
    chord: bool = True
    check_jacobian: bool = True
    user_points: tuple = ()
    stop_at_user_points: bool = False
    user_functions: dict = field(default_factory=dict)
    par_scale: float | dict = 1.0
    exact_ends: bool = False

    _where = "continuation"    # key-path prefix of from_dict's messages

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "detect", _as_point_types(self.detect))
        try:
            s(self, "detection", Detection(self.detection.value if isinstance(self.detection, Detection)
                                           else str(self.detection).lower()))
        except ValueError:
            raise ValueError(f"`detection` ({self.detection!r}) must be one of "
                             f"{[d.value for d in Detection]}") from None
        set_positive_floats(self, ("ds", "ds_min", "ds_max", "newton_tol", "locate_tol", "grow", "shrink",
                                   "max_turn_deg"))
        check_integers(self, (("max_steps", 1), ("newton_max_iter", 1), ("easy_iter", 1)))
        set_numbers(self, ("p_min", "p_max"))
        s(self, "user_points", _as_user_points(self.user_points))
        uf = self.user_functions
        if not isinstance(uf, dict) or not all(isinstance(k, str) and callable(v) for k, v in uf.items()):
            raise ValueError("`user_functions` must map names to functions g(x, par) -> float")
        s(self, "par_scale", _as_par_scale(self.par_scale))
        for name in ("eigenvectors", "sensitivities", "check_state_bounds", "chord", "check_jacobian",
                     "stop_at_user_points", "exact_ends"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"`{name}` ({getattr(self, name)!r}) must be true or false")
        check_steps(self)
        check_step_factors(self, ("grow", "shrink", "max_turn_deg"))

    def to_dict(self) -> dict:
        """Plain, serialisable mapping (enums as strings, detect as a sorted list)."""
        d = asdict(self)
        d["user_functions"] = sorted(self.user_functions) if self.user_functions else {}   # names only
        d["user_points"] = [list(u) if isinstance(u, tuple) else u for u in self.user_points]
        d["detect"] = sorted(t.value for t in self.detect)
        d["detection"] = self.detection.value
        return d


def _as_user_points(values) -> tuple:
    """A tuple of numbers and (name, number) pairs; ValueError otherwise."""
    if isinstance(values, (int, float)) and not isinstance(values, bool):
        values = (values,)
    out = []
    try:
        for v in values:
            if isinstance(v, (list, tuple)):
                name, value = v
                if not isinstance(name, str):
                    raise TypeError
                out.append((name, float(value)))
            else:
                if isinstance(v, bool):
                    raise TypeError
                out.append(float(v))
    except (TypeError, ValueError):
        raise ValueError(f"`user_points` ({values!r}) must be numbers or (parameter name, number) pairs") from None
    if not all(math.isfinite(u[1] if isinstance(u, tuple) else u) for u in out):
        raise ValueError(f"`user_points` ({values!r}) must be finite")
    return tuple(out)


def _as_par_scale(v):
    """A finite number > 0, or a mapping name -> such a number."""
    def ok(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0
    if isinstance(v, dict):
        if not all(isinstance(k, str) and ok(x) for k, x in v.items()):
            raise ValueError(f"`par_scale` ({v!r}) must map parameter names to finite numbers > 0")
        return {k: float(x) for k, x in v.items()}
    if not ok(v):
        raise ValueError(f"`par_scale` ({v!r}) must be a finite number > 0 or a mapping name -> number")
    return float(v)


def par_scale_of(o: ContinuationOptions, name: str, first: bool) -> float:
    """The step scale of parameter `name` (`first`: the free parameter, or the first of two)."""
    ps = o.par_scale
    if isinstance(ps, dict):
        return float(ps.get(name, 1.0))
    return float(ps) if first else 1.0


def user_point_values(o: ContinuationOptions, name: str, first: bool) -> list[float]:
    """The user points of parameter `name` (`first`: plain numbers count for it)."""
    return [u[1] if isinstance(u, tuple) else u for u in o.user_points
            if (isinstance(u, tuple) and u[0] == name) or (not isinstance(u, tuple) and first)]


def as_options(options) -> ContinuationOptions:
    """ContinuationOptions from None (defaults), an instance, or a mapping (unknown keys rejected)."""
    if options is None:
        return ContinuationOptions()
    if isinstance(options, ContinuationOptions):
        return options
    if isinstance(options, dict):
        return ContinuationOptions.from_dict(options)
    raise TypeError(f"`options` must be ContinuationOptions or a mapping, got {type(options).__name__}")
