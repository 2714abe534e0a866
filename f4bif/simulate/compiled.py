"""The closed-loop right-hand side of a simulation as one compiled call: programs, schedules, feedback,
actuators and the aircraft model, with the operations of `ControlSystem` and `Aircraft.f` in the same order.

`closed_loop(model, control_system, clamp)` packs a `ControlSystem` into two arrays and returns a
`ClosedLoop` (or None where something in it has no compiled form: a piecewise-linear `Table` program, a
schedule other than `Schedule` with beyond='hold', a model without compiled kernels). Its `rhs(t, y,
engaged, out)` fills out with (f(x, u), actuator rates) of the state y = (x, actuator states) and
returns RHS_OK, RHS_CLAMPED (a state was outside its clamp range and evaluated on it) or RHS_GENERAL (the
tables were left: the Python chain does that evaluation and raises as it does).
"""

from __future__ import annotations

import math

import numpy as np

from f4bif.model import fast
from f4bif.simulate import programs as P
from f4bif.simulate.feedback import CONDITION_OPS, ControlSystem
from f4bif.model.aircraft import Aircraft

RHS_OK, RHS_CLAMPED, RHS_GENERAL = 0, 1, -1

# the schedules with a compiled form: f4bif.tailoring.schedule.Schedule itself (not a subclass), by name
# (the engines of this layer do not import one another)
_SCHEDULE = ("f4bif.tailoring.schedule", "Schedule")

# program part kinds (the 4 parameters of each part in `cf`)
K_CONSTANT, K_STEP, K_RAMP, K_PULSE, K_DOUBLET = range(5)

# the header of the integer array `ci`: counts, then offsets of each block in ci and in cf
(C_N, C_M, C_NPART, C_NSCHED, C_NFB, C_NSTATIC, C_NDYN,
 C_IPART, C_ISCHED, C_IFB, C_ISTATIC, C_IDYN,
 C_FU0, C_FPART, C_FSCHED, C_FFB, C_FSTATIC, C_FDYN, C_FCLAMP) = range(19)
C_HEAD = 19
FB_I, FB_F = 6, 3             # ints and floats of one feedback law


def _parts(program):
    """(kind, 4 parameters) of each part of a program, or None where one has no compiled form."""
    items = program.parts if isinstance(program, P.Sum) else (program,)
    out = []
    for p in items:
        if type(p) is P.Constant:
            out.append((K_CONSTANT, (p.level, 0.0, 0.0, 0.0)))
        elif type(p) is P.Step:
            out.append((K_STEP, (p.t0, p.before, p.after, 0.0)))
        elif type(p) is P.Ramp:
            out.append((K_RAMP, (p.t0, p.t1, p.start, p.end)))
        elif type(p) is P.Pulse:
            out.append((K_PULSE, (p.t0, p.duration, p.amplitude, p.base)))
        elif type(p) is P.Doublet:
            out.append((K_DOUBLET, (p.t0, p.half_width, p.amplitude, p.base)))
        else:
            return None
    return out


