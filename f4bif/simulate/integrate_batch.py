"""Many initial conditions at once: fixed-step RK4 or per-trajectory adaptive Dormand-Prince (5(4) or 8(5,3))
over batched f(x, u)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from f4bif.model.interp import make_interpolant
from f4bif.model.tableaus import (D8_A, D8_B, D8_BETA, D8_C, D8_E3, D8_E5, D8_GROW, D8_SAFE, D8_SHRINK, DP_A,
                                 DP_B, DP_C, DP_E)
from f4bif.simulate.feedback import Actuator, ControlSystem, FeedbackLaw
from f4bif.simulate.integrate import bound_arrays, compiled_loop, model_bounds, span_and_programs

BATCH_METHODS = ("rk4", "dopri5", "dop853")
# the largest step of each adaptive method when BatchOptions.h_max is None (s)
H_MAX_DEFAULT = {"dopri5": 0.1, "dop853": 1.0}

@dataclass(frozen=True)
class BatchOptions:
    """`dopri5` (default): each trajectory has its own step, controlled by rtol/atol. `dop853`: the same with
    the 8th-order pair (DOP853's error norm and step-size control): about half the evaluations of f at rtol
    1e-6 on the F-4. `rk4`: fixed step `dt` (s). `h_max` (s): the largest step; None: `H_MAX_DEFAULT`.

    `sample_rate` (Hz) stores states on a grid (memory N x n x samples); None keeps only the final states.
    A trajectory stops (and is frozen) once a state comes within `range_margin` of its table limit.
    """

    method: str = "dopri5"
    dt: float = 0.01
    rtol: float = 1e-6
    atol: float = 1e-8
    h0: float = 0.01
    h_max: float | None = None
    sample_rate: float | None = None
    range_margin: float = 0.5 * math.pi / 180.0
    max_steps: int = 1_000_000

    def __post_init__(self):
        if self.method not in BATCH_METHODS:
            raise ValueError(f"batch method {self.method!r} must be one of {list(BATCH_METHODS)}")
        for k in ("dt", "rtol", "atol", "h0", "h_max"):
            if k == "h_max" and self.h_max is None:
                continue
            if not getattr(self, k) > 0:
                raise ValueError(f"{k} ({getattr(self, k)}) must be > 0")
        if self.sample_rate is not None and not self.sample_rate > 0:
            raise ValueError(f"sample_rate ({self.sample_rate}) must be > 0 Hz")

    @property
    def step_max(self) -> float:
        """h_max, or the method's default."""
        return H_MAX_DEFAULT.get(self.method, math.inf) if self.h_max is None else self.h_max


@dataclass
class BatchResult:
    """Final states of every trajectory (and samples if asked for), internal units.

    `status[i]`: 0 reached the end time, 1 stopped at the table range (`stop_variable[i]` names the state).
    """

    x_final: np.ndarray                 # (N, n)
    t_final: np.ndarray                 # (N,)
    status: np.ndarray                  # (N,) int
    stop_variable: np.ndarray           # (N,) object ('' when none)
    state_names: tuple[str, ...]
    t: np.ndarray | None = None         # (M,) sample times
    x: np.ndarray | None = None         # (M, N, n) samples (frozen after a stop)
    actuators_final: np.ndarray | None = None
    engaged_final: np.ndarray | None = None
    n_steps: int = 0
    n_rhs: int = 0                      # batched evaluations of f
    n_clamped: int = 0                  # stage evaluations that needed a state clamped into the tables
    wall_s: float = 0.0
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.x_final.shape[0])

    @property
    def trajectories_per_s(self) -> float:
        return self.n / self.wall_s if self.wall_s > 0 else math.inf


class VectorSchedule:
    """A `Schedule` evaluated on whole batches at once (same rule as `Schedule.control_value`)."""

    def __init__(self, s):
        self.s = s
        self._interp = make_interpolant(s.breakpoints, s.values, s.kind, name=s.state)
        self._i, self._k = s.state_names.index(s.state), s.control_names.index(s.control)

    def apply(self, x, u):
        s = self.s
        x = np.asarray(x, dtype=float)
        u = np.array(np.broadcast_to(u, x.shape[:-1] + (np.shape(u)[-1],)), dtype=float)
        xi, uk = x[..., self._i], u[..., self._k]
        lo, hi = float(s.breakpoints[0]), float(s.end)
        if s.beyond == "error" and np.any(xi > hi):
            raise ValueError(f"{s.state} beyond the end of the {s.control} schedule")
        val = np.asarray(self._interp(np.clip(xi, lo, hi)), dtype=float)
        val = np.where(xi > hi, s.values[-1], val)
        if s.blend > 0:
            w = np.clip((xi - s.start) / s.blend, 0.0, 1.0)
            val = uk + w * w * (3.0 - 2.0 * w) * (val - uk)
        u[..., self._k] = np.where(xi < s.start, uk, val)
        return u


