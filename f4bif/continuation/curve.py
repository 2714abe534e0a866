"""Pseudo-arclength tracing of any curve G(y) = 0, G: R^(m+1) -> R^m, with an exact Jacobian G_y.

The corrector (Keller's bordered Newton, with chord iterations), tangents, the location of a zero of a
test function between two points, and `CurveTracer`: the parts of the shared loop `arclength.trace` for
such a curve, which `trace_curve` runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from scipy.linalg.lapack import dgesv, dgetrf, dgetrs

from .arclength import Accepted, Detected, ParameterBounds, Rejected, StepControl, StepProgress, Stop, Traced, Tracer, trace
from .options import ContinuationOptions

Fun = Callable[[np.ndarray], np.ndarray]


@dataclass
class CurveEvent:
    """A sign change of an event function between accepted points `index` and `index + 1`."""

    name: str
    index: int
    values: tuple[float, float]


@dataclass
class CurveResult:
    """Points of one traced direction, in the order they were computed (arclength increasing from 0)."""

    y: np.ndarray                 # (N, m+1)
    tangent: np.ndarray           # (N, m+1) unit tangents, oriented along the direction of travel
    arclength: np.ndarray         # (N,)
    jac: np.ndarray               # (N, m, m+1) G_y at each accepted point
    newton_iter: np.ndarray       # (N,) corrector iterations (0 for the start point)
    monitor: list = field(default_factory=list)           # per-point outputs of `monitor`
    event_values: dict[str, np.ndarray] = field(default_factory=dict)
    events: list[CurveEvent] = field(default_factory=list)
    stop_reason: str = ""
    user_points: list = field(default_factory=list)       # (index, label) of the located user points

    @property
    def n_points(self) -> int:
        return int(self.y.shape[0])


def null_tangent(J: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    """Unit null vector of the m x (m+1) matrix J; oriented so that ref . t > 0 (if ref is given).

    With `ref`, solves the bordered system [J; ref^T] t = [0; 1]; without, takes the last right singular
    vector (raises np.linalg.LinAlgError on a rank-deficient bordered matrix).
    """
    if ref is None:
        _, _, vt = np.linalg.svd(J)
        return vt[-1] / np.linalg.norm(vt[-1])
    m = J.shape[0]
    A = np.empty((m + 1, m + 1))
    A[:m] = J
    A[m] = ref
    rhs = np.zeros(m + 1)
    rhs[m] = 1.0
    t = solve(A, rhs)
    if not np.isfinite(t).all():
        raise np.linalg.LinAlgError("non-finite tangent")
    return t / math.sqrt(t @ t)


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b for a small dense real A (LAPACK gesv without the wrappers' checks: the hot path
    of the corrector); raises np.linalg.LinAlgError when A is exactly singular, as np.linalg.solve does."""
    _, _, x, info = dgesv(A, b)
    if info > 0:
        raise np.linalg.LinAlgError("Singular matrix")
    return x


def correct(G: Fun, jac: Fun, y_pred: np.ndarray, normal: np.ndarray, tol: float, max_iter: int,
            errors: list | None = None, chord: np.ndarray | None = None) -> tuple[bool, np.ndarray, int, float]:
    """Newton on [G(y); normal . (y - y_pred)] = 0 (Keller's pseudo-arclength corrector).

    Converged when the residual max-norm and the last Newton step max-norm are both <= tol (the step
    relative to 1 + max|y|), or when the predicted point itself has residual <= tol. With `chord` (a
    Jacobian G_y from a nearby point, e.g. the previous accepted one) the first iterations reuse its
    factorisation; as soon as a chord step contracts by less than CHORD_RATE the iteration continues with
    full Newton (at most max_iter Newton iterations in all). A ValueError or ArithmeticError raised by G
    or jac (e.g. a table asked outside its range) counts as non-convergence; its message is appended to
    `errors` if given. Returns (converged, y, iterations, residual).
    """
    try:
        return _correct(G, jac, y_pred, normal, tol, max_iter, chord)
    except (ValueError, ArithmeticError) as exc:
        if errors is not None:
            errors.append(str(exc))
        return False, np.array(y_pred, dtype=float), 0, math.nan


