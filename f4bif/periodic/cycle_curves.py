"""Two-parameter continuation of cycle bifurcations: LPC, PD and NS (torus) curves with their codim-2
points, and curves of orbits of a fixed period (a large one approximates a homoclinic orbit).

The defining systems are those of `bordered.CurveSystem`; the steps are those of
`f4bif.continuation.arclength.trace`, with Newton on the whole sparse system (collocation, periodicity,
phase, defining condition(s), pseudo-arclength) factorised by sparse LU. Codimension-2 points are zeros
of test functions along the curve, located by the secant/bisection of `detect.locate_root`:

    LPC curve: R1 (a third multiplier at +1), LPPD (a multiplier at -1), LPNS (a non-real pair on the
               unit circle), CPC (the fold's normal-form coefficient b = 0)
    PD curve:  R2 (a second multiplier at -1), LPPD (a second one at +1), PDNS (a pair on the circle),
               GPD (the flip's cubic coefficient c = 0)
    NS curve:  R1 (theta = 0), R2 (theta = pi), R3 (theta = 2 pi / 3), R4 (theta = pi / 2), LPNS (a
               multiplier at +1), PDNS (one at -1), NSNS (a second pair on the unit circle), CH (the real
               part of the NS coefficient d = 0)

with the multipliers of the curve's own bifurcation (and the trivial one) left out; b, c and Re d are
those of `normal_forms.cycle_normal_form` on the point's collocation orbit (a sign change through a pole
of the coefficient, e.g. where a resonance makes it unbounded, is not a zero and is not reported).
CPC, GPD and CH are detected only when `tests` names them (DEFAULT_TESTS leaves them out: each point then
costs a normal form). An NS curve ends at R1 and R2 (it goes on as the conjugate pair, retracing itself).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse.linalg import splu

from f4bif.continuation.arclength import Accepted, Detected, Rejected, StepControl, Stop, Tracer, trace
from f4bif.continuation.system import ODESystem
from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.bordered import CurveSystem
from f4bif.periodic.collocation import Mesh
from f4bif.periodic.continue_ import STEP_ERRORS
from f4bif.periodic.detect import is_ns, locate_root
from f4bif.periodic.floquet import floquet_multipliers
from f4bif.periodic.mesh import adapted_mesh, remesh
from f4bif.periodic.normal_forms import cycle_normal_form
from f4bif.periodic.options import PeriodicOptions
from f4bif.periodic.switching import _located_orbit
from f4bif.results import CURVE_KINDS, CycleCurve, PeriodicBranch, PointStatus, PointType, SpecialPoint

KINDS = {"LPC": "LPC curve", "PD": "PD curve", "NS": "NS curve", "T": "fixed-period curve"}
TESTS = {"LPC": ("R1", "LPPD", "LPNS", "CPC"), "PD": ("R2", "LPPD", "PDNS", "GPD"),
         "NS": ("R1", "R2", "R3", "R4", "LPNS", "PDNS", "NSNS", "CH"), "T": ()}
DEGENERATE = {"LPC": "CPC", "PD": "GPD", "NS": "CH"}   # the zero of the curve's normal-form coefficient
# the tests run unless `tests` says otherwise: all but CPC, GPD and CH, which cost a normal form at every
# point (on the F-4 about 0.3 s, some ten times a step's Newton) and are asked for by name
DEFAULT_TESTS = {k: tuple(t for t in v if t not in DEGENERATE.values()) for k, v in TESTS.items()}
POLE = 1e-2            # a located zero of b, c or Re d must be below POLE x its values at the bracket ends
ENDS_NS = ("R1", "R2")          # an NS curve ends there
# the points a curve may start from: its own bifurcation of a cycle family, or a codim-2 point on another
# curve that lies on it (R1 of an NS curve lies on an LPC curve, R2 on a PD curve)
STARTS = {"LPC": ("LPC", "R1", "LPPD", "LPNS"), "PD": ("PD", "R2", "LPPD", "PDNS"), "NS": ("NS",)}


@dataclass
class _Pt:
    z: np.ndarray
    t: np.ndarray
    mesh: Mesh
    mu: np.ndarray
    s: float = 0.0
    niter: int = 0
    vw: tuple | None = None
    psi: dict = field(default_factory=dict)


def _critical(kind: str, mu: np.ndarray, theta: float) -> np.ndarray:
    """The non-trivial multipliers other than those of the curve's own bifurcation."""
    rest = mu[1:]
    if kind == "LPC":
        drop = [int(np.argmin(np.abs(rest - 1.0)))]
    elif kind == "PD":
        drop = [int(np.argmin(np.abs(rest + 1.0)))]
    elif kind == "NS":
        lam = np.exp(1j * theta)
        k1 = int(np.argmin(np.abs(rest - lam)))
        d2 = np.abs(rest - np.conj(lam))
        d2[k1] = np.inf
        drop = [k1, int(np.argmin(d2))]
    else:
        drop = []
    return np.delete(rest, drop)


