"""`continue_periodic`: pseudo-arclength continuation of a family of periodic orbits by collocation."""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from f4bif.continuation.arclength import (
    Accepted,
    Detected,
    ParameterBounds,
    Rejected,
    StepControl,
    StepProgress,
    Stop,
    Tracer,
    trace,
)
from f4bif.continuation.system import ODESystem
from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.collocation import Collocation, Mesh
from f4bif.periodic.condensed import CompiledCondensedLU
from f4bif.periodic.detect import (
    is_bp,
    is_ns,
    is_pd,
    locate_root,
    ns_angle,
    psi_bp,
    test_functions,
)
from f4bif.periodic.floquet import floquet_multipliers, is_stable
from f4bif.periodic.hopf_start import (
    HopfStart,
    OrbitStart,
    hopf_from_special_point,
    hopf_profile,
)
from f4bif.periodic.mesh import adapted_mesh, remesh
from f4bif.periodic.options import PeriodicOptions
from f4bif.periodic.switching import BPStart, PDStart
from f4bif.results import PeriodicBranch, PointStatus, PointType, SpecialPoint

log = logging.getLogger(__name__)


class LongPeriodWarning(UserWarning):
    """The period of a family grows steadily past `PeriodicOptions.period_growth` times its first one."""


CHORD_MAX_ITER = 12  # chord iterations of a corrector step before it turns to Newton's method
GROWTH_STEPS = 5    # steps of steady period growth before `LongPeriodWarning`

# What a corrector step on the collocation system raises when it fails: ValueError (the model asked
# outside its tables, i.e. DataError; numpy's LinAlgError from a singular interval block or eigenvalue
# problem), ArithmeticError (FloatingPointError: a non-finite or diverging Newton step; overflow in the
# model), RuntimeError (SuperLU's "Factor is exactly singular"; Newton not converged within
# newton_max_iter; the tangent turning more than max_turn_deg). The step is then refused.
STEP_ERRORS = (ValueError, ArithmeticError, RuntimeError)


@dataclass
class _Point:
    """One converged orbit with everything the next step and the output need."""

    y: np.ndarray
    t: np.ndarray                     # unit tangent (weighted norm)
    mesh: Mesh
    mu: np.ndarray
    mu_err: float
    psi: dict = field(default_factory=dict)
    s: float = 0.0
    niter: int = 0
    zero_amplitude: bool = False      # a start at a bifurcation (Hopf, PD, BP): no detection on the first step
    uref: np.ndarray | None = None    # the phase reference of the step that reached this orbit
    det: tuple | None = None          # (sign, log|det|) of the extended Jacobian (only when BP is detected)

    def tests(self, detect) -> dict:
        """The test functions of the types in `detect` at this orbit."""
        return test_functions(self.mu, self.t[-1], detect, self.det)