def pack(cs: ControlSystem, n: int, clamp=None):
    """(ci, cf) of a control system for states of size n, or None where a part has no compiled form.

    `clamp`: (lo, hi) arrays of the states (inf where unbounded) or None."""
    progs = cs.programs
    m = len(progs.names)
    ci: list[int] = [0] * C_HEAD
    cf: list[float] = []
    ci[C_N], ci[C_M] = n, m
    ci[C_FU0] = len(cf)
    cf += [float(v) for v in progs.u0]
    # programs: one entry per part, (kind, control index, 1 if it starts its control's sum, 1 if a sum)
    ci[C_IPART], ci[C_FPART] = len(ci), len(cf)
    count = 0
    for name, prog in progs.programs.items():
        parts = _parts(prog)
        if parts is None:
            return None
        k = progs.names.index(name)
        for j, (kind, vals) in enumerate(parts):
            ci += [kind, k, int(j == 0), int(isinstance(prog, P.Sum))]
            cf += [float(v) for v in vals]
            count += 1
    ci[C_NPART] = count
    # schedules: (state index, control index, breakpoints, polynomial order, offset of breakpoints in cf,
    # offset of coefficients in cf [interval, power]); cf: start, end, blend, last value
    ci[C_ISCHED], ci[C_FSCHED] = len(ci), len(cf)
    heads, data = [], []
    for s in cs.schedules:
        if (type(s).__module__, type(s).__name__) != _SCHEDULE or s.beyond != "hold":
            return None
        c = np.asarray(s._interp.c, float)
        heads.append((s.state_index, s.control_index, s.breakpoints.size, c.shape[0]))
        data.append((s, c))
    ci[C_NSCHED] = len(heads)
    fixed = len(cf) + 4 * len(heads)
    offs = []
    for (s, c) in data:
        offs.append((fixed, fixed + s.breakpoints.size))
        fixed += s.breakpoints.size + c.size
    for h, o in zip(heads, offs):
        ci += list(h) + list(o)
    for s, _ in data:
        cf += [s.start, s.end, s.blend, float(s.values[-1])]
    for s, c in data:
        cf += [float(v) for v in s.breakpoints]
        cf += [float(v) for v in c.T.ravel()]           # [interval, power]
    # feedback: (control index, state index, 1 if it has a condition, its operator (`CONDITION_OPS`
    # index), 1 if latched, the condition's state index); cf: gain, reference, threshold
    ci[C_IFB], ci[C_FFB] = len(ci), len(cf)
    ci[C_NFB] = len(cs.feedback)
    for law in cs.feedback:
        w = law.when
        ci += [cs._cu[law.control], cs._ix[law.variable], int(w is not None),
               CONDITION_OPS.index(w.op) if w is not None else 0, int(w is not None and w.latch),
               cs._ix[w.variable] if w is not None else 0]
        cf += [float(law.gain), float(law.reference), float(w.threshold) if w is not None else 0.0]
    ci[C_ISTATIC], ci[C_FSTATIC] = len(ci), len(cf)
    ci[C_NSTATIC] = len(cs.static_actuators)
    for a in cs.static_actuators:
        ci.append(cs._cu[a.control])
        cf += [float(a.lo), float(a.hi)]
    ci[C_IDYN], ci[C_FDYN] = len(ci), len(cf)
    ci[C_NDYN] = len(cs.dynamic_actuators)
    for a in cs.dynamic_actuators:
        ci.append(cs._cu[a.control])
        cf += [float(a.lo), float(a.hi), float(a.time_constant), float(a.rate)]
    ci[C_FCLAMP] = len(cf)
    lo, hi = (np.full(n, -math.inf), np.full(n, math.inf)) if clamp is None else clamp
    cf += [float(v) for v in lo] + [float(v) for v in hi]
    return np.array(ci, dtype=np.int64), np.array(cf, dtype=float)