def unstable_counts(curve: CycleCurve, tol: float = 1e-6) -> np.ndarray:
    """Per point of `curve`: the multipliers outside the unit circle (|mu| > 1 + tol) besides the trivial
    one and those of the curve's own bifurcation (none left out on a fixed-period curve)."""
    kind = CURVE_KINDS.get(curve.kind, "T")
    th = np.asarray(curve.theta, float)
    return np.array([int(np.sum(np.abs(_critical(kind, np.asarray(mu), float(t))) > 1.0 + tol))
                     for mu, t in zip(curve.multipliers, th)], dtype=np.int64)


def _bounded(factors) -> float:
    f = np.asarray(factors, dtype=complex)
    return float(np.real(np.prod(f / np.maximum(1.0, np.abs(f))))) if f.size else 1.0


def _pairs(m) -> float:
    if m.size < 2:
        return 1.0
    i, j = np.triu_indices(m.size, 1)
    return _bounded(m[i] * m[j] - 1.0)


def test_values(kind: str, mu: np.ndarray, theta: float, tests) -> dict:
    """The codim-2 test functions `tests` of a curve of `kind` at one point."""
    rest = _critical(kind, mu, theta)
    out = {}
    for name in tests:
        if name == "R1":
            out[name] = theta if kind == "NS" else _bounded(rest - 1.0)
        elif name == "R2":
            out[name] = theta - math.pi if kind == "NS" else _bounded(rest + 1.0)
        elif name == "R3":
            out[name] = theta - 2.0 * math.pi / 3.0
        elif name == "R4":
            out[name] = theta - math.pi / 2.0
        elif name == "LPPD":
            out[name] = _bounded(rest + 1.0) if kind == "LPC" else _bounded(rest - 1.0)
        elif name == "LPNS":
            out[name] = _pairs(rest) if kind == "LPC" else _bounded(rest - 1.0)
        elif name == "PDNS":
            out[name] = _pairs(rest) if kind == "PD" else _bounded(rest + 1.0)
        elif name == "NSNS":
            out[name] = _pairs(rest)
    return out


def point_tests(cs: CurveSystem, z: np.ndarray, mu: np.ndarray, tests) -> dict:
    """All test functions `tests` of the curve system `cs` at its point z (multipliers `mu`): those of
    `test_values`, and the normal-form coefficient (CPC, GPD, CH; NaN where it cannot be computed)."""
    out = test_values(cs.kind, mu, cs.theta(z), tests)
    name = DEGENERATE.get(cs.kind)
    if name in tests:
        U, T, _, _, th = cs.split(z)
        try:
            nf = cycle_normal_form(cs.rhs.system, U, T, cs.par(z), cs.kind, mesh=cs.mesh, rhs=cs.rhs,
                                   theta=th if cs.kind == "NS" else None)
            out[name] = float(nf.coefficient)
        except (np.linalg.LinAlgError, ValueError, ArithmeticError):
            out[name] = math.nan
    return out