CHORD_RATE = 0.25   # a chord step must be at most this fraction of the previous one

# A compiled corrector step (`CompiledStep`) says how it ended by one of these codes.
STEP_ACCEPTED, STEP_NO_CONVERGENCE, STEP_SINGULAR, STEP_NONFINITE_TANGENT, STEP_TURNED, STEP_JUMPED = range(6)
STEP_GENERAL = -1      # the step cannot be done by the compiled code (e.g. outside a table): G and jac do it

# step(prev_y, prev_t, prev_J, ds, newton_tol, newton_max_iter, chord, cos_max) ->
#     (code, y, t, J, iterations, residual): the corrector step of `CurveTracer.correct` from an accepted
# point (Newton on the bordered system, chord iterations on prev_J when `chord`, the new unit tangent,
# refused when the tangent's cosine to prev_t is below cos_max or the correction is longer than ds), in
# one call, with the same arithmetic as G and jac; a system with compiled kernels offers it. It may also
# have `run(prev_y, prev_t, prev_J, ds, ds_max, grow, easy_iter, k_max, newton_tol, newton_max_iter,
# chord, cos_max, box, pi, p_min, p_max, y_start, t_start, n_stored) -> (k, Y, T, J, niter)`: up to k_max
# such steps, each grown as `StepControl.accepted` grows it, stopping before the first one that is
# refused, whose prediction leaves `box` ((lo, hi) or None), whose point has y[pi] outside [p_min,
# p_max] or after which the curve closes on itself (`_closes`): the steps `CurveTracer.ahead` hands on.
CompiledStep = Callable[..., tuple]

RUN_STEPS = 500     # most steps of one compiled `run` call (progress and Ctrl-C between calls)


def run_arrays(n: int, k_max: int, box):
    """The arrays a compiled `run` of a system with n states fills, for at most min(k_max, RUN_STEPS) steps:
    (k_max, Y, T (k_max, n + 1), J (k_max, n, n + 1), iterations (k_max,), lo, hi (the box, +-inf without
    one))."""
    k_max = int(min(k_max, RUN_STEPS))
    Y, T = np.empty((k_max, n + 1)), np.empty((k_max, n + 1))
    JJ, NIT = np.empty((k_max, n, n + 1)), np.empty(k_max, np.int64)
    if box is None:
        lo, hi = np.full(n + 1, -np.inf), np.full(n + 1, np.inf)
    else:
        lo, hi = np.ascontiguousarray(box[0], float), np.ascontiguousarray(box[1], float)
    return k_max, Y, T, JJ, NIT, lo, hi


def _correct(G, jac, y_pred, normal, tol, max_iter, chord=None):
    y = np.array(y_pred, dtype=float)
    m = y.size - 1
    step = math.inf
    res = math.inf
    A = np.empty((m + 1, m + 1))
    A[m] = normal
    lu = piv = None
    if chord is not None:
        A[:m] = chord
        lu, piv, _ = dgetrf(A)       # a singular chord gives non-finite steps: full Newton takes over
    rhs = np.empty(m + 1)
    n_newton = 0
    it = 0
    while True:
        r = np.asarray(G(y), dtype=float)
        res = float(np.abs(r).max()) if m else 0.0
        if not math.isfinite(res):
            return False, y, it, res
        if res <= tol and (it == 0 or step <= tol * (1.0 + float(np.abs(y).max()))):
            return True, y, it, res
        if n_newton >= max_iter or it >= 3 * max_iter:
            break
        rhs[:m] = r
        rhs[m] = normal @ (y - y_pred)
        dy = None
        if lu is not None:
            dy, _ = dgetrs(lu, piv, rhs)
            size = float(np.abs(dy).max())
            if not math.isfinite(size) or (step < math.inf and size > CHORD_RATE * step):
                lu, dy = None, (None if not math.isfinite(size) or size > step else dy)
        if dy is None:
            A[:m] = jac(y)
            _, _, dy, info = dgesv(A, rhs)
            if info > 0:                # exactly singular
                return False, y, it, res
            n_newton += 1
            size = float(np.abs(dy).max())
        if not math.isfinite(size):
            return False, y, it, res
        y = y - dy
        step = size
        it += 1
    return False, y, it, res