class _Engine:
    """Corrector, tangent and Floquet computations on one mesh (rebuilt when the mesh changes)."""

    def __init__(self, rhs: BatchedRHS, mesh: Mesh, free: int, par0: np.ndarray, opts: PeriodicOptions):
        self.rhs, self.free, self.par0, self.opts = rhs, free, par0, opts
        self.set_mesh(mesh)

    def set_mesh(self, mesh: Mesh) -> None:
        self.mesh = mesh
        self._chord = None                # the factors of the last orbit computed on this mesh
        self.col = Collocation(self.rhs, mesh, self.free)
        n = self.rhs.n
        wT, wp = self.opts.weights
        self.W = np.concatenate([np.repeat(mesh.node_weights(), n), [wT * wT, wp * wp]])

    def norm(self, v: np.ndarray) -> float:
        return float(np.sqrt(np.sum(self.W * v * v)))

    def correct(self, y_pred, y_prev, t_prev, ds, Uref):
        """Newton on (collocation, periodicity, phase, arclength) -> (y, lu, niter) or raises."""
        col, opts = self.col, self.opts
        g = col.phase_gradient(Uref)
        wt = self.W * t_prev
        y = y_pred.copy()
        fjac = col.compiled_newton()
        if fjac is not None:              # a compiled system: the whole loop in one compiled call
            return self._correct_compiled(fjac, y, y_prev, wt, ds, Uref, g)
        chord = 0
        if self._chord is not None and col.fused_kernel() is None:
            # chord iterations on the factors of the last orbit computed on this mesh; once converged, one
            # Newton iteration linearises at the solution (multipliers, tangent); counted as one iteration
            yc = y.copy()
            try:
                ok = self._chord_iterations(self._chord, yc, y_prev, wt, ds, Uref, g)
            except STEP_ERRORS:           # the chord left the model's range: Newton's method from the start
                ok = False
            if ok:
                y, chord = yc, 1
        if col.compiled_iterations():     # the system's f and Jacobians, then one compiled call per iteration
            free, rhs = self.free, self.rhs
            y, lu, it = self._correct_compiled(lambda X, par: rhs.f_jac(X, par, free), y, y_prev, wt, ds, Uref, g,
                                               count=False)
        else:
            y, lu, it = self._newton(y, y_prev, wt, ds, Uref, g)
        self._chord = lu
        return y, lu, it + chord

    def _chord_iterations(self, lu, y, y_prev, wt, ds, Uref, g) -> bool:
        """Chord iterations on the factorisation `lu` (same mesh) until a step is <= newton_tol (y updated in
        place; True), given up (False) when a step is not finite or not below half the one before, or after
        CHORD_MAX_ITER."""
        col, opts = self.col, self.opts
        if isinstance(lu, CompiledCondensedLU):
            c = np.ascontiguousarray
            ok, _ = lu.chord(self.rhs.f, y, c(y_prev, dtype=float), c(wt, dtype=float), float(ds), self.par0,
                             self.free, c(Uref, dtype=float), g, col.D, col.L, col._h, opts.newton_tol,
                             CHORD_MAX_ITER)
            return ok
        prev = np.inf
        for _ in range(CHORD_MAX_ITER):
            r = col.residual(y, self.par0, Uref)
            dy = lu.solve(np.append(r, np.dot(wt, y - y_prev) - ds))
            if not np.all(np.isfinite(dy)):
                return False
            y -= dy
            step = float(np.max(np.abs(dy)))
            if step <= opts.newton_tol:
                return True
            if not step < 0.5 * prev:
                return False
            prev = step
        return False

    def _newton(self, y, y_prev, wt, ds, Uref, g):
        """Newton's method on the numpy path (`Collocation.condensed`) -> (y, lu, niter) or raises."""
        col, opts = self.col, self.opts
        prev_step = None
        step = np.inf
        for it in range(1, opts.newton_max_iter + 1):
            r, lu = col.condensed(y, self.par0, Uref, g, wt)
            r_arc = np.dot(wt, y - y_prev) - ds
            dy = lu.solve(np.append(r, r_arc))
            if not np.all(np.isfinite(dy)):
                raise FloatingPointError("Newton step is not finite")
            y = y - dy
            step = float(np.max(np.abs(dy)))
            if step <= opts.newton_tol and float(np.max(np.abs(r))) <= max(opts.residual_tol, 1e3 * step):
                return y, lu, it
            # quadratic convergence: the error left after a small step is about step^3 / prev_step^2;
            # the Jacobian (multipliers, tangent) is then from a point within `step` of the solution
            if prev_step is not None and step <= 1e2 * opts.newton_tol and step < 1e-2 * prev_step \
                    and step ** 3 <= opts.newton_tol * prev_step ** 2:
                return y, lu, it
            prev_step = step
            if step > 1e6 * (1.0 + float(np.max(np.abs(y)))):
                raise FloatingPointError("Newton iteration diverged")
        raise RuntimeError(f"Newton did not converge in {opts.newton_max_iter} iterations "
                           f"(last step {step:.2e})")

    def _correct_compiled(self, fjac, y, y_prev, wt, ds, Uref, g, count=True):
        """`correct` in compiled code (`kernels._newton`, or its iterations `kernels.newton_iteration` where
        fjac is a Python callable: the same arithmetic and tests); `count`: add the iterations to the
        right-hand side's call count (a Python fjac counts its own calls)."""
        from f4bif.periodic import kernels  # deferred: numba, imported when an orbit is first computed

        col, opts = self.col, self.opts
        c = np.ascontiguousarray
        code, it, step, lu = CompiledCondensedLU.newton(
            fjac, y, c(y_prev, dtype=float), c(wt, dtype=float), ds, c(self.par0, dtype=float), self.free,
            c(Uref, dtype=float), c(g, dtype=float), col.D, col.L, col._h, col.mesh.ncol, opts.newton_tol,
            opts.residual_tol, opts.newton_max_iter)
        if count:
            self.rhs.n_calls += it
        if code == kernels.NEWTON_CONVERGED:
            return y, lu, it
        if code == kernels.NEWTON_SINGULAR:
            raise RuntimeError("condensed collocation matrix is exactly singular")
        if code == kernels.NEWTON_NONFINITE:
            raise FloatingPointError("Newton step is not finite")
        if code == kernels.NEWTON_DIVERGED:
            raise FloatingPointError("Newton iteration diverged")
        raise RuntimeError(f"Newton did not converge in {opts.newton_max_iter} iterations (last step {step:.2e})")

    def point(self, y, lu, s, niter, zero=False) -> _Point:
        t = lu.solve(np.append(np.zeros(self.col.size - 1), 1.0))
        t = t / self.norm(t)
        mu, err = floquet_multipliers(phis=lu.transfer)
        det = lu.slogdet() if PointType.BP in self.opts.detect else None
        return _Point(y, t, self.mesh, mu, err, {}, s, niter, zero, det=det)