def _genuine(name: str, kind: str, mu: np.ndarray, theta: float) -> bool:
    """A located zero of a pair product must show a non-real pair on the unit circle (not a neutral saddle)."""
    if (name == "LPNS" and kind == "LPC") or (name == "PDNS" and kind == "PD") or name == "NSNS":
        rest = _critical(kind, mu, theta)
        return is_ns(np.concatenate([[1.0], rest]), 1e-2)
    return True


class _Engine:
    """Newton, tangent and multipliers of one curve system (the mesh may change)."""

    def __init__(self, cs: CurveSystem, opts: PeriodicOptions, theta_weight: float):
        self.cs, self.opts, self.theta_weight = cs, opts, theta_weight
        self._weights()

    def _weights(self) -> None:
        cs = self.cs
        wT, wp = self.opts.weights
        w = [np.repeat(cs.mesh.node_weights(), cs.n), [wT * wT, wp * wp, wp * wp]]
        if cs.kind == "NS":
            w.append([self.theta_weight ** 2])
        self.W = np.concatenate(w)

    def norm(self, v) -> float:
        return float(np.sqrt(np.sum(self.W * v * v)))

    def correct(self, z_pred, z_prev, t_prev, ds, Uref, arc_row=None):
        cs, opts = self.cs, self.opts
        gph = cs.col.phase_gradient(Uref)
        row = self.W * t_prev if arc_row is None else arc_row
        z = z_pred.copy()
        prev_step = None
        for it in range(1, opts.newton_max_iter + 1):
            r, J, blk, vw = cs.linearise(z, Uref, gph, arc_row=row)
            F = np.append(r, np.dot(row, z - z_prev) - ds)
            lu = splu(J)
            dz = lu.solve(F)
            if not np.all(np.isfinite(dz)):
                raise FloatingPointError("Newton step is not finite")
            z = z - dz
            step = float(np.max(np.abs(dz)))
            if step <= opts.newton_tol and float(np.max(np.abs(r))) <= max(opts.residual_tol, 1e3 * step):
                return z, lu, blk, vw, it
            if prev_step is not None and step <= 1e2 * opts.newton_tol and step < 1e-2 * prev_step \
                    and step ** 3 <= opts.newton_tol * prev_step ** 2:
                return z, lu, blk, vw, it
            prev_step = step
            if step > 1e6 * (1.0 + float(np.max(np.abs(z)))):
                raise FloatingPointError("Newton iteration diverged")
        raise RuntimeError(f"Newton did not converge in {opts.newton_max_iter} iterations (last step {step:.2e})")

    def point(self, z, lu, blk, vw, s, niter, t_prev) -> _Pt:
        e = np.zeros(z.size)
        e[-1] = 1.0
        t = lu.solve(e)
        t = t / self.norm(t)
        if np.sum(self.W * t * t_prev) < 0:
            t = -t
        mu, _ = floquet_multipliers(blk)
        return _Pt(z, t, self.cs.mesh, mu, s, niter, vw)