def point_at(G: Fun, jac: Fun, y_a: np.ndarray, t_a: np.ndarray, s: float, tol: float, max_iter: int):
    """The curve point on the hyperplane t_a . (y - y_a) = s; returns (ok, y, t, J)."""
    ok, y, _, _ = correct(G, jac, y_a + s * t_a, t_a, tol, max_iter)
    if not ok:
        return False, y, None, None
    J = np.asarray(jac(y), dtype=float)
    try:
        t = null_tangent(J, t_a)
    except np.linalg.LinAlgError:      # exactly at a branch point: any null vector, oriented like t_a
        t = null_tangent(J)
        t = t if t @ t_a >= 0 else -t
    return True, y, t, J


def locate_on_curve(G: Fun, jac: Fun, y_a: np.ndarray, t_a: np.ndarray, y_b: np.ndarray,
                    fun: Callable[[np.ndarray, np.ndarray, np.ndarray], float], f_a: float, f_b: float,
                    tol: float, newton_tol: float, newton_max_iter: int, max_iter: int = 60) -> dict:
    """Zero of `fun(y, t, J)` on the curve between accepted points a and b (where it changes sign).

    The curve is parametrised by s = t_a . (y - y_a); the zero is found by the Illinois variant of
    regula falsi, safeguarded by bisection, until the bracket or the last secant step is below `tol`.
    Returns dict(located, y, t, J, s, bracket=(s_lo, s_hi), tolerance, value).
    """
    s_lo, s_hi = 0.0, float(t_a @ (y_b - y_a))
    f_lo, f_hi = float(f_a), float(f_b)
    best = dict(located=False, y=None, t=None, J=None, s=None, bracket=(s_lo, s_hi),
                tolerance=abs(s_hi - s_lo), value=None)
    if not (s_hi > 0 and f_lo * f_hi < 0):
        return best
    side = 0
    s_prev = None
    for _ in range(max_iter):
        s = s_hi - f_hi * (s_hi - s_lo) / (f_hi - f_lo)
        width = s_hi - s_lo
        if not (s_lo < s < s_hi) or not np.isfinite(s):
            s = 0.5 * (s_lo + s_hi)
        ok, y, t, J = point_at(G, jac, y_a, t_a, s, newton_tol, newton_max_iter)
        if not ok:                     # singular corrector at this s: try a nearby one once
            s = s + 1e-3 * width if s + 1e-3 * width < s_hi else s - 1e-3 * width
            ok, y, t, J = point_at(G, jac, y_a, t_a, s, newton_tol, newton_max_iter)
            if not ok:
                return best
        f = float(fun(y, t, J))
        dstep = abs(s - s_prev) if s_prev is not None else math.inf
        s_prev = s
        best.update(y=y, t=t, J=J, s=s, value=f)
        if f == 0.0:
            best.update(located=True, bracket=(s, s), tolerance=0.0)
            return best
        if f * f_lo < 0:
            s_hi, f_hi = s, f
            if side == -1:
                f_lo *= 0.5
            side = -1
        else:
            s_lo, f_lo = s, f
            if side == 1:
                f_hi *= 0.5
            side = 1
        tol_reached = min(s_hi - s_lo, dstep)
        best.update(bracket=(s_lo, s_hi), tolerance=tol_reached)
        if tol_reached <= tol:
            best["located"] = True
            return best
    return best


def _orient(t: np.ndarray, direction: int, par_index: int) -> np.ndarray:
    k = par_index if abs(t[par_index]) > 1e-12 else int(np.argmax(np.abs(t)))
    return t if direction * t[k] > 0 else -t