def _orbit_start(eng: _Engine, start: OrbitStart, direction: int):
    """Correct an explicit orbit at fixed parameter and take the tangent with the parameter increasing."""
    col, n = eng.col, eng.rhs.n
    times = np.mod(np.asarray(start.times, dtype=float), 1.0)
    states = np.asarray(start.states, dtype=float)
    if states.ndim != 2 or states.shape[1] != n or states.shape[0] != times.size:
        raise ValueError(f"orbit start: states must be (len(times), {n}), got {states.shape}")
    order = np.argsort(times)
    tn = eng.mesh.node_times()
    U = np.stack([np.interp(tn, times[order], states[order, c], period=1.0) for c in range(n)], axis=1)
    y0 = col.join(U, float(start.period), float(start.par[eng.free]))
    ep = np.zeros(col.size)
    ep[-1] = 1.0
    y, lu, it = eng.correct(y0, y0, ep, 0.0, U)
    pt = eng.point(y, lu, 0.0, it)
    if pt.t[-1] * direction < 0:
        pt.t = -pt.t
    return pt


def _start_point(eng: _Engine, system, start: HopfStart, direction: int):
    col = eng.col
    x0, T0, phi = hopf_profile(system, start, eng.mesh.node_times())
    U0 = np.repeat(x0[None, :], eng.mesh.n_nodes, axis=0)
    y0 = col.join(U0, T0, float(start.par[eng.free]))
    t0 = np.concatenate([direction * phi.ravel(), [0.0, 0.0]])
    t0 = t0 / eng.norm(t0)
    _, _, blk = col.jacobian(y0, eng.par0, U0)
    mu, err = floquet_multipliers(blk)
    return _Point(y0, t0, eng.mesh, mu, err, {}, 0.0, 0, True)


def _pd_point(eng: _Engine, start: PDStart | BPStart, direction: int):
    """The doubled period-1 orbit and the tangent of the period-doubled family (Floquet function); or the
    orbit at a branch point and the direction of the other family (null vector of the extended Jacobian)."""
    col = eng.col
    y0 = col.join(start.U, start.period, float(start.par[eng.free]))
    d_end = [start.d_period, start.d_par] if isinstance(start, BPStart) else [0.0, 0.0]
    t0 = direction * np.concatenate([start.direction.ravel(), d_end])
    t0 = t0 / eng.norm(t0)
    _, _, blk = col.jacobian(y0, eng.par0, start.U)
    mu, err = floquet_multipliers(blk)
    return _Point(y0, t0, eng.mesh, mu, err, {}, 0.0, 0, True)