class CurveTracer(Tracer):
    """The parts of `trace` for a curve of cycle bifurcations (see the module docstring)."""

    def __init__(self, eng: _Engine, system: ODESystem, opts: PeriodicOptions, p2_range, tests, user_points):
        self.eng, self.system, self.opts, self.tests = eng, system, opts, tuple(tests)
        cs = eng.cs
        self.names = (system.par_names[cs.ia], system.par_names[cs.ib])
        self.ka, self.kb = cs.nU + 1, cs.nU + 2
        self.bounds = ((self.ka, opts.p_min, opts.p_max, self.names[0]),
                       (self.kb, float(p2_range[0]), float(p2_range[1]), self.names[1]))
        self.user_points = user_points
        self.since_mesh = 0
        self.limits = (self._bounds_stop,)

    def predict(self, prev: _Pt, ds: float):
        return prev.z + ds * prev.t, self.eng.cs.split(prev.z)[0]

    def _solve_at(self, prev: _Pt, s: float, Uref):
        eng = self.eng
        z, lu, blk, vw, it = eng.correct(prev.z + s * prev.t, prev.z, prev.t, s, Uref)
        pt = eng.point(z, lu, blk, vw, prev.s + s, it, prev.t)
        pt.psi = point_tests(eng.cs, z, pt.mu, self.tests)
        return pt

    def correct(self, prev: _Pt, prediction, ds: float):
        _, Uref = prediction
        try:
            new = self._solve_at(prev, ds, Uref)
        except STEP_ERRORS as err:
            return Rejected(str(err))
        turn = math.degrees(math.acos(float(np.clip(np.sum(self.eng.W * new.t * prev.t), -1.0, 1.0))))
        if turn > self.opts.max_turn_deg:
            return Rejected(f"tangent turned {turn:.1f} deg")
        T = self.eng.cs.split(new.z)[1]
        if not T > 0:
            return Rejected(f"period became non-positive ({T:.3g})")
        return Accepted(new, new.niter)

    def detect(self, prev: _Pt, new: _Pt, ds: float, index: int) -> Detected:
        cs = self.eng.cs
        Uref = cs.split(prev.z)[0]
        found, stop, end = [], None, None
        for name, f1 in new.psi.items():
            f0 = prev.psi.get(name)
            if f0 is None or not (np.isfinite(f0) and np.isfinite(f1)) or f0 * f1 >= 0:
                continue
            if name in ("R1", "R2", "R3", "R4") and cs.kind == "NS" and abs(f1 - f0) > 1.0:
                continue                                 # theta jumped (a branch switch), not a crossing

            def fun(s, name=name):
                try:
                    pt = self._solve_at(prev, s, Uref)
                except STEP_ERRORS:
                    return np.nan, None
                return pt.psi[name], pt

            s, pt, ok, width = locate_root(fun, 0.0, ds, f0, f1, lambda q: q.z[self.ka], self.opts.locate_tol,
                                           self.opts.locate_max_iter, pa=prev, pb=new)
            if pt is None:
                pt, ok = new, False
            if ok and not _genuine(name, cs.kind, pt.mu, cs.theta(pt.z)):
                continue
            if name == DEGENERATE.get(cs.kind) and not abs(pt.psi.get(name, math.nan)) <= POLE * max(abs(f0), abs(f1)):
                continue                                 # a pole of the coefficient, not a zero
            found.append(self._special(PointType(name), pt, index, ok, width, s, prev.s))
            if cs.kind == "NS" and name in ENDS_NS and stop is None:
                stop = f"{name} reached (the NS curve ends; theta = {cs.theta(pt.z):.6g})"
                end = pt if ok else None
        found += self._users(prev, new, ds, index, Uref)
        if end is not None:                   # the curve ends on the located point, not beyond it
            return Detected(found=found, inserted=[end], stop=stop, keep_new=False)
        return Detected(found=found, stop=stop)

    def _users(self, prev, new, ds, index, Uref) -> list:
        out = []
        for k, name, v in self.user_points:
            f0, f1 = prev.z[k] - v, new.z[k] - v
            if not f0 * f1 < 0:
                continue
            pt = self._on_value(prev, new, ds, k, v)
            if pt is not None:
                sp = self._special(PointType.UZ, pt, index, True, 0.0, 0.0, prev.s)
                sp.data["label"] = f"{name} = {v:g}"
                out.append(sp)
        return out

    def _on_value(self, prev, new, ds, k, target):
        Uref = self.eng.cs.split(prev.z)[0]

        def fun(s):
            try:
                pt = self._solve_at(prev, s, Uref)
            except STEP_ERRORS:
                return np.nan, None
            return pt.z[k] - target, pt
        f0, f1 = prev.z[k] - target, new.z[k] - target
        s, pt, ok, _ = locate_root(fun, 0.0, ds, f0, f1, lambda q: q.z[k], self.opts.locate_tol,
                                   self.opts.locate_max_iter, pa=prev, pb=new)
        return pt if ok and pt is not None and abs(pt.z[k] - target) <= 1e-6 * (1.0 + abs(target)) else None

    def _bounds_stop(self, prev, new, ds):
        for k, lo, hi, name in self.bounds:
            v = new.z[k]
            bound = hi if v > hi else (lo if v < lo else None)
            if bound is None:
                continue
            end = self._on_value(prev, new, ds, k, bound)
            return Stop(f"{self.system.shown(name, bound)} reached" if end is not None
                        else f"{name} left [{lo:g}, {hi:g}]", end if end is not None else new)
        T = self.eng.cs.split(new.z)[1]
        if T > self.opts.period_max:
            end = self._on_value(prev, new, ds, self.eng.cs.nU, self.opts.period_max)
            return Stop(f"period_max ({self.opts.period_max:g}) reached", end if end is not None else new)
        return None

    def store(self, points: list, point: _Pt) -> None:
        points.append(point)
        if point.vw is not None:
            self.eng.cs.set_borders(*point.vw)
            self.eng.cs.set_q(point.z)

    def after_step(self, points: list, ds: float):
        self.since_mesh += 1
        if self.opts.adapt_mesh and self.since_mesh >= self.opts.adapt_mesh:
            self.since_mesh = 0
            _adapt(self.eng, points[-1])
        return None

    def _special(self, typ, pt: _Pt, index, ok, width, s, s_prev) -> SpecialPoint:
        cs = self.eng.cs
        U, T, pa, pb, th = cs.split(pt.z)
        fine = pt.mesh.evaluate(U, np.linspace(0.0, 1.0, 4 * pt.mesh.n_nodes, endpoint=False))
        data = {"period": T, "multipliers": pt.mu.copy(), "state_max": fine.max(axis=0),
                "state_min": fine.min(axis=0), "profile": U.copy(), "mesh": pt.mesh.node_times(),
                "par": cs.par(pt.z), "ncol": pt.mesh.ncol, "curve": KINDS[cs.kind]}
        if cs.kind == "NS":
            data["ns_angle"] = th
        if typ.value in pt.psi:
            data["test_function"] = float(pt.psi[typ.value])
        return SpecialPoint(typ, int(index), {self.names[0]: pa, self.names[1]: pb}, U[0].copy(),
                            PointStatus.LOCATED if ok else PointStatus.BRACKETED,
                            None if ok else (s_prev, s_prev + s), float(width), data)