def trace_curve(G: Fun, jac: Fun, y0, options: ContinuationOptions, *, direction: int = +1,
                tangent=None, par_index: int = -1, stop: Callable[[np.ndarray], str | None] | None = None,
                monitor: Callable[[np.ndarray, np.ndarray, np.ndarray], Any] | None = None,
                events: Mapping[str, Callable[[np.ndarray, np.ndarray, np.ndarray], float]] | None = None,
                correct_start: bool = True, box: tuple | None = None,
                box_names: Sequence[str] | None = None, describe: Callable[[int, float], str] | None = None,
                progress: StepProgress | None = None, user_events: Sequence = (), stop_at_user: bool = False,
                bounds: Sequence = (), say_short_of: bool = False, step: CompiledStep | None = None) -> CurveResult:
    """Trace G(y) = 0 from y0 in one direction by pseudo-arclength continuation.

    G(y) -> (m,), jac(y) -> (m, m+1) exact. `direction` (+1/-1) orients the first tangent so that
    component `par_index` (the bounded parameter, checked against options.p_min/p_max) increases/decreases;
    a given `tangent` is used instead (times `direction`). Steps adapt between ds_min and ds_max: grown by
    options.grow after <= easy_iter Newton iterations, shrunk by options.shrink when the corrector fails,
    the tangent turns more than max_turn_deg, or the correction exceeds the step. The run
    stops at the parameter bounds (the end point placed on the bound), when `stop(y)` returns a reason,
    after max_steps, when the curve closes on itself, or when the step falls below ds_min. `monitor` is
    called at each accepted point; each `events[name](y, t, J)` is evaluated there too and its sign
    changes are listed in `events` of the result. `box` = (lo, hi), arrays of size m+1 (inf allowed), is
    a region the curve must stay in (e.g. the range of the tables): when a step would leave it, the end
    point is solved for on the face crossed (Newton on [G(y); y_i - bound] = 0, so G is never evaluated
    outside) and the run stops with reason "state bound: <box_names[i]> = <bound> reached".
    `describe(i, value)`, if given, words component i at a value in the stop reasons ("alpha = 30 deg";
    default: "<box_names[i]> = <value>" for a state bound, the plain number for p_min/p_max).
    `progress(done, max_steps)` is called after every step (see `arclength.trace`).
    `user_events` (label, g(y) -> float) pairs: where g changes sign between two points the curve point
    with g = 0 is located (to locate_tol) and stored between them, its index and label listed in the
    result's `user_points`; with `stop_at_user` the run ends on the first one. `bounds`: further
    (component, lo, hi) ranges, each ended exactly on its bound as p_min/p_max are (reason
    "bound <box_names[i]> = <value> reached"). `say_short_of`: a run ending on max_steps with a finite
    p_min/p_max ahead says where it ended and which bound it did not reach ("max_steps (N) reached: ends
    at <value>, short of p_max (<value>)"). `step`: the same corrector step as one compiled call
    (`CompiledStep`), used where it applies.
    The steps are those of `arclength.trace`, with `CurveTracer` as the curve.
    """
    if direction not in (1, -1):
        raise ValueError(f"`direction` ({direction!r}) must be +1 or -1")
    y = np.array(y0, dtype=float)
    if y.ndim != 1:
        raise ValueError(f"`y0` must be a vector, got shape {y.shape}")
    pi = par_index % y.size
    first = _first_point(G, jac, y, options, direction, tangent, pi, correct_start)
    if isinstance(first, str):
        return _empty(y, first)
    tracer = CurveTracer(G, jac, options, first, pi, stop=stop, monitor=monitor, events=events, box=box,
                         box_names=box_names, describe=describe, user_events=user_events,
                         stop_at_user=stop_at_user, bounds=bounds, step=step)
    tracer.say_short_of = say_short_of
    easy = 2 * options.easy_iter if options.chord else options.easy_iter
    try:
        run = trace(tracer, first, StepControl.of(options, easy_iter=easy), options.max_steps, progress)
    except KeyboardInterrupt as err:       # hand back the points so far (`trace` attached them)
        part = getattr(err, "partial", None)
        err.partial = None
        if isinstance(part, Traced) and part.points:
            try:
                err.partial = tracer.result(part)
            except (ValueError, IndexError, TypeError):
                pass
        raise
    return tracer.result(run)