def continue_periodic(system: ODESystem, start, free, options: PeriodicOptions | None = None,
                      par: np.ndarray | None = None, branch_id: str = "P0", source: str = "",
                      label: str | None = None, progress: StepProgress | None = None) -> PeriodicBranch:
    """Continue the periodic orbits of `system` in the parameter `free` (name or index).

    `start` is a `HopfStart`, an HB `SpecialPoint` (then `par`, the full parameter vector, is needed
    unless `sp.data['par']` holds it), an `OrbitStart`, a `PDStart` (`switching.pd_start`: the
    period-doubled family at a PD point; its mesh replaces NTST/NCOL of the options) or a `BPStart`
    (`switching.bp_start`: the other family through a BP of cycles, `direction` choosing its side; its
    mesh likewise). Returns a
    `PeriodicBranch` (internal units); a numerical failure ends the branch with `stop_reason`, bad input
    raises ValueError. The steps are those of `f4bif.continuation.arclength.trace` with `OrbitTracer`;
    `progress(done, max_steps)` is called after every orbit. A KeyboardInterrupt propagates with the
    attribute `partial`: the family of the orbits so far (stop reason "interrupted"), or None.
    """
    opts = PeriodicOptions() if options is None else options
    ifree, start, par0 = _checked_start(system, start, free, par)
    p_start = float(par0[ifree])
    if not opts.p_min <= p_start <= opts.p_max:
        name = system.par_names[ifree]
        raise ValueError(f"the start ({system.shown(name, p_start)}) lies outside [p_min, p_max] = "
                         f"[{system.shown_value(name, opts.p_min)}, {system.shown_value(name, opts.p_max)}]")
    if opts.check_jacobian:
        x_start = start.x if isinstance(start, HopfStart) else (
            np.asarray(start.states, float)[0] if isinstance(start, OrbitStart) else np.asarray(start.U)[0])
        system.check_jacobians(x_start, par0, [ifree])
    t_start = time.perf_counter()
    rhs = BatchedRHS(system)
    eng, first = _first_orbit(system, rhs, start, ifree, par0, opts)
    first.psi = first.tests(opts.detect)
    tracer = OrbitTracer(eng, system, opts)
    control = StepControl.of(opts, below_min="step size below ds_min ({ds_min:g}) after: {why}")
    try:
        run = trace(tracer, first, control, opts.max_steps, progress)
    except KeyboardInterrupt as err:
        err.partial = _partial_family(getattr(err, "partial", None), system, ifree, opts, branch_id, source,
                                      label, time.perf_counter() - t_start, rhs)
        raise
    pb = _assemble(run.points, run.found, system, ifree, opts, branch_id, source, label, run.stop_reason,
                   time.perf_counter() - t_start, rhs)
    pb.options["user_point_indices"] = tracer.user_indices
    if tracer.growth_note:
        pb.options["warnings"] = [tracer.growth_note]
    return pb


def _partial_family(run, system, ifree, opts, branch_id, source, label, runtime, rhs) -> PeriodicBranch | None:
    """The family of an interrupted `trace` (its points so far), or None where there is none to build."""
    if run is None or not run.points:
        return None
    n = len(run.points)
    found = [sp for sp in run.found if getattr(sp, "index", 0) < n]
    try:
        return _assemble(run.points, found, system, ifree, opts, branch_id, source, label, run.stop_reason,
                         runtime, rhs)
    except (ValueError, IndexError, TypeError):
        return None


def _checked_start(system: ODESystem, start, free, par):
    """(free index, start as HopfStart / OrbitStart / PDStart / BPStart, its parameter vector); ValueError or
    TypeError on bad input."""
    ifree = system.par_index(free)
    if not 0 <= ifree < system.npar:
        raise ValueError(f"free parameter index {ifree} out of range 0..{system.npar - 1}")
    if isinstance(start, SpecialPoint):
        if start.type != PointType.HB:
            raise ValueError(f"periodic orbits start at an HB point, not {start.type.value}")
        start = hopf_from_special_point(start, system, par)
    if not isinstance(start, (HopfStart, OrbitStart, PDStart, BPStart)):
        raise TypeError(f"start must be HopfStart, OrbitStart, PDStart, BPStart or an HB SpecialPoint, "
                        f"not {type(start).__name__}")
    par0 = np.array(start.par, dtype=float, copy=True)
    if par0.shape != (system.npar,):
        raise ValueError(f"parameter vector has shape {par0.shape}, system has npar = {system.npar}")
    if isinstance(start, HopfStart) and np.shape(start.x) != (system.n,):
        raise ValueError(f"Hopf point state has shape {np.shape(start.x)}, system has n = {system.n}")
    if not np.all(np.isfinite(par0)):
        raise ValueError(f"parameter vector is not finite: {par0.tolist()}")
    return ifree, start, par0