def _adapt(eng: _Engine, pt: _Pt) -> None:
    """Re-distribute the mesh on the point `pt`, carry it and its tangent over, and renew the borders."""
    cs = eng.cs
    nU = cs.nU
    U = pt.z[:nU].reshape(-1, cs.n)
    new_mesh = adapted_mesh(cs.mesh, U)
    U2 = remesh(cs.mesh, U, new_mesh)
    tU2 = remesh(cs.mesh, pt.t[:nU].reshape(-1, cs.n), new_mesh)
    old, z_old, t_old = cs.mesh, pt.z, pt.t
    cs.set_mesh(new_mesh)
    eng._weights()
    pt.z = np.concatenate([U2.ravel(), pt.z[nU:]])
    t = np.concatenate([tU2.ravel(), pt.t[nU:]])
    pt.t = t / eng.norm(t)
    pt.mesh = new_mesh
    if cs.kind != "T":
        try:
            cs.init_borders(pt.z)
        except STEP_ERRORS:                    # keep the old mesh if the new one cannot be factorised
            cs.set_mesh(old)
            eng._weights()
            pt.z, pt.t, pt.mesh = z_old, t_old, old
            cs.init_borders(pt.z)


def _start(system, start, par, free: tuple, kind: str):
    """(mesh, U, T, full par, theta) of the start orbit: a located special point of `continue_periodic`
    (LPC, PD, NS; any for a fixed-period curve) or a (PeriodicBranch, index) pair with `par`."""
    if isinstance(start, SpecialPoint):
        need = STARTS.get(kind)
        if need is not None and start.type.value not in need:
            raise ValueError(f"a {KINDS[kind]} starts at a located {' or '.join(need)} point, not {start.type.value}")
        mesh, U, T, full = _located_orbit(start, ("profile", "mesh", "period", "par"))
        theta = start.data.get("ns_angle") if kind == "NS" else None
        if kind == "NS" and theta is None:
            raise ValueError("the NS point lacks data['ns_angle']")
        return mesh, U, T, full, theta
    if isinstance(start, tuple) and len(start) == 2 and isinstance(start[0], PeriodicBranch):
        pb, k = start
        if kind != "T":
            raise ValueError(f"a {KINDS[kind]} starts at a located special point, not at a branch point")
        if par is None:
            raise ValueError("a start on a periodic branch needs `par` (the full parameter vector)")
        k = int(k) % pb.n_points
        ncol = int(pb.options.get("ncol", 4))
        tn = np.asarray(pb.mesh[k], float)
        full = np.array(par, dtype=float, copy=True)
        full[system.par_index(pb.parameter_name)] = pb.parameter[k]
        return Mesh(tn[::ncol].copy(), ncol), np.asarray(pb.profiles[k], float), float(pb.period[k]), full, None
    raise TypeError(f"start must be a located SpecialPoint of continue_periodic or (PeriodicBranch, index), "
                    f"not {type(start).__name__}")