if fast.AVAILABLE:
    from numba import njit

    @njit(cache=True)
    def _clip(v, lo, hi):
        """np.clip of one float: min(max(v, lo), hi)."""
        return min(max(v, lo), hi)

    @njit(cache=True)
    def _part_value(kind, t, a, b, c, d):
        """The value of one program part at t, with the operations of `programs.<kind>.value`."""
        if kind == K_CONSTANT:
            return 0.0 + a
        if kind == K_STEP:
            return b if t < a else c
        if kind == K_RAMP:
            s = _clip((t - a) / (b - a), 0.0, 1.0)
            return c + s * (d - c)
        if kind == K_PULSE:
            on = (t >= a) and (t < a + b)
            return d + c if on else d
        first = 1.0 if (t >= a) and (t < a + b) else 0.0
        second = 1.0 if (t >= a + b) and (t < a + 2 * b) else 0.0
        return d + c * (first - second)

    @njit(cache=True)
    def _schedule_value(xi, uk, ci, cf, j):
        """`Schedule.control_value(xi, uk)` of schedule j (beyond='hold')."""
        hb = ci[C_ISCHED] + 6 * j
        nbp, K, obp, oc = ci[hb + 2], ci[hb + 3], ci[hb + 4], ci[hb + 5]
        fb = ci[C_FSCHED] + 4 * j
        start, end, blend, last = cf[fb], cf[fb + 1], cf[fb + 2], cf[fb + 3]
        if xi < start:
            return uk
        if xi > end:
            s = last + 0.0 * xi
        else:
            # `interp.locate` (searchsorted right, minus one, at most the last interval) and `horner`
            lo, hi = 0, nbp
            while lo < hi:
                mid = (lo + hi) >> 1
                if cf[obp + mid] <= xi:
                    lo = mid + 1
                else:
                    hi = mid
            i = min(lo - 1, nbp - 2)
            dt = xi - cf[obp + i]
            base = oc + i * K
            s = cf[base] * 1.0
            for k in range(1, K):
                s = s * dt + cf[base + k]
        if blend > 0 and xi < start + blend:
            w = (xi - start) / blend
            w = w * w * (3.0 - 2.0 * w)
            return uk + w * (s - uk)
        return s

    @njit(cache=True)
    def closed_loop_rhs(t, y, eng, ci, cf, iv, fv, out, u, ucmd, xc, work):
        """out = (f(x, u), actuator rates) at time t (already inside its segment) for y = (x, actuator
        states) and engagement flags eng; u, ucmd (m,), xc (n,), work (fast.N_WORK,) scratch. Returns
        RHS_OK, RHS_CLAMPED or RHS_GENERAL (nothing done)."""
        n, m = ci[C_N], ci[C_M]
        code = RHS_OK
        fcl = ci[C_FCLAMP]
        for k in range(n):
            v = y[k]
            c = _clip(v, cf[fcl + k], cf[fcl + n + k])
            if c != v:
                code = RHS_CLAMPED
            xc[k] = c
        if code == RHS_CLAMPED:              # `integrate._SingleRun.rhs`: x = clip(x) + (x - x)
            for k in range(n):
                xc[k] = xc[k] + 0.0
        # programs (`ControlPrograms.__call__`)
        fu = ci[C_FU0]
        for k in range(m):
            ucmd[k] = cf[fu + k]
        for p in range(ci[C_NPART]):
            h = ci[C_IPART] + 4 * p
            f0 = ci[C_FPART] + 4 * p
            v = _part_value(ci[h], t, cf[f0], cf[f0 + 1], cf[f0 + 2], cf[f0 + 3])
            k = ci[h + 1]
            if ci[h + 3] == 0:
                ucmd[k] = v
            elif ci[h + 2] == 1:
                ucmd[k] = 0.0 + v
            else:
                ucmd[k] = ucmd[k] + v
        # schedules, then feedback (`ControlSystem.command`)
        for j in range(ci[C_NSCHED]):
            hb = ci[C_ISCHED] + 6 * j
            i, k = ci[hb], ci[hb + 1]
            ucmd[k] = _schedule_value(xc[i], ucmd[k], ci, cf, j)
        for j in range(ci[C_NFB]):
            h = ci[C_IFB] + FB_I * j
            f0 = ci[C_FFB] + FB_F * j
            k = ci[h]
            if eng[j]:
                ucmd[k] = ucmd[k] + cf[f0] * (xc[ci[h + 1]] - cf[f0 + 1])
            else:
                ucmd[k] = ucmd[k] + 0.0
        # limits (`ControlSystem.applied`) and the actuator rates (`ControlSystem.actuator_rhs`)
        for k in range(m):
            u[k] = ucmd[k]
        for j in range(ci[C_NSTATIC]):
            k = ci[ci[C_ISTATIC] + j]
            f0 = ci[C_FSTATIC] + 2 * j
            u[k] = _clip(u[k], cf[f0], cf[f0 + 1])
        for j in range(ci[C_NDYN]):
            u[ci[ci[C_IDYN] + j]] = y[n + j]
        ia, ib = iv[fast.I_IA], iv[fast.I_IB]
        if not (fv[fast.F_ALPHA_LO] <= xc[ia] <= fv[fast.F_ALPHA_HI]) or \
                not (fv[fast.F_BETA_LO] <= xc[ib] <= fv[fast.F_BETA_HI]):
            return RHS_GENERAL
        fast._point(xc, u, out[:n], work, iv, fv)
        for j in range(ci[C_NDYN]):
            k = ci[ci[C_IDYN] + j]
            f0 = ci[C_FDYN] + 4 * j
            c = _clip(ucmd[k], cf[f0], cf[f0 + 1])
            out[n + j] = _clip((c - y[n + j]) / cf[f0 + 2], -cf[f0 + 3], cf[f0 + 3])
        return code


class ClosedLoop:
    """The packed control system and model of one run; `rhs(t, y, engaged, out)` as the module says."""

    OK, CLAMPED, GENERAL = RHS_OK, RHS_CLAMPED, RHS_GENERAL

    def __init__(self, ci: np.ndarray, cf: np.ndarray, compiled_model):
        self.ci, self.cf = ci, cf
        self.iv, self.fv = compiled_model.iv, compiled_model.fv
        n, m = int(ci[C_N]), int(ci[C_M])
        self.n, self.m = n, m
        self._u, self._ucmd, self._xc = np.empty(m), np.empty(m), np.empty(n)
        self._work = np.empty(fast.N_WORK)

    def rhs(self, t: float, y: np.ndarray, engaged: np.ndarray, out: np.ndarray) -> int:
        return closed_loop_rhs(t, y, engaged, self.ci, self.cf, self.iv, self.fv, out, self._u, self._ucmd,
                               self._xc, self._work)