def _first_orbit(system, rhs: BatchedRHS, start, ifree: int, par0: np.ndarray, opts: PeriodicOptions):
    """The engine on the start's mesh (a PDStart's or BPStart's own, else uniform NTST x NCOL) and the
    first orbit."""
    if isinstance(start, (PDStart, BPStart)):
        eng = _Engine(rhs, start.mesh, ifree, par0, opts)
        return eng, _pd_point(eng, start, opts.direction)
    eng = _Engine(rhs, Mesh(np.linspace(0.0, 1.0, opts.ntst + 1), opts.ncol), ifree, par0, opts)
    if isinstance(start, HopfStart):
        return eng, _start_point(eng, system, start, opts.direction)
    return eng, _orbit_start(eng, start, opts.direction)


class OrbitTracer(Tracer):
    """The parts of `trace` for a family of periodic orbits on the engine `eng` (its mesh adapts).

    predict: the tangent step; the phase condition refers to the last orbit (to the predicted one after a
    zero-amplitude start). correct: Newton on the condensed collocation system, the tangent and the
    Floquet multipliers; refused when Newton fails or the model or a factorisation raises (STEP_ERRORS),
    or the tangent turns more than max_turn_deg. detect: LPC / PD / NS / BP located between the orbits,
    orbits at `user_points` inserted, the stop at a type of `stop_on`. limits: [p_min, p_max] (the end
    orbit located on the bound), period_max, a non-positive period. after_step: the mesh adapted every
    `adapt_mesh` steps.
    """

    def __init__(self, eng: _Engine, system: ODESystem, opts: PeriodicOptions):
        self.eng, self.system, self.opts = eng, system, opts
        self.pname = system.par_names[eng.free]
        self.user_indices: list[int] = []
        self.since_mesh = 0
        self.growth_note = ""
        self.limits = (ParameterBounds(opts.p_min, opts.p_max, lambda pt: pt.y[-1], self._on_bound,
                                       self._left_range, keep_outside=True),
                       self._period_stop)

    def predict(self, prev: _Point, ds: float):
        y_pred = prev.y + ds * prev.t
        return y_pred, self.eng.col.split(y_pred if prev.zero_amplitude else prev.y)[0]

    def correct(self, prev: _Point, prediction, ds: float):
        y_pred, Uref = prediction
        eng, opts = self.eng, self.opts
        try:
            y, lu, it = eng.correct(y_pred, prev.y, prev.t, ds, Uref)
            new = eng.point(y, lu, prev.s + ds, it)
            turn = np.degrees(np.arccos(np.clip(np.sum(eng.W * new.t * prev.t), -1.0, 1.0)))
            if turn > opts.max_turn_deg:
                raise RuntimeError(f"tangent turned {turn:.1f} deg (> max_turn_deg {opts.max_turn_deg:g})")
        except STEP_ERRORS as exc:
            return Rejected(f"{type(exc).__name__}: {exc}")
        new.uref = Uref
        new.psi = new.tests(opts.detect)
        return Accepted(new, it)

    def detect(self, prev: _Point, new: _Point, ds: float, index: int) -> Detected:
        eng, opts = self.eng, self.opts
        found = [] if prev.zero_amplitude else _detect(eng, prev, new, ds, new.uref, index, self.system, opts)
        inserted = []
        for v in sorted(opts.user_points, key=lambda v: abs(v - prev.y[-1])):
            if (prev.y[-1] - v) * (new.y[-1] - v) < 0:
                up = _end_at_bound(eng, prev, new, ds, new.uref, v, opts)
                if up is not None:
                    k = index + 1 + len(inserted)
                    self.user_indices.append(k)
                    inserted.append(up)
                    for sp in found:           # a special point beyond the inserted orbit now follows it
                        if (sp.parameter[self.pname] - v) * (prev.y[-1] - v) < 0:
                            sp.index = k
        hit = [sp for sp in found if sp.type in opts.stop_on]
        return Detected(found, inserted, self._stopped_at(hit[0]) if hit else None)

    def _stopped_at(self, sp: SpecialPoint) -> str:
        name = self.pname
        return f"stopped at {sp.type.value} ({self.system.shown(name, sp.parameter[name])})"

    def _on_bound(self, prev: _Point, new: _Point, ds: float, bound: float):
        return _end_at_bound(self.eng, prev, new, ds, new.uref, bound, self.opts)

    def _left_range(self, bound: float, last: _Point) -> str:
        name, o, sysm = self.pname, self.opts, self.system
        if sysm.display is None:
            return f"parameter left [{o.p_min:g}, {o.p_max:g}] (ends at {float(last.y[-1]):.6g})"
        (lo, unit), (hi, _), (pv, _) = (sysm.display(name, float(v)) for v in (o.p_min, o.p_max, last.y[-1]))
        return f"parameter left [{lo:g}, {hi:g}] {unit} (ends at {pv:.6g})".replace("  ", " ")

    def _period_stop(self, prev: _Point, new: _Point, ds: float) -> Stop | None:
        T_new = new.y[-2]
        if T_new > self.opts.period_max:
            end = _end_at_period(self.eng, prev, new, ds, new.uref, self.opts.period_max, self.opts)
            why = f"; {self.growth_note}" if self.growth_note else ""
            if end is not None:
                return Stop(f"period_max ({self.opts.period_max:g}) reached{why}", end)
            return Stop(f"period {T_new:.6g} exceeds period_max ({self.opts.period_max:g}){why}", new)
        if T_new <= 0:
            return Stop(f"period became non-positive ({T_new:.3g})", new)
        return None

    def after_step(self, points: list, ds: float) -> None:
        self._watch_period(points)
        self.since_mesh += 1
        if self.opts.adapt_mesh and self.since_mesh >= self.opts.adapt_mesh:
            self.since_mesh = 0
            _adapt(self.eng, points[-1])
        return None


    def short_of(self, points: list) -> str:
        """Where a run ending on max_steps ended, and the parameter bound ahead that it did not reach."""
        last = points[-1]
        up = last.t[-1] > 0
        bound = self.opts.p_max if up else self.opts.p_min
        if not np.isfinite(bound):
            return ""
        return (f": ends at {self.system.shown(self.pname, last.y[-1])}, short of {'p_max' if up else 'p_min'} "
                f"({self.system.shown_value(self.pname, bound)})")

    def _watch_period(self, points: list) -> None:
        """Warn once when the period has grown on each of the last GROWTH_STEPS steps past period_growth
        times the first orbit's."""
        if self.growth_note or len(points) <= GROWTH_STEPS:
            return
        T = [pt.y[-2] for pt in points[-GROWTH_STEPS - 1:]]
        T0 = points[0].y[-2]
        if T0 > 0 and T[-1] > self.opts.period_growth * T0 and all(b > a for a, b in zip(T, T[1:])):
            name = self.pname
            self.growth_note = (f"the period grew steadily from {T0:.6g} to {T[-1]:.6g} (more than "
                                f"{self.opts.period_growth:g} times) at {self.system.shown(name, points[-1].y[-1])}: "
                                f"the family may be heading for a homoclinic orbit (set period_max to stop there)")
            warnings.warn(self.growth_note, LongPeriodWarning, stacklevel=6)