def _continue(system: ODESystem, start, free, kind: str, options, *, par=None, directions=(+1, -1),
              p2_range=(-math.inf, math.inf), tests=None, branch_id=None, theta_weight=1.0,
              user_points=(), ntst=None, progress=None) -> CycleCurve:
    opts = PeriodicOptions() if options is None else options
    if len(free) != 2:
        raise ValueError(f"a two-parameter curve needs two free parameters, got {free!r}")
    ia, ib = system.par_index(free[0]), system.par_index(free[1])
    if ia == ib:
        raise ValueError(f"the two free parameters must differ (got {free!r})")
    tests = DEFAULT_TESTS[kind] if tests is None else tuple(tests)
    unknown = set(tests) - set(TESTS[kind])
    if unknown:
        raise ValueError(f"`tests`: {sorted(unknown)} are not detected on a {KINDS[kind]}; use any of "
                         f"{list(TESTS[kind])}")
    lo, hi = float(p2_range[0]), float(p2_range[1])
    if not lo < hi:
        raise ValueError(f"`p2_range` ({lo}, {hi}) must have lo < hi")
    mesh, U, T, full, theta = _start(system, start, par, free, kind)
    if ntst is not None and int(ntst) != mesh.ntst:
        new = adapted_mesh(mesh, U, int(ntst))
        U, mesh = remesh(mesh, U, new), new
    for i, (a, b) in ((ia, (opts.p_min, opts.p_max)), (ib, (lo, hi))):
        if not a <= full[i] <= b:
            name = system.par_names[i]
            raise ValueError(f"the start ({system.shown(name, full[i])}) lies outside its range "
                             f"[{system.shown_value(name, a)}, {system.shown_value(name, b)}]")
    if opts.check_jacobian:
        system.check_jacobians(U[0], full, [ia, ib])
    t0 = time.perf_counter()
    rhs = BatchedRHS(system)
    names = (system.par_names[ia], system.par_names[ib])
    parts = []
    bid = branch_id or f"{kind}0"
    try:
        for d in directions:
            cs = CurveSystem(rhs, mesh, ia, ib, full, kind, period0=T if kind == "T" else None)
            eng = _Engine(cs, opts, theta_weight)
            z0 = cs.join(U, T, full[ia], full[ib], theta)
            users = [(cs.nU + 1, names[0], float(v)) for v in opts.user_points] + \
                    [(cs.nU + 2, names[1], float(v)) for v in user_points]
            tracer = CurveTracer(eng, system, opts, (lo, hi), tests, users)
            try:
                first = _first_point(eng, tracer, z0, d)
            except STEP_ERRORS as err:
                parts.append((d, None, f"the start point did not converge ({err})"))
                continue
            control = StepControl.of(opts, below_min="step size below ds_min ({ds_min:g}) after: {why}")
            run = trace(tracer, first, control, opts.max_steps, progress=progress)
            parts.append((d, run, run.stop_reason))
    except KeyboardInterrupt as err:      # hand back the curve so far (`trace` attached its points)
        run = getattr(err, "partial", None)
        if run is not None:
            parts.append((d, run, "interrupted"))
        err.partial = None
        if any(r is not None and r.points for _, r, _ in parts):
            err.partial = _merge(system, kind, names, parts, opts, bid, time.perf_counter() - t0)
        raise
    return _merge(system, kind, names, parts, opts, bid, time.perf_counter() - t0)