def closed_loop(model, cs: ControlSystem, clamp=None) -> ClosedLoop | None:
    """The compiled closed loop of `model` (an `Aircraft` on its compiled backend) under `cs`, or None."""
    if not isinstance(model, Aircraft) or type(model).f is not Aircraft.f or not fast.AVAILABLE:
        return None
    fm = model.compiled()
    if fm is None or len(cs.programs.names) != fast.N_U or fm.n != len(cs.state_names):
        return None
    packed = pack(cs, fm.n, clamp)
    if packed is None:
        return None
    return ClosedLoop(packed[0], packed[1], fm)


# ----------------------------------------------------------------------------------------------------
# Batches: every trajectory integrated on its own by Dormand-Prince 5(4) with its own step, as
# `integrate_batch._BatchRun` steps each row (the same tableau, error norm, step-size rule, first stage
# carried over, segment ends, range stops, clamping, feedback engagement after each step and samples
# interpolated linearly inside a step), in one compiled loop over the trajectories.

_DP_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_DP_A = np.array([[0.0] * 6, [1 / 5] + [0.0] * 5, [3 / 40, 9 / 40] + [0.0] * 4,
                  [44 / 45, -56 / 15, 32 / 9] + [0.0] * 3,
                  [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
                  [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
                  [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]])
_DP_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_DP_E = _DP_B - np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])

# per-trajectory counters of `dopri5_batch`
N_STEPS, N_RHS, N_CLAMPED = range(3)
BATCH_ROWS = 64             # trajectories per compiled call (progress and Ctrl-C between calls)

