"""Feedback laws with engagement conditions, and actuator position/rate limits, composed into one control system."""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from f4bif.simulate.programs import ControlPrograms

_OPS = {">=": operator.ge, ">": operator.gt, "<=": operator.le, "<": operator.lt}
CONDITION_OPS = tuple(_OPS)


def cclip(z, lo, hi):
    """np.clip that keeps complex-step perturbations (decisions on the real part): exact Jacobians."""
    z = np.asarray(z)
    if not np.iscomplexobj(z):
        return np.clip(z, lo, hi)
    return np.where(z.real < lo, lo + 0j, np.where(z.real > hi, hi + 0j, z))


@dataclass(frozen=True)
class Condition:
    """`variable op threshold` on a state (internal units), e.g. alpha >= 35 deg.

    `margin(x)` is positive where the condition holds and crosses zero where it changes: it is the event
    function the integrator locates. With `latch` the law stays engaged once the condition has held.
    """

    variable: str
    op: str
    threshold: float
    latch: bool = True

    def __post_init__(self):
        if self.op not in _OPS:
            raise ValueError(f"condition operator {self.op!r} must be one of {sorted(_OPS)}")

    def margin(self, value):
        d = np.asarray(value, dtype=float) - self.threshold
        return d if self.op in (">=", ">") else -d

    def holds(self, value):
        return _OPS[self.op](np.asarray(value, dtype=float), self.threshold)


@dataclass(frozen=True)
class FeedbackLaw:
    """u[control] += gain * (x[variable] - reference), active while `when` holds (always if None).

    Units are internal: e.g. pitch rate q (rad/s) to delta_tv (rad) has a gain in s.
    """

    control: str
    variable: str
    gain: float
    reference: float = 0.0
    when: Condition | None = None


@dataclass(frozen=True)
class Actuator:
    """Position limits [lo, hi] on a control and, optionally, a rate-limited first-order actuator.

    Without `rate` and `tau` the limit is algebraic: the applied control is the command clipped to
    [lo, hi]. With `tau` (s) and/or `rate` (per s) the control is an actuator state d with
    d' = clip((clip(cmd, lo, hi) - d) / tau, -rate, rate); `tau` defaults to 0.05 s when only a rate is
    given. The actuator state starts at the clipped command at the initial time.
    """

    control: str
    lo: float = -math.inf
    hi: float = math.inf
    rate: float = math.inf
    tau: float | None = None

    def __post_init__(self):
        if not self.lo < self.hi:
            raise ValueError(f"actuator {self.control}: lo ({self.lo}) must be < hi ({self.hi})")
        if not self.rate > 0:
            raise ValueError(f"actuator {self.control}: rate ({self.rate}) must be > 0")
        if self.tau is not None and not self.tau > 0:
            raise ValueError(f"actuator {self.control}: tau ({self.tau}) must be > 0")

    @property
    def dynamic(self) -> bool:
        return self.tau is not None or math.isfinite(self.rate)

    @property
    def time_constant(self) -> float:
        return self.tau if self.tau is not None else 0.05


def feedback_from_data(laws: Sequence[Mapping]) -> tuple[FeedbackLaw, ...]:
    """Feedback laws from plain data: ``{"control", "variable", "gain", "reference", "when"}`` each, `when`
    None or ``{"variable", "op", "threshold", "latch"}`` (internal units), e.g. a case's `simulate.feedback`."""
    return tuple(FeedbackLaw(**{**d, "when": None if d.get("when") is None else Condition(**d["when"])})
                 for d in laws)


def actuators_from_data(items: Sequence[Mapping]) -> tuple[Actuator, ...]:
    """Actuators from plain data: ``{"control", "lo", "hi", "rate", "tau"}`` each (internal units)."""
    return tuple(Actuator(**d) for d in items)