def _vectorise(schedules):
    out = []
    for s in schedules:
        if hasattr(s, "breakpoints") and hasattr(s, "control_value"):
            out.append(VectorSchedule(s))
        else:
            out.append(s)          # any object whose apply(x, u) handles (N, n) rows
    return out


def simulate_batch(model, X0, controls, t_span, *, schedules: Sequence[Any] = (),
                   feedback: Sequence[FeedbackLaw] = (), actuators: Sequence[Actuator] = (),
                   options: BatchOptions | None = None,
                   progress: Callable[[float, float], None] | None = None) -> BatchResult:
    """Integrate N initial conditions X0 (N, n) together with one batched f(x (N, n), u (N, m)) per stage.

    Feedback engagement is decided after each step (to within one step, unlike `simulate`, which locates
    it). A trajectory that comes within `range_margin` of a table limit is frozen with status 1; a stage
    that would evaluate beyond the tables is clamped onto them (counted in `n_clamped`).
    `progress(done, total)`, if given, is told after every step the simulated time every trajectory still
    running has reached (s after t0, of total = t1 - t0).
    """
    run = _BatchRun(model, X0, controls, t_span, schedules, feedback, actuators, options or BatchOptions())
    run.progress = progress
    wall0 = time.perf_counter()
    run.integrate()
    return run.result(time.perf_counter() - wall0)


class _Samples:
    """States of every trajectory on a regular time grid, interpolated linearly inside each step."""

    def __init__(self, t0, t1, rate, X0):
        self.t = t0 + np.arange(int(math.floor((t1 - t0) * rate + 1e-9)) + 1) / rate
        self.x = np.empty((self.t.size,) + X0.shape)
        self.x[0] = X0
        self.next = np.ones(X0.shape[0], dtype=int)

    def record(self, i_rows, t_old, Y_old, t_new, Y_new, F_old=None, F_new=None):
        """The grid points inside the step of rows `i_rows`: linear in the states, or, given the slopes F_old and
        F_new at both ends (rows as Y), the cubic Hermite interpolant."""
        if not i_rows.size:
            return
        n, st = self.x.shape[2], self.t
        while True:
            k = self.next[i_rows]
            ok = k < st.size
            if not ok.any():
                return
            ts = np.where(ok, st[np.minimum(k, st.size - 1)], np.inf)
            due = ok & (ts <= t_new[i_rows] + 1e-12)
            if not due.any():
                return
            r = i_rows[due]
            w = ((ts[due] - t_old[r]) / np.maximum(t_new[r] - t_old[r], 1e-300))[:, None]
            if F_old is None:
                self.x[k[due], r] = (1 - w) * Y_old[r, :n] + w * Y_new[r, :n]
            else:
                hh, w1 = (t_new[r] - t_old[r])[:, None], 1.0 - w
                self.x[k[due], r] = ((1.0 + 2.0 * w) * w1 * w1 * Y_old[r, :n] + hh * w * w1 * w1 * F_old[r, :n]
                                     + w * w * (3.0 - 2.0 * w) * Y_new[r, :n] - hh * w * w * w1 * F_new[r, :n])
            self.next[r] += 1

    def freeze(self, Y):
        """Frozen trajectories keep their last state on the rest of the grid."""
        for i in range(self.x.shape[1]):
            k = self.next[i]
            if k < self.t.size:
                self.x[k:, i] = Y[i, :self.x.shape[2]]