def _first_point(G, jac, y, o: ContinuationOptions, direction: int, tangent, pi: int, correct_start: bool):
    """The start point (corrected onto the curve unless `correct_start` is False) with its tangent
    oriented by `direction`; a string saying why when the correction fails."""
    if correct_start:
        J0 = np.asarray(jac(y), dtype=float)
        guess = null_tangent(J0) if tangent is None else np.asarray(tangent, float)
        ok, yc, _, res = correct(G, jac, y, guess / np.linalg.norm(guess), o.newton_tol, 4 * o.newton_max_iter)
        if not ok:
            return f"start point did not converge (residual {res:.3g})"
        y = yc
    J = np.asarray(jac(y), dtype=float)
    if J.shape != (y.size - 1, y.size):
        raise ValueError(f"jac(y) has shape {J.shape}, expected {(y.size - 1, y.size)}")
    if tangent is None:
        t = _orient(null_tangent(J), direction, pi)
    else:
        t = np.asarray(tangent, dtype=float) * direction
        t = null_tangent(J, t / np.linalg.norm(t))
    return CurvePoint(y, t, J)


@dataclass
class CurvePoint:
    """An accepted point of a traced curve: y, unit tangent t, G_y = J, corrector iterations and arclength."""

    y: np.ndarray
    t: np.ndarray
    J: np.ndarray
    niter: int = 0
    s: float = 0.0
    label: str | None = None      # a located user point: its label


