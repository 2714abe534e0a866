"""`ContinuationOptions`: the validated, frozen settings of every continuation run (step control, bounds, detection)."""

from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass, field, fields

from .types import PointType


class Detection(str, enum.Enum):
    """How special points are treated: not at all, bracketed only, or located to `locate_tol`."""

    OFF = "off"
    ESTIMATE = "estimate"    # detected by a sign change, reported as bracketed (no location solve)
    LOCATE = "locate"        # detected, then located by a secant/bisection solve to locate_tol


_DETECTABLE = frozenset({PointType.LP, PointType.HB, PointType.BP})


def _as_point_types(values) -> frozenset:
    out = set()
    for v in values:
        try:
            out.add(PointType(v.value if isinstance(v, PointType) else str(v).upper()))
        except ValueError:
            raise ValueError(f"`detect`: unknown point type {v!r}; use any of "
                             f"{sorted(t.value for t in _DETECTABLE)}") from None
    bad = out - _DETECTABLE
    if bad:
        raise ValueError(f"`detect`: {sorted(t.value for t in bad)} cannot be detected on equilibrium "
                         f"branches; use any of {sorted(t.value for t in _DETECTABLE)}")
    return frozenset(out)


@dataclass(frozen=True)
class ContinuationOptions:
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

    def __post_init__(self) -> None:
        s = object.__setattr__
        s(self, "detect", _as_point_types(self.detect))
        try:
            s(self, "detection", Detection(self.detection.value if isinstance(self.detection, Detection)
                                           else str(self.detection).lower()))
        except ValueError:
            raise ValueError(f"`detection` ({self.detection!r}) must be one of "
                             f"{[d.value for d in Detection]}") from None
        for name in ("ds", "ds_min", "ds_max", "newton_tol", "locate_tol", "grow", "shrink", "max_turn_deg"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"`{name}` ({v!r}) must be a finite number > 0")
            s(self, name, float(v))
        for name in ("max_steps", "newton_max_iter", "easy_iter"):
            v = getattr(self, name)
            if not isinstance(v, (int,)) or isinstance(v, bool) or v < 1:
                raise ValueError(f"`{name}` ({v!r}) must be an integer >= 1")
        for name in ("p_min", "p_max"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or math.isnan(v):
                raise ValueError(f"`{name}` ({v!r}) must be a number (may be infinite)")
            s(self, name, float(v))
        for name in ("eigenvectors", "sensitivities", "check_state_bounds", "chord"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"`{name}` ({getattr(self, name)!r}) must be true or false")
        if self.ds_min > self.ds:
            raise ValueError(f"`ds_min` ({self.ds_min}) must be <= `ds` ({self.ds})")
        if self.ds > self.ds_max:
            raise ValueError(f"`ds_max` ({self.ds_max}) must be >= `ds` ({self.ds})")
        if self.p_min >= self.p_max:
            raise ValueError(f"`p_min` ({self.p_min}) must be < `p_max` ({self.p_max})")
        if self.grow < 1.0:
            raise ValueError(f"`grow` ({self.grow}) must be >= 1")
        if self.shrink >= 1.0:
            raise ValueError(f"`shrink` ({self.shrink}) must be < 1")
        if self.max_turn_deg > 180.0:
            raise ValueError(f"`max_turn_deg` ({self.max_turn_deg}) must be <= 180")

    @classmethod
    def from_dict(cls, d: dict, where: str = "continuation") -> "ContinuationOptions":
        """Build from a plain mapping, rejecting unknown keys by name (`where` prefixes messages)."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"`{where}`: unknown key(s) {unknown}; known keys are {sorted(known)}")
        try:
            return cls(**d)
        except ValueError as exc:
            raise ValueError(f"`{where}`: {exc}") from None

    def to_dict(self) -> dict:
        """Plain, serialisable mapping (enums as strings, detect as a sorted list)."""
        d = asdict(self)
        d["detect"] = sorted(t.value for t in self.detect)
        d["detection"] = self.detection.value
        return d

    def replace(self, **changes) -> "ContinuationOptions":
        """A copy with some settings changed (validated again)."""
        d = asdict(self)
        d.update(changes)
        return ContinuationOptions(**d)


def as_options(options) -> ContinuationOptions:
    """ContinuationOptions from None (defaults), an instance, or a mapping (unknown keys rejected)."""
    if options is None:
        return ContinuationOptions()
    if isinstance(options, ContinuationOptions):
        return options
    if isinstance(options, dict):
        return ContinuationOptions.from_dict(options)
    raise TypeError(f"`options` must be ContinuationOptions or a mapping, got {type(options).__name__}")