if fast.AVAILABLE:
    @njit(cache=True)
    def _holds(op, v, threshold):
        if op == 0:
            return v >= threshold
        if op == 1:
            return v > threshold
        if op == 2:
            return v <= threshold
        return v < threshold

    @njit(cache=True)
    def _update_engaged(y, eng, ci, cf):
        """`ControlSystem.update_engaged` of one trajectory in place; True if a flag changed."""
        changed = False
        for j in range(ci[C_NFB]):
            h = ci[C_IFB] + FB_I * j
            if ci[h + 2] == 0:
                continue
            now = _holds(ci[h + 3], y[ci[h + 5]], cf[ci[C_FFB] + FB_F * j + 2])
            new = (eng[j] or now) if ci[h + 4] == 1 else now
            if new != eng[j]:
                changed = True
                eng[j] = new
        return changed

    @njit(cache=True)
    def _stage_time(t, dt, seg_last):
        """`integrate_batch._tclip`: seg_last is the last float before the segment end."""
        return min(t + dt, seg_last)

    @njit(cache=True)
    def dopri5_batch(Y, eng, active, t_cur, cuts, rtol, atol, h0, h_max, max_steps, stop_lo, stop_hi,
                     ci, cf, iv, fv, sample_t, samples, status, stop_var, counts, rows_lo, rows_hi):
        """Integrate rows rows_lo .. rows_hi - 1 of Y (N, n + n_act) in place from t_cur to the last of
        `cuts` (the segment ends). Returns 0, or the row whose evaluation left the tables (-1 - row; the
        caller then raises through the Python chain). `samples` (M, N, n) on the times `sample_t` (empty:
        none); status 1 and stop_var (state index) where a row left [stop_lo, stop_hi]; counts (N, 3)."""
        N, ny = Y.shape
        n = stop_lo.shape[0]
        m = ci[C_M]
        K = np.empty((7, ny))
        y = np.empty(ny)
        ys = np.empty(ny)
        ynew = np.empty(ny)
        u = np.empty(m)
        ucmd = np.empty(m)
        xc = np.empty(n)
        work = np.empty(fast.N_WORK)
        e = np.empty(eng.shape[1], np.bool_)
        M = sample_t.shape[0]
        for r in range(rows_lo, rows_hi):
            if not active[r]:                        # stopped at the start: its samples are X0
                for q in range(1, M):
                    for k in range(n):
                        samples[q, r, k] = Y[r, k]
                continue
            for k in range(ny):
                y[k] = Y[r, k]
            for j in range(e.shape[0]):
                e[j] = eng[r, j]
            t = t_cur[r]
            h = min(h0, h_max)
            nxt = 1
            steps = 0
            stopped = False
            for seg_end in cuts:
                if stopped:
                    break
                k1_valid = False
                seg_last = np.nextafter(seg_end, -np.inf)
                while t < seg_end - 1e-12 and steps < max_steps:
                    steps += 1
                    hh = min(h, seg_end - t)
                    if not k1_valid:
                        code = closed_loop_rhs(_stage_time(t, 0.0, seg_last), y, e, ci, cf, iv, fv, K[0], u, ucmd,
                                               xc, work)
                        counts[r, N_RHS] += 1
                        if code == RHS_GENERAL:
                            return -1 - r
                        counts[r, N_CLAMPED] += code == RHS_CLAMPED
                    for s in range(1, 7):
                        for k in range(ny):
                            acc = 0.0
                            for j in range(s):
                                acc = acc + hh * _DP_A[s, j] * K[j, k]
                            ys[k] = y[k] + acc
                        code = closed_loop_rhs(_stage_time(t, _DP_C[s] * hh, seg_last), ys, e, ci, cf, iv, fv, K[s],
                                               u, ucmd, xc, work)
                        counts[r, N_RHS] += 1
                        if code == RHS_GENERAL:
                            return -1 - r
                        counts[r, N_CLAMPED] += code == RHS_CLAMPED
                    k1_valid = True
                    sq = 0.0
                    for k in range(ny):
                        acc = 0.0
                        for s in range(6):
                            acc = acc + _DP_B[s] * K[s, k]
                        ynew[k] = y[k] + hh * acc
                        er = 0.0
                        for s in range(7):
                            er = er + _DP_E[s] * K[s, k]
                        er = hh * er
                        sc = atol + rtol * max(abs(y[k]), abs(ynew[k]))
                        sq += (er / sc) ** 2
                    en = math.sqrt(sq / ny)
                    fac = min(max(0.9 * (en if en > 0 else 1e-10) ** -0.2, 0.2), 5.0)
                    h = min(hh * fac, h_max)
                    if not en <= 1.0:
                        continue                     # refused: the same first stage, a smaller step
                    for k in range(ny):
                        K[0, k] = K[6, k]
                    out = -1
                    for k in range(n):
                        if not (stop_lo[k] <= ynew[k] <= stop_hi[k]):
                            out = k
                            break
                    if out >= 0:                     # stops at its last state inside the range
                        status[r] = 1
                        stop_var[r] = out
                        stopped = True
                        break
                    t_new = t + hh
                    while nxt < M and sample_t[nxt] <= t_new + 1e-12:
                        w = (sample_t[nxt] - t) / max(t_new - t, 1e-300)
                        for k in range(n):
                            samples[nxt, r, k] = (1 - w) * y[k] + w * ynew[k]
                        nxt += 1
                    t = t_new
                    for k in range(ny):
                        y[k] = ynew[k]
                    if _update_engaged(y, e, ci, cf):
                        k1_valid = False
            for k in range(ny):
                Y[r, k] = y[k]
            for j in range(e.shape[0]):
                eng[r, j] = e[j]
            t_cur[r] = t
            counts[r, N_STEPS] = steps
            while nxt < M:                           # frozen (stopped) or at the end: the last state
                for k in range(n):
                    samples[nxt, r, k] = y[k]
                nxt += 1
        return 0


def run_dopri5_batch(loop: ClosedLoop, Y, eng, active, t_cur, cuts, opts, stop_lo, stop_hi, samples_t, samples,
                     progress=None, span=(0.0, 1.0)):
    """`dopri5_batch` over all rows, BATCH_ROWS at a time; `progress(done, total)` after each call
    (done: the span times the fraction of the trajectories finished). Returns (status, stop_var
    (state index, -1 where none), counts (N, 3)), or None when a row left the tables (the arrays
    are then partly advanced: the caller starts again on the Python path)."""
    N = Y.shape[0]
    status = np.zeros(N, np.int64)
    stop_var = np.full(N, -1, np.int64)
    counts = np.zeros((N, 3), np.int64)
    st = np.zeros(0) if samples_t is None else np.ascontiguousarray(samples_t, float)
    sx = np.zeros((0, N, stop_lo.size)) if samples is None else samples
    cuts = np.ascontiguousarray(cuts, float)
    total = span[1] - span[0]
    for lo in range(0, N, BATCH_ROWS):
        hi = min(N, lo + BATCH_ROWS)
        code = dopri5_batch(Y, eng, active, t_cur, cuts, float(opts.rtol), float(opts.atol), float(opts.h0),
                            float(opts.h_max), int(opts.max_steps), stop_lo, stop_hi, loop.ci, loop.cf, loop.iv,
                            loop.fv, st, sx, status, stop_var, counts, lo, hi)
        if code != 0:
            return None
        if progress is not None:
            progress(total * hi / N, total)
    return status, stop_var, counts