def _first_point(eng: _Engine, tracer: CurveTracer, z0, direction: int) -> _Pt:
    """Correct the start onto the curve at fixed second parameter; tangent with p_b increasing for
    direction +1 (p_a where p_b does not move)."""
    cs = eng.cs
    if cs.kind != "T":
        cs.init_borders(z0)
    kb = cs.nU + 2
    row = np.zeros(z0.size)
    row[kb] = 1.0
    z, lu, blk, vw, it = eng.correct(z0, z0, row, 0.0, cs.split(z0)[0], arc_row=row)
    if vw is not None:
        cs.set_borders(*vw)
        cs.set_q(z)
    e = np.zeros(z.size)
    e[-1] = 1.0
    t = lu.solve(e)
    t = t / eng.norm(t)
    # tangent: the null vector of the defining system (the last solve fixed its p_b component to 1)
    k = kb if abs(t[kb]) > 1e-3 * float(np.max(np.abs(t[cs.nU:]))) else cs.nU + 1
    if t[k] * direction < 0:
        t = -t
    mu, _ = floquet_multipliers(blk)
    pt = _Pt(z, t, cs.mesh, mu, 0.0, it, vw)
    pt.psi = point_tests(cs, z, mu, tracer.tests)
    return pt


def _merge(system, kind, names, parts, opts, branch_id, elapsed) -> CycleCurve:
    rows, sps, reasons = [], [], []
    ordered = sorted(parts, key=lambda p: p[0])
    offset = 0
    for d, run, reason in ordered:
        reasons.append(f"{'+' if d > 0 else '-'}: {reason}")
        if run is None or not run.points:
            continue
        pts = run.points
        if d < 0 and len(ordered) > 1:
            N = len(pts)
            for sp_ in run.found:
                sp_.index = N - 2 - sp_.index
                sp_.data["direction"] = -1
            rows += [(pt, -pt.s) for pt in reversed(pts)]
            offset = N - 1
        else:
            skip = 1 if rows else 0
            for sp_ in run.found:
                sp_.index = offset + sp_.index
                sp_.data["direction"] = d
            rows += [(pt, pt.s) for pt in pts[skip:]]
        sps += run.found
    if not rows:
        raise ValueError(f"{KINDS[kind]}: the start point did not converge ({'; '.join(reasons)})")
    n = system.n
    M = max(pt.mesh.n_nodes for pt, _ in rows)
    N = len(rows)
    out = {k: np.empty(N) for k in ("pa", "pb", "period", "theta", "s")}
    mu = np.empty((N, n), dtype=complex)
    smax, smin = np.empty((N, n)), np.empty((N, n))
    mesh = np.full((N, M), np.nan)
    prof = np.full((N, M, n), np.nan)
    for k, (pt, s) in enumerate(rows):
        nU = pt.mesh.n_nodes * n
        U = pt.z[:nU].reshape(-1, n)
        out["period"][k], out["pa"][k], out["pb"][k] = pt.z[nU], pt.z[nU + 1], pt.z[nU + 2]
        out["theta"][k] = pt.z[nU + 3] if kind == "NS" else np.nan
        out["s"][k] = s
        mu[k] = pt.mu
        fine = pt.mesh.evaluate(U, np.linspace(0.0, 1.0, 4 * pt.mesh.n_nodes, endpoint=False))
        smax[k], smin[k] = fine.max(axis=0), fine.min(axis=0)
        mesh[k, : pt.mesh.n_nodes] = pt.mesh.node_times()
        prof[k, : pt.mesh.n_nodes] = U
    sps.sort(key=lambda p: p.index)
    o = opts.to_dict()
    o["elapsed_s"] = elapsed
    o["start_index"] = offset                 # the row of the start point
    o["par_names"] = list(system.par_names)
    return CycleCurve(branch_id, KINDS[kind], names, tuple(system.state_names), out["pa"], out["pb"],
                      out["period"], out["theta"], out["s"], mu, smax, smin, mesh, prof, sps,
                      "; ".join(reasons), o)