class _BatchRun:
    """One `simulate_batch` call: the batched right-hand side, the steppers and the step-by-step loop."""

    def __init__(self, model, X0, controls, t_span, schedules, feedback, actuators, opts: BatchOptions):
        self.model, self.opts = model, opts
        names = self.names = tuple(model.state_names)
        n = self.n = len(names)
        X0 = np.atleast_2d(np.asarray(X0, dtype=float))
        if X0.ndim != 2 or X0.shape[1] != n:
            raise ValueError(f"X0 has shape {X0.shape}; need (N, {n}) for states {list(names)}")
        if not np.all(np.isfinite(X0)):
            raise ValueError("X0 must be finite")
        N = self.N = X0.shape[0]
        self.t0, self.t1, _, controls = span_and_programs(model, t_span, controls)
        cs = self.cs = ControlSystem(controls, names, _vectorise(schedules), feedback, actuators)
        self.chain = (controls, names, tuple(schedules), tuple(feedback), tuple(actuators))
        self.lo, self.hi = bound_arrays(model_bounds(model, names, None), names)
        self.stop_lo, self.stop_hi = self.lo + opts.range_margin, self.hi - opts.range_margin
        self.bounded = np.nonzero(np.isfinite(self.lo) | np.isfinite(self.hi))[0]
        self.eng = cs.initial_engaged(X0)
        XA = cs.initial_actuators(self.t0, X0, self.eng).reshape(N, cs.n_act)
        self.Y = np.concatenate([X0, XA], axis=1)
        self.n_rhs = self.n_clamped = self.steps = 0
        self.active = np.all((X0 >= self.stop_lo) & (X0 <= self.stop_hi), axis=1)
        self.status = np.where(self.active, 0, 1)
        self.stop_var = np.array(["" for _ in range(N)], dtype=object)
        self._name_stops(np.nonzero(~self.active)[0], X0[~self.active])
        self.t_cur = np.full(N, self.t0)
        self.progress: Callable[[float, float], None] | None = None
        self.t_final = np.full(N, self.t0)
        self.samples = None if opts.sample_rate is None else _Samples(self.t0, self.t1, opts.sample_rate, X0)
        self.h_max = opts.step_max
        self.h = np.full(N, min(opts.h0, self.h_max))
        # dop853: the error of the last accepted step, whether the last step was refused, and f at both ends
        # of the last accepted step (the samples' slopes)
        self.err_old = np.full(N, 1e-4)
        self.refused = np.zeros(N, bool)
        self.F_old = self.F_new = None
        # first-same-as-last: the last stage of an accepted Dormand-Prince step is the next step's first;
        # a rejected step keeps its first stage. Invalid after a segment end or a feedback switch.
        self.k1_cache = None
        self.k1_valid = np.zeros(N, bool)

    def _name_stops(self, rows, X):
        """stop_variable of the rows `rows` (states X): the first state outside the stop range."""
        for r, xrow in zip(rows, X):
            j = int(np.argmax((xrow < self.stop_lo) | (xrow > self.stop_hi)))
            self.stop_var[r] = self.names[j]

    def rhs(self, t, Y, eng):
        self.n_rhs += 1
        t = _common_time(t)
        n, cs, bounded = self.n, self.cs, self.bounded
        X = Y[:, :n]
        Xc = X
        if bounded.size:
            sub = X[:, bounded]
            bad = (sub < self.lo[bounded]) | (sub > self.hi[bounded])
            if bad.any():            # only bounded columns are checked and clamped (cheap)
                self.n_clamped += 1
                Xc = X.copy()
                Xc[:, bounded] = np.clip(sub, self.lo[bounded], self.hi[bounded])
        XA = Y[:, n:]
        ucmd = cs.command(t, Xc, eng)
        U = cs.applied(t, Xc, XA, eng, ucmd)
        return np.concatenate([np.asarray(self.model.f(Xc, U)),
                               cs.actuator_rhs(t, Xc, XA, eng, ucmd).reshape(Y.shape[0], cs.n_act)], axis=1)

    def integrate(self) -> None:
        """Segment by segment between program corners, one batched step of every active row at a time
        (Dormand-Prince on a compiled model and control chain: each row on its own in compiled code,
        `fast.dopri5_batch` or `fast.dop853_batch`)."""
        t0, t1 = self.t0, self.t1
        cuts = sorted({b for b in self.cs.breakpoints() if t0 < b < t1} | {t1})
        if self.opts.method != "rk4" and self._compiled(cuts):
            return
        step = {"rk4": self._rk4_step, "dopri5": self._dopri5_step, "dop853": self._dop853_step}[self.opts.method]
        for seg_end in cuts:
            self.k1_valid[:] = False
            while True:
                act = np.nonzero(self.active & (self.t_cur < seg_end - 1e-12))[0]
                if not act.size or self.steps >= self.opts.max_steps:
                    break
                self.steps += 1
                if act.size == self.N:
                    Ya, ta, ea = self.Y, self.t_cur, self.eng
                else:
                    Ya, ta, ea = self.Y[act], self.t_cur[act], self.eng[act]
                Ynew, hh, accept = step(act, Ya, ta, ea, seg_end)
                self._accept(act[accept], Ynew[accept], ta[accept] + hh[accept])
                if self.progress is not None:
                    running = self.t_cur[self.active]
                    self.progress((running.min() if running.size else t1) - t0, t1 - t0)
        self.t_final[self.active] = self.t_cur[self.active]
        if self.progress is not None:
            self.progress(t1 - t0 if not self.active.any() else self.t_cur[self.active].min() - t0, t1 - t0)
        if self.samples is not None:
            self.samples.freeze(self.Y)

    def _compiled(self, cuts) -> bool:
        """The whole run by `compiled.run_batch`; False (nothing changed) where it does not apply."""
        loop = compiled_loop(self.model, ControlSystem(*self.chain), (self.lo, self.hi))
        if loop is None:
            return False
        from f4bif.simulate.compiled import run_batch  # deferred: numba

        Y, eng, t_cur = self.Y.copy(), np.ascontiguousarray(self.eng, bool).copy(), self.t_cur.copy()
        s = self.samples
        got = run_batch(loop, self.opts.method, Y, eng, self.active.copy(), t_cur, cuts, self.opts, self.h_max,
                        np.ascontiguousarray(self.stop_lo[:self.n]), np.ascontiguousarray(self.stop_hi[:self.n]),
                        None if s is None else s.t, None if s is None else s.x, self.progress, (self.t0, self.t1))
        if got is None:
            if s is not None:
                s.x[1:] = 0.0
            return False
        status, stop_var, self.steps, self.n_rhs, self.n_clamped = got
        left = np.nonzero(status == 1)[0]
        self.Y, self.eng, self.t_cur = Y, eng, t_cur
        self.active[left] = False
        self.status[left] = 1
        for r in left:
            self.stop_var[r] = self.names[int(stop_var[r])]
        self.t_final = t_cur.copy()
        if s is not None:
            s.next[:] = s.t.size
        return True

    def _rk4_step(self, act, Ya, ta, ea, seg_end):
        """A fixed step `dt` (shortened at the segment end): (new states, step sizes, all accepted)."""
        rhs = self.rhs
        hh = np.minimum(self.opts.dt, seg_end - ta)
        tm = _tclip(ta, hh / 2, seg_end)
        k1 = rhs(_tclip(ta, 0.0, seg_end), Ya, ea)
        k2 = rhs(tm, Ya + (hh / 2)[:, None] * k1, ea)
        k3 = rhs(tm, Ya + (hh / 2)[:, None] * k2, ea)
        k4 = rhs(_tclip(ta, hh, seg_end), Ya + hh[:, None] * k3, ea)
        Ynew = Ya + (hh / 6)[:, None] * (k1 + 2 * k2 + 2 * k3 + k4)
        return Ynew, hh, np.ones(act.size, bool)

    def _dopri5_step(self, act, Ya, ta, ea, seg_end):
        """A Dormand-Prince 5(4) attempt per row with its own step: (new states, step sizes, accepted)."""
        opts = self.opts
        hh = np.minimum(self.h[act], seg_end - ta)
        if self.k1_cache is None:
            self.k1_cache = np.empty((self.N, self.Y.shape[1]))
        need = ~self.k1_valid[act]
        if need.any():
            rows = act[need]
            self.k1_cache[rows] = self.rhs(_tclip(ta[need], 0.0, seg_end), Ya[need], ea[need])
        K = [self.k1_cache[act]]
        for s in range(1, 7):
            Ys = Ya + sum(hh[:, None] * DP_A[s, j] * K[j] for j in range(s))
            K.append(self.rhs(_tclip(ta, DP_C[s] * hh, seg_end), Ys, ea))
        self.k1_valid[act] = True
        Ynew = Ya + hh[:, None] * sum(DP_B[s] * K[s] for s in range(6))
        err = hh[:, None] * sum(DP_E[s] * K[s] for s in range(7))
        scale = opts.atol + opts.rtol * np.maximum(np.abs(Ya), np.abs(Ynew))
        en = np.sqrt(np.mean((err / scale) ** 2, axis=1))
        accept = en <= 1.0
        fac = np.clip(0.9 * np.where(en > 0, en, 1e-10) ** -0.2, 0.2, 5.0)
        self.h[act] = np.minimum(hh * fac, self.h_max)
        self.k1_cache[act[accept]] = K[6][accept]
        return Ynew, hh, accept

    def _dop853_step(self, act, Ya, ta, ea, seg_end):
        """A Dormand-Prince 8(5,3) attempt per row with its own step (`fast.dop853_batch`'s error norm and
        step-size control): (new states, step sizes, accepted). f at the new state of an accepted row is
        the first stage of its next step."""
        opts = self.opts
        hh = np.minimum(self.h[act], seg_end - ta)
        if self.k1_cache is None:
            self.k1_cache = np.empty((self.N, self.Y.shape[1]))
            self.F_old, self.F_new = np.empty_like(self.k1_cache), np.empty_like(self.k1_cache)
        need = ~self.k1_valid[act]
        if need.any():
            rows = act[need]
            self.k1_cache[rows] = self.rhs(_tclip(ta[need], 0.0, seg_end), Ya[need], ea[need])
        K = [self.k1_cache[act]]
        H = hh[:, None]
        for s in range(1, 12):
            Ys = Ya + sum(H * D8_A[s, j] * K[j] for j in range(s) if D8_A[s, j] != 0.0)
            K.append(self.rhs(_tclip(ta, D8_C[s] * hh, seg_end), Ys, ea))
        self.k1_valid[act] = True
        Ynew = Ya + H * sum(D8_B[s] * K[s] for s in range(12))
        scale = opts.atol + opts.rtol * np.maximum(np.abs(Ya), np.abs(Ynew))
        sq5 = np.sum((H * sum(D8_E5[s] * K[s] for s in range(12)) / scale) ** 2, axis=1)
        sq3 = np.sum((H * sum(D8_E3[s] * K[s] for s in range(12)) / scale) ** 2, axis=1)
        den = sq5 + 0.01 * sq3
        en = np.where(den > 0, sq5 / np.sqrt(np.where(den > 0, den, 1.0) * Ya.shape[1]), 0.0)
        f11 = en ** (0.125 - 0.2 * D8_BETA)
        accept = en <= 1.0
        h_acc = hh / np.clip(f11 / self.err_old[act] ** D8_BETA / D8_SAFE, 1.0 / D8_GROW, 1.0 / D8_SHRINK)
        h_acc = np.where(self.refused[act], np.minimum(h_acc, hh), h_acc)
        h_ref = hh / np.minimum(1.0 / D8_SHRINK, np.where(accept, 1.0, f11) / D8_SAFE)
        self.h[act] = np.minimum(np.where(accept, h_acc, h_ref), self.h_max)
        good = act[accept]
        self.err_old[good] = np.maximum(en[accept], 1e-4)
        self.refused[act] = ~accept
        if good.size:
            F = self.rhs(_tclip(ta[accept], hh[accept], seg_end), Ynew[accept], ea[accept])
            self.F_old[good], self.F_new[good] = K[0][accept], F
            self.k1_cache[good] = F
        return Ynew, hh, accept

    def _accept(self, good, Yg, t_new):
        """Take the accepted steps of rows `good`; stop the rows that left the range; update feedback."""
        X = Yg[:, :self.n]
        out = ~np.all((X >= self.stop_lo) & (X <= self.stop_hi), axis=1)
        # trajectories leaving the range stop at their last in-range state (before this step)
        keep, left = good[~out], good[out]
        if self.samples is not None:
            t_old, Y_old = self.t_cur.copy(), self.Y.copy()
        if keep.size == self.N:       # every trajectory active and accepted: no fancy indexing
            self.Y, self.t_cur = Yg, t_new
        else:
            self.Y[keep] = Yg[~out]
            self.t_cur[keep] = t_new[~out]
        if self.samples is not None:
            self.samples.record(keep, t_old, Y_old, self.t_cur, self.Y, self.F_old, self.F_new)
        if left.size:
            self.active[left] = False
            self.status[left] = 1
            self.t_final[left] = self.t_cur[left]
            self._name_stops(left, X[out])
        if self.cs.feedback:
            new_eng = self.cs.update_engaged(self.Y[keep, :self.n], self.eng[keep])
            changed = np.any(new_eng != self.eng[keep], axis=-1)
            self.k1_valid[keep[changed]] = False
            self.eng[keep] = new_eng

    def result(self, wall_s: float) -> BatchResult:
        opts, n, s = self.opts, self.n, self.samples
        return BatchResult(
            x_final=self.Y[:, :n].copy(), t_final=self.t_final, status=self.status, stop_variable=self.stop_var,
            state_names=self.names, t=None if s is None else s.t, x=None if s is None else s.x,
            actuators_final=self.Y[:, n:].copy(), engaged_final=self.eng, n_steps=self.steps, n_rhs=self.n_rhs,
            n_clamped=self.n_clamped, wall_s=wall_s,
            options=dict(method=opts.method, dt=opts.dt, rtol=opts.rtol, atol=opts.atol,
                         range_margin=opts.range_margin, t_span=(self.t0, self.t1)))


def _common_time(t):
    """A scalar when every row is at the same time (one program evaluation instead of one per row)."""
    t = np.asarray(t, dtype=float)
    if t.ndim and t.size and t.min() == t.max():
        return float(t.flat[0])
    return t


def _tclip(t, dt, seg_end):
    """Stage time inside the segment (programs jump only at segment ends, as in `simulate`)."""
    return np.minimum(np.asarray(t) + dt, np.nextafter(seg_end, -math.inf))
