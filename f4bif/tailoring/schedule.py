"""`Schedule`: a control as a function of one state (δk = S(xi)), with a travel check and `apply(x, u)`.

The one implementation of how a schedule acts on a state and control vector: the scheduled system,
the tailoring run and the plots evaluate schedules through it. Files: `f4bif.io.schedule_files`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from f4bif import units
from f4bif.model.interp import make_interpolant
# Default layouts: the aircraft's state names (8th order; lower orders keep alpha, beta, p, q, r at the
# same positions) and control names. `bind` re-targets a schedule at another layout.
from f4bif.facts import CONTROL_NAMES, STATE_NAMES as STATE_NAMES_8

KINDS = ("cubic", "linear", "pchip", "akima")
BEYOND = ("hold", "error")


class ScheduleTravelError(ValueError):
    """A schedule asks for more control travel than the actuator has."""


def _smoothstep(t):
    return t * t * (3.0 - 2.0 * t)


@dataclass
class Schedule:
    """δk = S(xi) for xi ≥ `start`; below `start` the original control value is kept (original system).

    `breakpoints` (values of the state) and `values` (of the control) are in internal units. Between
    breakpoints the interpolant of `kind` is used (`f4bif.model.interp.make_interpolant`, complex-step
    safe, so the scheduled system's Jacobian contains dS/dxi exactly). Above the last breakpoint the last
    value is held (`beyond='hold'`) or an error is raised (`beyond='error'`). `blend` > 0 (internal units
    of the state) replaces the corner at `start` by a C1 blend over [start, start + blend].
    """

    control: str
    state: str
    breakpoints: np.ndarray
    values: np.ndarray
    kind: str = "cubic"
    start: float | None = None
    beyond: str = "hold"
    blend: float = 0.0
    state_names: tuple[str, ...] = STATE_NAMES_8
    control_names: tuple[str, ...] = CONTROL_NAMES
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.breakpoints = np.asarray(self.breakpoints, dtype=float).ravel()
        self.values = np.asarray(self.values, dtype=float).ravel()
        if self.breakpoints.size != self.values.size:
            raise ValueError(f"schedule {self.control}({self.state}): {self.breakpoints.size} breakpoints "
                             f"but {self.values.size} values")
        if self.breakpoints.size < 2:
            raise ValueError(f"schedule {self.control}({self.state}): needs at least 2 breakpoints")
        d = np.diff(self.breakpoints)
        if np.any(d <= 0):
            j = int(np.argmax(d <= 0))
            raise ValueError(
                f"schedule {self.control}({self.state}): breakpoints must increase "
                f"({units.to_display(self.state, self.breakpoints[j]):.6g} is followed by "
                f"{units.to_display(self.state, self.breakpoints[j + 1]):.6g} "
                f"{units.display_unit(self.state)})")
        if not np.all(np.isfinite(self.values)):
            raise ValueError(f"schedule {self.control}({self.state}): values must be finite")
        if self.kind not in KINDS:
            raise ValueError(f"schedule kind {self.kind!r} unknown; use one of {KINDS}")
        if self.beyond not in BEYOND:
            raise ValueError(f"schedule beyond {self.beyond!r} unknown; use one of {BEYOND}")
        if self.start is None:
            self.start = float(self.breakpoints[0])
        self.start = float(self.start)
        if not self.breakpoints[0] <= self.start < self.breakpoints[-1]:
            raise ValueError(f"schedule start {units.to_display(self.state, self.start):.6g} lies outside "
                             f"the breakpoints [{units.to_display(self.state, self.breakpoints[0]):.6g}, "
                             f"{units.to_display(self.state, self.breakpoints[-1]):.6g}]")
        if self.blend < 0 or self.start + self.blend > self.breakpoints[-1]:
            raise ValueError(f"schedule blend {self.blend!r} must be >= 0 and end inside the breakpoints")
        self.state_names = tuple(self.state_names)
        self.control_names = tuple(self.control_names)
        if self.state not in self.state_names:
            raise ValueError(f"schedule state {self.state!r} is not in the state layout {self.state_names}")
        if self.control not in self.control_names:
            raise ValueError(f"schedule control {self.control!r} is not in the control layout "
                             f"{self.control_names}")
        self._i = self.state_names.index(self.state)
        self._k = self.control_names.index(self.control)
        self._interp = make_interpolant(self.breakpoints, self.values, self.kind, name=self.state)

    # ------------------------------------------------------------------ evaluation
    @property
    def end(self) -> float:
        return float(self.breakpoints[-1])

    @property
    def state_index(self) -> int:
        """Position of the scheduling state in `state_names`."""
        return self._i

    @property
    def control_index(self) -> int:
        """Position of the scheduled control in `control_names`."""
        return self._k

    def bind(self, state_names: Sequence[str], control_names: Sequence[str]) -> "Schedule":
        """The same schedule addressed to another state/control layout (e.g. an `ODESystem`'s names)."""
        return replace(self, state_names=tuple(state_names), control_names=tuple(control_names),
                       breakpoints=self.breakpoints.copy(), values=self.values.copy(), meta=dict(self.meta))

    def value(self, xi):
        """S(xi) on [start, end] (held beyond the end); complex-safe for scalar xi."""
        xr = float(np.real(xi))
        if xr > self.end:
            if self.beyond == "error":
                raise ValueError(f"{self.state} = {units.to_display(self.state, xr):.6g} "
                                 f"{units.display_unit(self.state)} is beyond the end of the "
                                 f"{self.control} schedule ({units.to_display(self.state, self.end):.6g})")
            return self.values[-1] + 0.0 * xi
        if xr < self.breakpoints[0]:
            raise ValueError(f"{self.state} = {units.to_display(self.state, xr):.6g} is below the first "
                             f"breakpoint of the {self.control} schedule")
        return self._interp(xi)

    def control_value(self, xi, u_k):
        """The control the scheduled system uses at state value xi when the unscheduled one is u_k."""
        xr = float(np.real(xi))
        if xr < self.start:
            return u_k
        s = self.value(xi)
        if self.blend > 0 and xr < self.start + self.blend:
            w = _smoothstep((xi - self.start) / self.blend)
            return u_k + w * (s - u_k)
        return s

    def apply(self, x, u):
        """u with the scheduled control replaced by S(x_i) where x_i ≥ start (a new array; complex-safe).

        `x` (n,) or (N, n) and `u` (m,) or (N, m) in internal units, laid out as `state_names` and
        `control_names`.
        """
        x = np.asarray(x)
        u = np.asarray(u)
        out = np.array(u, dtype=np.result_type(x, u, float), copy=True)
        if x.ndim == 1:
            out[self._k] = self.control_value(x[self._i], u[self._k])
            return out
        us = np.array(np.broadcast_to(out, x.shape[:-1] + (out.shape[-1],)), copy=True)
        if not (np.iscomplexobj(x) or np.iscomplexobj(u)):
            us[..., self._k] = self._control_values(x[..., self._i], us[..., self._k])
            return us
        xs, uf = x.reshape(-1, x.shape[-1]), us.reshape(-1, us.shape[-1])
        for j in range(xs.shape[0]):
            uf[j, self._k] = self.control_value(xs[j, self._i], uf[j, self._k])
        return uf.reshape(us.shape)

    def _control_values(self, xi: np.ndarray, uk: np.ndarray) -> np.ndarray:
        """`control_value` for real arrays at once (the same rule, vectorised)."""
        if self.beyond == "error" and np.any(xi > self.end):
            self.value(float(np.max(xi)))                      # raises with the message
        inside = (xi >= self.start) & (xi <= self.end)
        val = np.where(xi > self.end, self.values[-1], uk)
        if np.any(inside):
            val = np.array(val, dtype=float)
            val[inside] = np.real(self._interp(xi[inside]))
        if self.blend > 0:
            t = np.clip((xi - self.start) / self.blend, 0.0, 1.0)
            val = np.where(xi >= self.start, uk + _smoothstep(t) * (val - uk), val)
        return np.where(xi < self.start, uk, val)

    def control_at(self, x, u_k):
        """`control_value` at the state vector `x` (laid out as `state_names`)."""
        return self.control_value(x[self._i], u_k)

    def derivative(self, xi, u_k=0.0) -> float:
        """d(control)/d(xi) of `control_value` (exact, complex step)."""
        h = 1e-30
        return float(np.imag(self.control_value(complex(float(xi), h), u_k)) / h)

    def derivative_control(self, xi, u_k) -> float:
        """d(control)/d(u_k) of `control_value` at real xi (exact, complex step): 1 below the start,
        1 - w over the blend, 0 where the schedule alone sets the control."""
        h = 1e-30
        return float(np.imag(self.control_value(xi, complex(u_k, h))) / h)

    def stationary_points(self, n_check: int = 2001, tol: float = 1e-12) -> list[float]:
        """State values in (start, end) where dS/dx = 0 (located by bisection on the exact derivative).

        Where the schedule from a swap is stationary, the original system with the control frozen has
        a zero eigenvalue: det f_x = -S'(x_i) det h_y along the swapped curve.
        """
        grid = np.linspace(self.start, self.end, n_check)
        d = np.array([self.derivative(g) for g in grid])
        out = []
        for k in np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]:
            a, b = grid[k], grid[k + 1]
            da = d[k]
            while b - a > tol * (1 + abs(a)):
                m = 0.5 * (a + b)
                dm = self.derivative(m)
                if np.sign(dm) == np.sign(da):
                    a, da = m, dm
                else:
                    b = m
            out.append(float(0.5 * (a + b)))
        return out

    # ------------------------------------------------------------------ checks
    def check_travel(self, limit: float, action: str = "error", n_check: int = 2001) -> list[float]:
        """Check |S| ≤ limit (internal units) on a fine grid over [start, end].

        Returns the state values (internal units) where the limit is exceeded; `action='error'` raises
        `ScheduleTravelError` and `'warn'` emits a warning naming the first and last such state value.
        """
        if action not in ("error", "warn"):
            raise ValueError(f"check_travel action {action!r}: use 'error' or 'warn'")
        grid = np.union1d(np.linspace(self.start, self.end, n_check),
                          self.breakpoints[self.breakpoints >= self.start])
        vals = np.array([float(np.real(self.value(g))) for g in grid])
        bad = grid[np.abs(vals) > limit]
        if bad.size:
            j = int(np.argmax(np.abs(vals)))
            su, cu = units.display_unit(self.state), units.display_unit(self.control)
            msg = (f"schedule {self.control}({self.state}) exceeds its travel ±"
                   f"{units.to_display(self.control, limit):.4g} {cu} for {self.state} from "
                   f"{units.to_display(self.state, bad[0]):.4g} to {units.to_display(self.state, bad[-1]):.4g} "
                   f"{su} (largest |{self.control}| = {units.to_display(self.control, abs(vals[j])):.4g} {cu} "
                   f"at {self.state} = {units.to_display(self.state, grid[j]):.4g} {su})")
            if action == "error":
                raise ScheduleTravelError(msg)
            warnings.warn(msg, stacklevel=2)
        return [float(b) for b in bad]
