"""The closed-loop right-hand side of a simulation as one compiled call: programs, schedules, feedback,
actuators and the aircraft model, with the operations of `ControlSystem` and `Aircraft.f` in the same order.

`closed_loop(model, control_system, clamp)` packs a `ControlSystem` into two arrays and returns a
`ClosedLoop` (or None where something in it has no compiled form: a program of a kind other than those of
`programs` (constant, step, ramp, pulse, doublet, piecewise-linear table and sums of them), a schedule other
than `Schedule` with beyond='hold', a model without compiled kernels). Its `rhs(t, y,
engaged, out)` fills out with (f(x, u), actuator rates) of the state y = (x, actuator states) and
returns RHS_OK, RHS_CLAMPED (a state was outside its clamp range and evaluated on it) or RHS_GENERAL (the
tables were left: the Python chain does that evaluation and raises as it does).
"""

from __future__ import annotations

import math

import numpy as np

from f4bif.model import compiled_model
from f4bif.model.aircraft import Aircraft
from f4bif.model.layout import N_U, N_WORK
from f4bif.model.layout import (
    BATCH_ROWS, C_FCLAMP, C_FDYN, C_FFB, C_FPART, C_FSCHED, C_FSTATIC, C_FU0, C_HEAD, C_IDYN, C_IFB, C_IPART,
    C_ISCHED, C_ISTATIC, C_M, C_N, C_NDYN, C_NFB, C_NPART, C_NSCHED, C_NSTATIC, K_CONSTANT, K_DOUBLET, K_PULSE,
    K_RAMP, K_STEP, K_TABLE, N_CLAMPED, N_RHS, N_STEPS, RHS_CLAMPED, RHS_GENERAL, RHS_OK)
from f4bif.simulate import programs as P
from f4bif.simulate.feedback import CONDITION_OPS, ControlSystem

# the schedules with a compiled form: f4bif.tailoring.schedule.Schedule itself (not a subclass), by name
# (the engines of this layer do not import one another)
_SCHEDULE = ("f4bif.tailoring.schedule", "Schedule")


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
        elif type(p) is P.Table:
            out.append((K_TABLE, (p.times, p.values)))      # the data go after the fixed blocks (`pack`)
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
    tables = []                 # (index in cf of the part's first parameter, times, values)
    for name, prog in progs.programs.items():
        parts = _parts(prog)
        if parts is None:
            return None
        k = progs.names.index(name)
        for j, (kind, vals) in enumerate(parts):
            ci += [kind, k, int(j == 0), int(isinstance(prog, P.Sum))]
            if kind == K_TABLE:
                tables.append((len(cf), vals[0], vals[1]))
                vals = (0.0, float(len(vals[0])), 0.0, 0.0)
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
    for at, times, values in tables:           # each table's times, then its values
        cf[at] = float(len(cf))
        cf += [float(v) for v in times] + [float(v) for v in values]
    return np.array(ci, dtype=np.int64), np.array(cf, dtype=float)


class ClosedLoop:
    """The packed control system and model of one run; `rhs(t, y, engaged, out)` as the module says."""

    OK, CLAMPED, GENERAL = RHS_OK, RHS_CLAMPED, RHS_GENERAL

    def __init__(self, ci: np.ndarray, cf: np.ndarray, fm):
        self.ci, self.cf = ci, cf
        self.iv, self.fv = fm.iv, fm.fv
        n, m = int(ci[C_N]), int(ci[C_M])
        self.n, self.m = n, m
        self._u, self._ucmd, self._xc = np.empty(m), np.empty(m), np.empty(n)
        self._work = np.empty(N_WORK)
        self._rhs = compiled_model.kernels().closed_loop_rhs

    def __getstate__(self):
        # a compiled function does not pickle: another process (a Dask worker) finds its own
        return {k: v for k, v in self.__dict__.items() if k != "_rhs"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._rhs = compiled_model.kernels().closed_loop_rhs

    def rhs(self, t: float, y: np.ndarray, engaged: np.ndarray, out: np.ndarray) -> int:
        return self._rhs(t, y, engaged, self.ci, self.cf, self.iv, self.fv, out, self._u, self._ucmd, self._xc,
                         self._work)


def closed_loop(model, cs: ControlSystem, clamp=None) -> ClosedLoop | None:
    """The compiled closed loop of `model` (an `Aircraft` on its compiled backend) under `cs`, or None."""
    if not isinstance(model, Aircraft) or type(model).f is not Aircraft.f or not compiled_model.available():
        return None
    fm = model.compiled()
    if fm is None or len(cs.programs.names) != N_U or fm.n != len(cs.state_names):
        return None
    packed = pack(cs, fm.n, clamp)
    if packed is None:
        return None
    return ClosedLoop(packed[0], packed[1], fm)


BATCH_KERNELS = {"dopri5": "dopri5_batch", "dop853": "dop853_batch"}


def run_batch(loop: ClosedLoop, method: str, Y, eng, active, t_cur, cuts, opts, h_max, stop_lo, stop_hi, samples_t,
              samples, progress=None, span=(0.0, 1.0)):
    """The kernel of `method` (`BATCH_KERNELS`: `fast.dopri5_batch` or `fast.dop853_batch`) over all rows,
    BATCH_ROWS at a time, with the largest step h_max; `progress(done, total)` after each call
    (done: the span times the fraction of the trajectories finished). Returns (status, stop_var
    (state index, -1 where none), steps, evaluations of f (both: the most any trajectory took), stage
    evaluations clamped (all trajectories)), or None when a row left the tables (the arrays are then
    partly advanced: the caller starts again on the Python path)."""
    N = Y.shape[0]
    status = np.zeros(N, np.int64)
    stop_var = np.full(N, -1, np.int64)
    counts = np.zeros((N, 3), np.int64)
    st = np.zeros(0) if samples_t is None else np.ascontiguousarray(samples_t, float)
    sx = np.zeros((0, N, stop_lo.size)) if samples is None else samples
    cuts = np.ascontiguousarray(cuts, float)
    total = span[1] - span[0]
    kernel = getattr(compiled_model.kernels(), BATCH_KERNELS[method])
    for lo in range(0, N, BATCH_ROWS):
        hi = min(N, lo + BATCH_ROWS)
        code = kernel(Y, eng, active, t_cur, cuts, float(opts.rtol), float(opts.atol), float(opts.h0), float(h_max),
                      int(opts.max_steps), stop_lo, stop_hi, loop.ci, loop.cf, loop.iv, loop.fv, st, sx, status,
                      stop_var, counts, lo, hi)
        if code != 0:
            return None
        if progress is not None:
            progress(total * hi / N, total)
    return (status, stop_var, int(counts[:, N_STEPS].max(initial=0)), int(counts[:, N_RHS].max(initial=0)),
            int(counts[:, N_CLAMPED].sum()))