class _Guess:
    """Starting points of the corrections at arclength s from `prev` on the way to `new` (a located orbit):
    the straight line between the nearest orbits already corrected on either side of s (the same
    arclength condition holds along it), or the tangent step from the nearest one where s lies beyond
    them all."""

    def __init__(self, prev: _Point, new: _Point, ds: float):
        self.t = prev.t
        self.known = [(0.0, prev.y), (float(ds), new.y)]

    def add(self, s: float, y: np.ndarray) -> None:
        self.known.append((float(s), y))

    def __call__(self, s: float) -> np.ndarray:
        lo = [(sk, yk) for sk, yk in self.known if sk < s]
        hi = [(sk, yk) for sk, yk in self.known if sk > s]
        if lo and hi:
            (sa, ya), (sb, yb) = max(lo, key=lambda q: q[0]), min(hi, key=lambda q: q[0])
            return ya + ((s - sa) / (sb - sa)) * (yb - ya)
        sk, yk = min(self.known, key=lambda q: abs(q[0] - s))
        return yk + (s - sk) * self.t


def _end_at(eng, prev: _Point, new: _Point, ds, Uref, target: float, opts, k: int):
    """The orbit between prev and new whose unknown y[k] equals `target` (k = -2: the period, k = -1: the
    free parameter), or None if not found."""
    guess = _Guess(prev, new, ds)

    def fun(s):
        try:
            y, lu, it = eng.correct(guess(s), prev.y, prev.t, s, Uref)
            pt = eng.point(y, lu, prev.s + s, it)
        except STEP_ERRORS:
            return np.nan, None
        guess.add(s, y)
        pt.psi = pt.tests(opts.detect)
        return pt.y[k] - target, pt
    f0, f1 = prev.y[k] - target, new.y[k] - target
    if not f0 * f1 < 0:
        return None
    s, pt, ok, _ = locate_root(fun, 0.0, ds, f0, f1, lambda q: q.y[k], opts.locate_tol, opts.locate_max_iter,
                               pa=prev, pb=new, ftol=1e-13 * (1.0 + abs(target)))
    return pt if ok and pt is not None and abs(pt.y[k] - target) <= 1e-6 * (1.0 + abs(target)) else None


