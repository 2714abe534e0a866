"""Many initial conditions at once: fixed-step RK4 or per-trajectory adaptive Dormand-Prince over batched f(x, u)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from f4bif.simulate.feedback import Actuator, ControlSystem, FeedbackLaw
from f4bif.simulate.run import _span_and_programs, model_bounds

BATCH_METHODS = ("rk4", "dopri5")

# Dormand-Prince 5(4) tableau
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = [[], [1 / 5], [3 / 40, 9 / 40], [44 / 45, -56 / 15, 32 / 9],
      [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
      [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
      [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]]
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_E = _B - np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])


@dataclass(frozen=True)
class BatchOptions:
    """`dopri5` (default): each trajectory has its own step, controlled by rtol/atol. `rk4`: fixed step `dt` (s).

    `sample_rate` (Hz) stores states on a grid (memory N x n x samples); None keeps only the final states.
    A trajectory stops (and is frozen) once a state comes within `range_margin` of its table limit.
    """

    method: str = "dopri5"
    dt: float = 0.01
    rtol: float = 1e-6
    atol: float = 1e-8
    h0: float = 0.01
    h_max: float = 0.1
    sample_rate: float | None = None
    range_margin: float = 0.5 * math.pi / 180.0
    max_steps: int = 1_000_000

    def __post_init__(self):
        if self.method not in BATCH_METHODS:
            raise ValueError(f"batch method {self.method!r} must be one of {list(BATCH_METHODS)}")
        for k in ("dt", "rtol", "atol", "h0", "h_max"):
            if not getattr(self, k) > 0:
                raise ValueError(f"{k} ({getattr(self, k)}) must be > 0")
        if self.sample_rate is not None and not self.sample_rate > 0:
            raise ValueError(f"sample_rate ({self.sample_rate}) must be > 0 Hz")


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
        from f4bif.model.interp import make_interpolant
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
                   options: BatchOptions | None = None) -> BatchResult:
    """Integrate N initial conditions X0 (N, n) together with one batched f(x (N, n), u (N, m)) per stage.

    Feedback engagement is decided after each step (to within one step, unlike `simulate`, which locates
    it). A trajectory that comes within `range_margin` of a table limit is frozen with status 1; a stage
    that would evaluate beyond the tables is clamped onto them (counted in `n_clamped`).
    """
    opts = options or BatchOptions()
    names = tuple(model.state_names)
    n = len(names)
    X0 = np.atleast_2d(np.asarray(X0, dtype=float))
    if X0.ndim != 2 or X0.shape[1] != n:
        raise ValueError(f"X0 has shape {X0.shape}; need (N, {n}) for states {list(names)}")
    if not np.all(np.isfinite(X0)):
        raise ValueError("X0 must be finite")
    N = X0.shape[0]
    t0, t1, _, controls = _span_and_programs(model, t_span, controls)
    cs = ControlSystem(controls, names, _vectorise(schedules), feedback, actuators)
    bounds = model_bounds(model, names, None)
    lo = np.full(n, -np.inf)
    hi = np.full(n, np.inf)
    for k, (a, b) in bounds.items():
        lo[names.index(k)], hi[names.index(k)] = a, b
    stop_lo, stop_hi = lo + opts.range_margin, hi - opts.range_margin
    na = cs.n_act
    eng = cs.initial_engaged(X0)
    XA = cs.initial_actuators(t0, X0, eng).reshape(N, na)
    Y = np.concatenate([X0, XA], axis=1)
    counters = {"rhs": 0, "clamped": 0}

    bounded = np.nonzero(np.isfinite(lo) | np.isfinite(hi))[0]

    def rhs(t, Y, eng):
        counters["rhs"] += 1
        t = _common_time(t)
        X = Y[:, :n]
        Xc = X
        if bounded.size:
            sub = X[:, bounded]
            bad = (sub < lo[bounded]) | (sub > hi[bounded])
            if bad.any():            # only bounded columns are checked and clamped (cheap)
                counters["clamped"] += 1
                Xc = X.copy()
                Xc[:, bounded] = np.clip(sub, lo[bounded], hi[bounded])
        XA = Y[:, n:]
        ucmd = cs.command(t, Xc, eng)
        U = cs.applied(t, Xc, XA, eng, ucmd)
        return np.concatenate([np.asarray(model.f(Xc, U)), cs.actuator_rhs(t, Xc, XA, eng, ucmd).reshape(Y.shape[0], na)],
                              axis=1)

    active = np.all((X0 >= stop_lo) & (X0 <= stop_hi), axis=1)
    status = np.where(active, 0, 1)
    stop_var = np.array(["" for _ in range(N)], dtype=object)
    for i in np.nonzero(~active)[0]:
        j = int(np.argmax((X0[i] < stop_lo) | (X0[i] > stop_hi)))
        stop_var[i] = names[j]
    t_cur = np.full(N, t0)
    t_final = np.full(N, t0)
    cuts = sorted({b for b in cs.breakpoints() if t0 < b < t1} | {t1})

    sample_t = None if opts.sample_rate is None else t0 + np.arange(
        int(math.floor((t1 - t0) * opts.sample_rate + 1e-9)) + 1) / opts.sample_rate
    samples = None if sample_t is None else np.empty((sample_t.size, N, n))
    if samples is not None:
        samples[0] = X0
    next_sample = np.ones(N, dtype=int)

    def record(i_rows, t_old, Y_old, t_new, Y_new):
        """Linear interpolation of the step onto the sample grid (the step is small against the grid)."""
        if samples is None or not i_rows.size:
            return
        while True:
            k = next_sample[i_rows]
            ok = k < sample_t.size
            if not ok.any():
                return
            ts = np.where(ok, sample_t[np.minimum(k, sample_t.size - 1)], np.inf)
            due = ok & (ts <= t_new[i_rows] + 1e-12)
            if not due.any():
                return
            r = i_rows[due]
            w = ((ts[due] - t_old[r]) / np.maximum(t_new[r] - t_old[r], 1e-300))[:, None]
            samples[k[due], r] = (1 - w) * Y_old[r, :n] + w * Y_new[r, :n]
            next_sample[r] += 1

    wall0 = time.perf_counter()
    steps = 0
    h = np.full(N, min(opts.h0, opts.h_max))
    # first-same-as-last: the last stage of an accepted Dormand-Prince step is the next step's first;
    # a rejected step keeps its first stage. Invalid after a segment end or a feedback switch.
    k1_cache = None
    k1_valid = np.zeros(N, bool)
    for seg_end in cuts:
        k1_valid[:] = False
        while True:
            act = np.nonzero(active & (t_cur < seg_end - 1e-12))[0]
            if not act.size or steps >= opts.max_steps:
                break
            steps += 1
            if act.size == N:
                Ya, ta, ea = Y, t_cur, eng
            else:
                Ya, ta, ea = Y[act], t_cur[act], eng[act]
            if opts.method == "rk4":
                hh = np.minimum(opts.dt, seg_end - ta)
                tm = _tclip(ta, hh / 2, seg_end)
                k1 = rhs(_tclip(ta, 0.0, seg_end), Ya, ea)
                k2 = rhs(tm, Ya + (hh / 2)[:, None] * k1, ea)
                k3 = rhs(tm, Ya + (hh / 2)[:, None] * k2, ea)
                k4 = rhs(_tclip(ta, hh, seg_end), Ya + hh[:, None] * k3, ea)
                Ynew = Ya + (hh / 6)[:, None] * (k1 + 2 * k2 + 2 * k3 + k4)
                accept = np.ones(act.size, bool)
            else:
                hh = np.minimum(h[act], seg_end - ta)
                if k1_cache is None:
                    k1_cache = np.empty((N, Y.shape[1]))
                need = ~k1_valid[act]
                if need.any():
                    rows = act[need]
                    k1_cache[rows] = rhs(_tclip(ta[need], 0.0, seg_end), Ya[need], ea[need])
                K = [k1_cache[act]]
                for s in range(1, 7):
                    Ys = Ya + sum(hh[:, None] * _A[s][j] * K[j] for j in range(s))
                    K.append(rhs(_tclip(ta, _C[s] * hh, seg_end), Ys, ea))
                k1_valid[act] = True
                Ynew = Ya + hh[:, None] * sum(_B[s] * K[s] for s in range(6))
                err = hh[:, None] * sum(_E[s] * K[s] for s in range(7))
                scale = opts.atol + opts.rtol * np.maximum(np.abs(Ya), np.abs(Ynew))
                en = np.sqrt(np.mean((err / scale) ** 2, axis=1))
                accept = en <= 1.0
                fac = np.clip(0.9 * np.where(en > 0, en, 1e-10) ** -0.2, 0.2, 5.0)
                h[act] = np.minimum(hh * fac, opts.h_max)
                k1_cache[act[accept]] = K[6][accept]
            good = act[accept]
            Yg = Ynew[accept]
            t_new = ta[accept] + hh[accept]
            X = Yg[:, :n]
            out = ~np.all((X >= stop_lo) & (X <= stop_hi), axis=1)
            # trajectories leaving the range stop at their last in-range state (before this step)
            keep, left = good[~out], good[out]
            if samples is not None:
                t_old_full, Y_old_full = t_cur.copy(), Y.copy()
            if keep.size == N:       # every trajectory active and accepted: no fancy indexing
                Y, t_cur = Yg, t_new
            else:
                Y[keep] = Yg[~out]
                t_cur[keep] = t_new[~out]
            if samples is not None:
                record(keep, t_old_full, Y_old_full, t_cur, Y)
            if left.size:
                active[left] = False
                status[left] = 1
                t_final[left] = t_cur[left]
                for r, xrow in zip(left, X[out]):
                    j = int(np.argmax((xrow < stop_lo) | (xrow > stop_hi)))
                    stop_var[r] = names[j]
            if feedback:
                new_eng = cs.update_engaged(Y[keep, :n], eng[keep])
                changed = np.any(new_eng != eng[keep], axis=-1)
                k1_valid[keep[changed]] = False
                eng[keep] = new_eng
    t_final[active] = t_cur[active]
    if samples is not None:
        # frozen trajectories keep their last state on the rest of the grid
        for i in range(N):
            k = next_sample[i]
            if k < sample_t.size:
                samples[k:, i] = Y[i, :n]
    wall = time.perf_counter() - wall0
    return BatchResult(x_final=Y[:, :n].copy(), t_final=t_final, status=status, stop_variable=stop_var,
                       state_names=names, t=sample_t, x=samples, actuators_final=Y[:, n:].copy(),
                       engaged_final=eng, n_steps=steps, n_rhs=counters["rhs"], n_clamped=counters["clamped"],
                       wall_s=wall, options=dict(method=opts.method, dt=opts.dt, rtol=opts.rtol, atol=opts.atol,
                                                 range_margin=opts.range_margin, t_span=(t0, t1)))


def _common_time(t):
    """A scalar when every row is at the same time (one program evaluation instead of one per row)."""
    t = np.asarray(t, dtype=float)
    if t.ndim and t.size and t.min() == t.max():
        return float(t.flat[0])
    return t


def _tclip(t, dt, seg_end):
    """Stage time inside the segment (programs jump only at segment ends; see `simulate`)."""
    return np.minimum(np.asarray(t) + dt, np.nextafter(seg_end, -math.inf))