class CurveTracer(Tracer):
    """The parts of `trace` for a curve G(y) = 0 (see `trace_curve` for the arguments).

    predict: the tangent step y + ds t. correct: Keller's corrector from there (chord iterations on the
    last Jacobian when options.chord), the new tangent from the bordered system; refused when Newton
    fails, the tangent turns more than max_turn_deg or the correction is longer than the step. A
    prediction leaving `box` is replaced by the point on the face it crosses, which ends the run.
    limits: options.p_min/p_max on component `pi` (the end point located on the bound), then `stop`.
    store: arclength, `monitor` and the `events` functions at every point, their sign changes listed.
    after_step: the curve closed on itself.
    """

    def __init__(self, G: Fun, jac: Fun, o: ContinuationOptions, first: CurvePoint, pi: int, *, stop=None,
                 monitor=None, events=None, box=None, box_names=None, describe=None, user_events=(),
                 stop_at_user=False, bounds=(), step: CompiledStep | None = None):
        self.G, self.jac, self.o, self.pi = G, jac, o, pi
        self.step = step
        self.user_events, self.stop_at_user = list(user_events), stop_at_user
        self.names = list(box_names) if box_names is not None else [f"y[{i}]" for i in range(first.y.size)]
        self.describe = describe
        self.stop, self.monitor, self.events = stop, monitor, dict(events or {})
        self.cos_max = math.cos(math.radians(o.max_turn_deg))
        self.y_start, self.t_start = first.y.copy(), first.t.copy()
        self.box = None
        if box is not None:
            lo, hi = (np.broadcast_to(np.asarray(b, dtype=float), first.y.shape) for b in box)
            names = list(box_names) if box_names is not None else [f"y[{i}]" for i in range(first.y.size)]
            self.box = (lo, hi, names)
        limits = [ParameterBounds(o.p_min, o.p_max, lambda pt: pt.y[pi], self._on_bound, self._bound_reason)]
        for i, lo, hi in bounds:
            i = int(i) % first.y.size
            limits.append(ParameterBounds(float(lo), float(hi), lambda pt, i=i: pt.y[i],
                                          lambda a, b, ds, v, i=i: self._on_bound(a, b, ds, v, i),
                                          lambda v, last, i=i: self._other_bound_reason(i, v)))
        self.limits = tuple(limits) + ((self._user_stop,) if stop is not None else ())
        self.monitored: list = []
        self.event_values: dict[str, list] = {k: [] for k in self.events}
        self.sign_changes: list[CurveEvent] = []

    # ---- predictor and corrector ------------------------------------------------------------------
    def predict(self, prev: CurvePoint, ds: float) -> np.ndarray:
        return prev.y + ds * prev.t

    def correct(self, prev: CurvePoint, y_pred: np.ndarray, ds: float):
        if self.box is not None:
            hit = _box_crossing(self.box[0], self.box[1], prev.y, prev.t, ds)
            if hit is not None:
                return self._on_face(prev, hit, ds)
        o = self.o
        if self.step is not None:
            code, y_new, t_new, J_new, it, res = self.step(prev.y, prev.t, prev.J, ds, o.newton_tol,
                                                           o.newton_max_iter, o.chord, self.cos_max)
            if code != STEP_GENERAL:
                return self._judged(code, y_new, t_new, J_new, it, res)
        errs: list = []
        ok, y_new, it, res = correct(self.G, self.jac, y_pred, prev.t, o.newton_tol, o.newton_max_iter, errs,
                                     chord=prev.J if o.chord else None)
        if not ok:
            return Rejected(errs[-1] if errs else f"Newton did not converge (residual {res:.3g})")
        try:
            J_new = np.asarray(self.jac(y_new), dtype=float)
            t_new = null_tangent(J_new, prev.t)
        except (ValueError, ArithmeticError) as exc:
            return Rejected(f"singular bordered Jacobian ({exc})")
        if t_new @ prev.t < self.cos_max:
            return Rejected(f"tangent turned more than {o.max_turn_deg} deg")
        if _norm(y_new - prev.y - ds * prev.t) > ds:
            return Rejected("corrector moved farther than the step (jump to another curve)")
        return Accepted(CurvePoint(y_new, t_new, J_new, it), it)

    def _judged(self, code: int, y_new, t_new, J_new, it: int, res: float):
        """The step a `CompiledStep` ended with `code`, worded as the Python corrector words it."""
        if code == STEP_ACCEPTED:
            return Accepted(CurvePoint(y_new, t_new, J_new, it), it)
        if code == STEP_NO_CONVERGENCE:
            return Rejected(f"Newton did not converge (residual {res:.3g})")
        if code in (STEP_SINGULAR, STEP_NONFINITE_TANGENT):
            why = "Singular matrix" if code == STEP_SINGULAR else "non-finite tangent"
            return Rejected(f"singular bordered Jacobian ({why})")
        if code == STEP_TURNED:
            return Rejected(f"tangent turned more than {self.o.max_turn_deg} deg")
        return Rejected("corrector moved farther than the step (jump to another curve)")

    def _on_face(self, prev: CurvePoint, hit, ds: float):
        """The end of the run on the face of the box the step crosses, or a shorter step towards it."""
        lo, hi, names = self.box
        i, b, s = hit
        end = _solve_on_face(self.G, self.jac, prev.y, prev.t, hit, lo, hi, ds, self.o)
        if end is not None:
            y_new, t_new, J_new, it = end
            moved = np.linalg.norm(y_new - prev.y) > 1e-14 * (1.0 + np.linalg.norm(prev.y))
            said = self.describe(i, b) if self.describe is not None else f"{names[i]} = {b:.6g}"
            return Stop(f"state bound: {said} reached",
                        CurvePoint(y_new, t_new, J_new, it) if moved else None)
        o = self.o
        return Rejected(f"at the bound of {names[i]}", ds=max(0.5 * s, o.shrink * ds) if s > 0 else o.shrink * ds,
                        stop=f"step below ds_min ({o.ds_min:g}) at the bound of {names[i]}")

    def ahead(self, points: list, control: StepControl, budget: int) -> list:
        """Plain steps by the compiled `step.run` where nothing but the parameter bounds can end a step
        (no user points, `stop` or other bounds): each one the loop would accept, find nothing between,
        store and continue after."""
        run = getattr(self.step, "run", None)
        if run is None or budget < 1 or self.user_events or len(self.limits) != 1:
            return []
        o, prev = self.o, points[-1]
        box = None if self.box is None else self.box[:2]
        k, Y, T, J, nit = run(prev.y, prev.t, prev.J, control.ds, control.ds_max, control.grow, control.easy_iter,
                              budget, o.newton_tol, o.newton_max_iter, o.chord, self.cos_max, box, self.pi,
                              o.p_min, o.p_max, self.y_start, self.t_start, len(points))
        return [(CurvePoint(Y[i], T[i], J[i], int(nit[i])), int(nit[i])) for i in range(k)]

    # ---- limits -----------------------------------------------------------------------------------
    def _on_bound(self, prev: CurvePoint, new: CurvePoint, ds: float, bound: float, pi: int | None = None):
        """The curve point where component pi equals `bound` (None if not located or `stop` refuses it)."""
        o = self.o
        pi = self.pi if pi is None else pi
        loc = locate_on_curve(self.G, self.jac, prev.y, prev.t, new.y, lambda yy, tt, JJ: yy[pi] - bound,
                              prev.y[pi] - bound, new.y[pi] - bound, o.locate_tol, o.newton_tol, o.newton_max_iter)
        if loc["located"] and (self.stop is None or self.stop(loc["y"]) is None):
            return CurvePoint(loc["y"], loc["t"], loc["J"], new.niter)
        return None

    def _bound_reason(self, bound: float, last) -> str:
        said = f"{bound:g}" if self.describe is None else self.describe(self.pi, bound)
        return f"{'p_max' if bound == self.o.p_max else 'p_min'} ({said}) reached"

    def _other_bound_reason(self, i: int, bound: float) -> str:
        said = f"{self.names[i]} = {bound:g}" if self.describe is None else self.describe(i, bound)
        return f"bound {said} reached"

    # ---- user points --------------------------------------------------------------------------------
    def detect(self, prev: CurvePoint, new: CurvePoint, ds: float, index: int) -> Detected:
        if not self.user_events:
            return Detected()
        o, hits = self.o, []
        for label, g in self.user_events:
            g0, g1 = float(g(prev.y)), float(g(new.y))
            if not g0 * g1 < 0:
                continue
            loc = locate_on_curve(self.G, self.jac, prev.y, prev.t, new.y, lambda y, t, J, g=g: g(y), g0, g1,
                                  o.locate_tol, o.newton_tol, o.newton_max_iter)
            if loc["located"] and self._inside(loc["y"]):
                hits.append((loc["s"], CurvePoint(loc["y"], loc["t"], loc["J"], new.niter, label=label)))
        hits.sort(key=lambda h: h[0])
        points = [pt for _, pt in hits]
        if self.stop_at_user and points:
            said = points[0].label
            return Detected(inserted=points[:1], stop=f"user point {said} reached", keep_new=False)
        return Detected(inserted=points)

    def _inside(self, y: np.ndarray) -> bool:
        """y within every ParameterBounds limit (a user point beyond a bound is not the run's)."""
        return all(not isinstance(lim, ParameterBounds) or lim.lo <= lim.value(CurvePoint(y, y, y)) <= lim.hi
                   for lim in self.limits)

    def _user_stop(self, prev: CurvePoint, new: CurvePoint, ds: float) -> Stop | None:
        why = self.stop(new.y)
        return Stop(why) if why else None

    # ---- per-point outputs and the check after a step ---------------------------------------------
    def store(self, points: list, pt: CurvePoint) -> None:
        if points:
            pt.s = points[-1].s + _norm(pt.y - points[-1].y)
        points.append(pt)
        if self.monitor:
            self.monitored.append(self.monitor(pt.y, pt.t, pt.J))
        for k, f in self.events.items():
            v = float(f(pt.y, pt.t, pt.J))
            values = self.event_values[k]
            if values and v * values[-1] < 0:
                self.sign_changes.append(CurveEvent(k, len(points) - 2, (values[-1], v)))
            values.append(v)

    say_short_of = False

    def short_of(self, points: list) -> str:
        if not self.say_short_of or not points:
            return ""
        last = points[-1]
        up = last.t[self.pi] > 0
        bound = self.o.p_max if up else self.o.p_min
        if not math.isfinite(bound):
            return ""
        said = (lambda v: f"{v:g}") if self.describe is None else (lambda v: self.describe(self.pi, v))
        return f": ends at {said(float(last.y[self.pi]))}, short of {'p_max' if up else 'p_min'} ({said(bound)})"

    def after_step(self, points: list, ds: float) -> str | None:
        if len(points) > 3 and _closes(self.y_start, self.t_start, points[-2].y, points[-1].y, ds):
            return "closed loop"
        return None

    def result(self, run: Traced) -> CurveResult:
        pts = run.points
        return CurveResult(y=np.array([p.y for p in pts]), tangent=np.array([p.t for p in pts]),
                           arclength=np.array([p.s for p in pts]), jac=np.array([p.J for p in pts]),
                           newton_iter=np.array([p.niter for p in pts]), monitor=self.monitored,
                           event_values={k: np.array(v) for k, v in self.event_values.items()},
                           events=self.sign_changes, stop_reason=run.stop_reason,
                           user_points=[(k, p.label) for k, p in enumerate(pts) if p.label is not None])