def _end_at_period(eng, prev: _Point, new: _Point, ds, Uref, period: float, opts):
    """The orbit of period `period` between prev and new (None if not found)."""
    return _end_at(eng, prev, new, ds, Uref, period, opts, -2)


def _end_at_bound(eng, prev: _Point, new: _Point, ds, Uref, bound: float, opts):
    """The orbit where the free parameter equals `bound` between prev and new (None if not found)."""
    return _end_at(eng, prev, new, ds, Uref, bound, opts, -1)


def _adapt(eng: _Engine, pt: _Point) -> None:
    """Re-distribute the mesh on the orbit `pt` and carry it (and its tangent) onto the new mesh."""
    col = eng.col
    U, T, p = col.split(pt.y)
    new_mesh = adapted_mesh(eng.mesh, U)
    tU, tT, tp = col.split(pt.t)
    U2 = remesh(eng.mesh, U, new_mesh)
    tU2 = remesh(eng.mesh, tU, new_mesh)
    eng.set_mesh(new_mesh)
    pt.y = eng.col.join(U2, T, p)
    t = eng.col.join(tU2, tT, tp)
    pt.t = t / eng.norm(t)
    pt.mesh = new_mesh


def _detect(eng, prev: _Point, new: _Point, ds, Uref, index, system, opts) -> list[SpecialPoint]:
    """Locate every test function that changed sign between prev and new."""
    out = []
    for typ, f1 in new.psi.items():
        f0 = prev.psi.get(typ)
        if f0 is None or not (np.isfinite(f0) and np.isfinite(f1)) or f0 * f1 >= 0:
            continue
        # the BP determinant is scaled by the previous orbit's (its magnitude spans hundreds of decades)
        ref = prev.det[1] if typ == PointType.BP else None
        if typ == PointType.BP:
            f1 = psi_bp(new.det, ref)

        start = _Guess(prev, new, ds)

        def fun(s, typ=typ, ref=ref, guess=start):
            try:
                y, lu, it = eng.correct(guess(s), prev.y, prev.t, s, Uref)
                pt = eng.point(y, lu, prev.s + s, it)
            except STEP_ERRORS:
                return np.nan, None
            guess.add(s, y)
            return (psi_bp(pt.det, ref) if typ == PointType.BP else pt.tests({typ})[typ]), pt

        s, pt, ok, width = locate_root(fun, 0.0, ds, f0, f1, lambda q: q.y[-1], opts.locate_tol,
                                       opts.locate_max_iter, pa=prev, pb=new)
        if pt is None:
            pt, ok = new, False
        # a located zero must show the critical multiplier(s); one only bracketed is kept as such
        if ok and typ == PointType.PD and not is_pd(pt.mu, 1e-2):
            continue
        if ok and typ == PointType.NS and not is_ns(pt.mu, 1e-2):
            log.info("sign change of the NS test function at a neutral saddle: not a torus point")
            continue
        if ok and typ == PointType.BP and not is_bp(pt.mu, 1e-2):
            log.info("sign change of the BP determinant without a second multiplier at +1: not a branch point")
            continue
        sp = _special(eng, typ, pt, index, system, ok, width, s, prev.s)
        if typ == PointType.BP:
            # the tangent of the family just before the BP (at the BP the extended system is singular and
            # its solution for the tangent points along the other family)
            sp.data["tangent"] = prev.t.copy()
            sp.data["arclength_row"] = eng.W * prev.t
        out.append(sp)
    return out