def continue_lpc(system: ODESystem, start: SpecialPoint, free: tuple, options: PeriodicOptions | None = None, *,
                 directions=(+1, -1), p2_range=(-math.inf, math.inf), tests=DEFAULT_TESTS["LPC"],
                 branch_id: str = "LPC0", user_points=(), ntst: int | None = None, progress=None) -> CycleCurve:
    """The LPC curve (fold of cycles) through a located LPC point of `continue_periodic` in free = (a, b).

    `options.p_min/p_max` bound a, `p2_range` bounds b, `options.period_max` the period (internal units);
    the step settings, tolerances, weights, adapt_mesh and user_points (values of a) are those of
    `PeriodicOptions`; `user_points` are values of b (UZ points, located). Codim-2 points R1, LPPD, LPNS
    as special points (located or bracketed), and CPC (b = 0; `data['test_function']`: b there) when
    `tests` names it.

    The curve's `options['start_index']` is the row of the start point. `progress(done, max_steps)`, if
    given, is called after every step of each direction. A KeyboardInterrupt (Ctrl-C; SIGTERM raised as
    one) propagates with the attribute `partial`: the curve of the points so far (the direction cut short
    has stop reason "interrupted"), or None."""
    return _continue(system, start, free, "LPC", options, directions=directions, p2_range=p2_range,
                     tests=tests, branch_id=branch_id, user_points=user_points, ntst=ntst, progress=progress)


def continue_pd(system: ODESystem, start: SpecialPoint, free: tuple, options: PeriodicOptions | None = None, *,
                directions=(+1, -1), p2_range=(-math.inf, math.inf), tests=DEFAULT_TESTS["PD"],
                branch_id: str = "PD0", user_points=(), ntst: int | None = None, progress=None) -> CycleCurve:
    """The PD curve (period doubling) through a located PD point; codim-2 points R2, LPPD, PDNS (and GPD
    when `tests` names it)."""
    return _continue(system, start, free, "PD", options, directions=directions, p2_range=p2_range,
                     tests=tests, branch_id=branch_id, user_points=user_points, ntst=ntst, progress=progress)


def continue_ns(system: ODESystem, start: SpecialPoint, free: tuple, options: PeriodicOptions | None = None, *,
                directions=(+1, -1), p2_range=(-math.inf, math.inf), tests=DEFAULT_TESTS["NS"],
                branch_id: str = "NS0", theta_weight: float = 1.0, user_points=(),
                ntst: int | None = None, progress=None) -> CycleCurve:
    """The NS (torus) curve through a located NS point; the angle theta (multipliers e^{+-i theta}) is an
    unknown, stored per point (`theta`), weighted by `theta_weight` in the arclength norm. Codim-2 points
    R1, R2 (where the curve ends), R3, R4, LPNS, PDNS, NSNS (and CH when `tests` names it)."""
    return _continue(system, start, free, "NS", options, directions=directions, p2_range=p2_range,
                     tests=tests, branch_id=branch_id, theta_weight=theta_weight, user_points=user_points, ntst=ntst,
                     progress=progress)


def continue_fixed_period(system: ODESystem, start, free: tuple, options: PeriodicOptions | None = None, *,
                          par=None, directions=(+1, -1), p2_range=(-math.inf, math.inf),
                          branch_id: str = "T0", user_points=(), ntst: int | None = None,
                          progress=None) -> CycleCurve:
    """Orbits of the start orbit's period continued in free = (a, b): with a large period, an approximation
    of the homoclinic curve (as MatCont's first approximation of a homoclinic orbit). `start`: a special
    point of `continue_periodic`, or (PeriodicBranch, index) with `par` the full parameter vector (e.g. the
    last orbit of a family stopped at `period_max`)."""
    return _continue(system, start, free, "T", options, par=par, directions=directions, p2_range=p2_range,
                     tests=(), branch_id=branch_id, user_points=user_points, ntst=ntst, progress=progress)