class Scaled:
    """A curve G(y) = 0 traced in y / c (component i divided by c[i], `scales` = {i: c}): the step scale of
    a parameter in the arclength norm. `G`, `jac` act on the traced coordinates; `up`/`down` convert a
    point; `carry_back(result)` turns a traced `CurveResult` into one of the original curve."""

    def __init__(self, G: Fun, jac: Fun, scales: Mapping[int, float]):
        self.G0, self.jac0 = G, jac
        self.scales = {int(i): float(c) for i, c in scales.items() if float(c) != 1.0}

    def up(self, y) -> np.ndarray:
        z = np.array(y, dtype=float)
        for i, c in self.scales.items():
            z[i] *= c
        return z

    def down(self, y) -> np.ndarray:
        z = np.array(y, dtype=float)
        for i, c in self.scales.items():
            z[i] /= c
        return z

    def G(self, y) -> np.ndarray:
        return self.G0(self.up(y))

    def jac(self, y) -> np.ndarray:
        J = np.array(self.jac0(self.up(y)), dtype=float)
        for i, c in self.scales.items():
            J[:, i] *= c
        return J

    def carry_back(self, r: "CurveResult") -> "CurveResult":
        if not r.n_points or not self.scales:
            return r
        for i, c in self.scales.items():
            r.y[:, i] *= c
            r.tangent[:, i] *= c
            r.jac[:, :, i] /= c
        r.tangent /= np.linalg.norm(r.tangent, axis=1)[:, None]
        return r