@dataclass
class ControlSystem:
    """Programs, then schedules (`apply(x, u) -> u`), then feedback, then limits: the applied controls.

    Vectorised: `x` may be (n,) or (N, n) with `engaged` (n_laws,) or (N, n_laws) booleans, and actuator
    states `xa` (n_act,) or (N, n_act).
    """

    programs: ControlPrograms
    state_names: tuple[str, ...]
    schedules: Sequence[Any] = ()
    feedback: Sequence[FeedbackLaw] = ()
    actuators: Sequence[Actuator] = ()
    _ix: dict = field(init=False, repr=False)

    def __post_init__(self):
        self.state_names = tuple(self.state_names)
        self.schedules = tuple(self.schedules)
        self.feedback = tuple(self.feedback)
        self.actuators = tuple(self.actuators)
        names = self.programs.names
        for i, law in enumerate(self.feedback):
            if law.control not in names:
                raise KeyError(f"feedback[{i}].control {law.control!r} is not a control; have {list(names)}")
            for v in (law.variable, law.when.variable if law.when else law.variable):
                if v not in self.state_names:
                    raise KeyError(f"feedback[{i}]: {v!r} is not a state; have {list(self.state_names)}")
        seen = set()
        for a in self.actuators:
            if a.control not in names:
                raise KeyError(f"actuator control {a.control!r} is not a control; have {list(names)}")
            if a.control in seen:
                raise ValueError(f"two actuators for control {a.control!r}")
            seen.add(a.control)
        self._ix = {k: i for i, k in enumerate(self.state_names)}
        self._cu = {k: i for i, k in enumerate(names)}
        self.dynamic_actuators = tuple(a for a in self.actuators if a.dynamic)
        self.static_actuators = tuple(a for a in self.actuators if not a.dynamic)

    # -- sizes and names ------------------------------------------------------------------------
    @property
    def n_act(self) -> int:
        return len(self.dynamic_actuators)

    @property
    def actuator_names(self) -> tuple[str, ...]:
        return tuple(f"actuator_{a.control}" for a in self.dynamic_actuators)

    def breakpoints(self) -> tuple[float, ...]:
        return self.programs.breakpoints()

    # -- the chain --------------------------------------------------------------------------------
    def initial_engaged(self, x) -> np.ndarray:
        """Engagement flags at the initial state: laws without a condition are always engaged."""
        x = np.asarray(x).real
        flags = [np.ones(x.shape[:-1], bool) if law.when is None
                 else law.when.holds(x[..., self._ix[law.when.variable]]) for law in self.feedback]
        return np.stack(flags, axis=-1) if flags else np.zeros(x.shape[:-1] + (0,), bool)

    def update_engaged(self, x, engaged) -> np.ndarray:
        """Flags after a step: latched laws stay on; unlatched ones follow their condition."""
        x = np.asarray(x).real
        out = np.array(engaged, dtype=bool, copy=True)
        for j, law in enumerate(self.feedback):
            if law.when is None:
                continue
            now = law.when.holds(x[..., self._ix[law.when.variable]])
            out[..., j] = (out[..., j] | now) if law.when.latch else now
        return out

    def command(self, t, x, engaged) -> np.ndarray:
        """Commanded controls (before limits): programs, schedules, feedback; `t` scalar or one per row."""
        x = np.asarray(x)
        dt = np.result_type(x.dtype, float)
        tt = np.asarray(t, dtype=float)
        if tt.ndim == 0:
            u = self.programs(float(tt)).astype(dt)
            if x.ndim == 2:
                u = np.tile(u, (x.shape[0], 1))
        else:                      # one time per row (batch runs with their own steps)
            u = self.programs.sample(tt).astype(dt)
        for s in self.schedules:
            u = np.asarray(s.apply(x, u))
        if self.feedback:
            u = np.array(u, dtype=np.result_type(u.dtype, dt), copy=True)
            eng = np.asarray(engaged, dtype=bool)
            for j, law in enumerate(self.feedback):
                dv = law.gain * (x[..., self._ix[law.variable]] - law.reference)
                u[..., self._cu[law.control]] += np.where(eng[..., j], dv, 0.0)
        return u

    def applied(self, t, x, xa, engaged, u_cmd=None) -> np.ndarray:
        """Controls that reach the model: position-limited commands, actuator states where dynamic."""
        xa = np.asarray(xa)
        u = self.command(t, x, engaged) if u_cmd is None else np.asarray(u_cmd)
        u = np.array(u, dtype=np.result_type(u.dtype, xa.dtype), copy=True)
        for a in self.static_actuators:
            k = self._cu[a.control]
            u[..., k] = cclip(u[..., k], a.lo, a.hi)
        for j, a in enumerate(self.dynamic_actuators):
            u[..., self._cu[a.control]] = xa[..., j]
        return u

    def actuator_rhs(self, t, x, xa, engaged, u_cmd=None) -> np.ndarray:
        """d(xa)/dt for the dynamic actuators."""
        if not self.dynamic_actuators:
            return np.zeros(np.shape(xa))
        u_cmd = self.command(t, x, engaged) if u_cmd is None else u_cmd
        xa = np.asarray(xa)
        out = np.empty(xa.shape, dtype=np.result_type(xa.dtype, np.asarray(u_cmd).dtype))
        for j, a in enumerate(self.dynamic_actuators):
            c = cclip(u_cmd[..., self._cu[a.control]], a.lo, a.hi)
            out[..., j] = cclip((c - xa[..., j]) / a.time_constant, -a.rate, a.rate)
        return out

    def initial_actuators(self, t0, x0, engaged) -> np.ndarray:
        u = self.command(t0, x0, engaged)
        vals = [np.clip(np.real(u[..., self._cu[a.control]]), a.lo, a.hi) for a in self.dynamic_actuators]
        x0 = np.asarray(x0)
        return np.stack(vals, axis=-1) if vals else np.zeros(x0.shape[:-1] + (0,))