def _orbit_summary(mesh: Mesh, y: np.ndarray, n: int):
    """Node values, and the maximum and minimum of each state over the collocation polynomial."""
    U = y[: mesh.n_nodes * n].reshape(mesh.n_nodes, n)
    fine = mesh.evaluate(U, np.linspace(0.0, 1.0, 4 * mesh.n_nodes, endpoint=False))
    return U, fine.max(axis=0), fine.min(axis=0)


def _special(eng, typ, pt: _Point, index, system, ok, width, s, s_prev) -> SpecialPoint:
    n = system.n
    U, smax, smin = _orbit_summary(pt.mesh, pt.y, n)
    data = {"period": float(pt.y[-2]), "multipliers": pt.mu.copy(), "state_max": smax, "state_min": smin,
            "profile": U.copy(), "mesh": pt.mesh.node_times(), "trivial_multiplier_error": pt.mu_err,
            "test_function": float(pt.tests({typ})[typ]),
            "par": eng.par0.copy(), "ncol": pt.mesh.ncol}
    data["par"][eng.free] = pt.y[-1]
    if typ == PointType.NS:
        data["ns_angle"] = ns_angle(pt.mu)
    return SpecialPoint(typ, index, {system.par_names[eng.free]: float(pt.y[-1])}, U[0].copy(),
                        PointStatus.LOCATED if ok else PointStatus.BRACKETED,
                        (s_prev, s_prev + s) if not ok else None, float(width), data)


def _assemble(points, specials, system, ifree, opts, branch_id, source, label, stop, elapsed, rhs):
    n = system.n
    N = len(points)
    M = points[0].mesh.n_nodes
    par = np.empty(N)
    per = np.empty(N)
    arc = np.empty(N)
    mesh = np.empty((N, M))
    prof = np.empty((N, M, n))
    smax = np.empty((N, n))
    smin = np.empty((N, n))
    mu = np.empty((N, n), dtype=complex)
    stab = np.empty(N, dtype=bool)
    err = np.empty(N)
    for k, pt in enumerate(points):
        U, mx, mn = _orbit_summary(pt.mesh, pt.y, n)
        par[k], per[k], arc[k] = pt.y[-1], pt.y[-2], pt.s
        mesh[k] = pt.mesh.node_times()
        prof[k], smax[k], smin[k] = U, mx, mn
        mu[k] = pt.mu
        stab[k] = is_stable(pt.mu, 0.0) and not pt.zero_amplitude
        err[k] = pt.mu_err
    o = opts.to_dict()
    o.update(elapsed_s=elapsed, rhs_calls=rhs.n_calls, newton_iterations=[p.niter for p in points])
    return PeriodicBranch(branch_id, system.par_names[ifree], tuple(system.state_names), par, per, arc,
                          mesh, prof, smax, smin, mu, stab, err, specials, source, label, stop, o)