def _norm(v: np.ndarray) -> float:
    return math.sqrt(v @ v)


def _box_crossing(lo, hi, y, t, ds):
    """(i, bound, s): the first face of the box that y + s t crosses for s in [0, ds], else None."""
    yp = y + ds * t
    out = (yp < lo) | (yp > hi)
    if not out.any():
        return None
    best = None
    for i in np.nonzero(out)[0]:
        b = lo[i] if yp[i] < lo[i] else hi[i]
        s = (b - y[i]) / t[i] if t[i] != 0 else 0.0
        if best is None or s < best[2]:
            best = (int(i), float(b), float(max(s, 0.0)))
    return best


def _solve_on_face(G, jac, y_old, t_old, hit, lo, hi, ds, o):
    """The curve point on the face y_i = bound reached from y_old; None if Newton fails or it is not near."""
    i, b, s = hit
    yp = y_old + s * t_old
    yp[i] = b
    e = np.zeros_like(y_old)
    e[i] = 1.0
    ok, y, it, _ = correct(G, jac, yp, e, o.newton_tol, o.newton_max_iter)
    if not ok or np.linalg.norm(y - y_old) > 2 * ds:
        return None
    others = np.arange(y.size) != i
    if np.any((y[others] < lo[others]) | (y[others] > hi[others])):
        return None
    try:
        J = np.asarray(jac(y), dtype=float)
        t = null_tangent(J, t_old)
    except (ValueError, ArithmeticError):
        return None
    return y, t, J, it


def _closes(y0, t0, y_a, y_b, ds) -> bool:
    """True when the chord a -> b crosses the start hyperplane close to the start point."""
    if not ((y_a - y0) @ t0 < 0 <= (y_b - y0) @ t0):
        return False
    d = y_b - y_a
    lam = np.clip(((y0 - y_a) @ d) / max(d @ d, 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(y_a + lam * d - y0)) < 0.1 * abs(ds) + 1e-9


def _empty(y, reason: str) -> CurveResult:
    m1 = y.size
    return CurveResult(y=np.empty((0, m1)), tangent=np.empty((0, m1)), arclength=np.empty(0),
                       jac=np.empty((0, m1 - 1, m1)), newton_iter=np.empty(0, int), stop_reason=reason)
