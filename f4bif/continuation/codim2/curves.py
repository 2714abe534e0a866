"""Tracing fold and Hopf curves in two parameters with the shared tracer, and locating codim-2 points on them."""

from __future__ import annotations

import math

import numpy as np

from ..curve import Scaled, locate_on_curve, trace_curve
from ..eigen import track_eigen
from ..options import ContinuationOptions, par_scale_of, user_point_values
from ..system import ODESystem
from f4bif.results import Branch, PointStatus, PointType, SpecialPoint
from . import compiled
from .common import has_imaginary_pair
from .fold import FoldProblem
from .hopf import HopfProblem

ALL_TESTS = {"LP curve": ("CP", "BT", "ZH"), "HB curve": ("BT", "ZH", "GH", "HH")}


class CurveStartError(ValueError):
    """The start point of a fold or Hopf curve could not be corrected onto the curve (in any direction)."""


def continue_fold(system: ODESystem, x0, par0, free: tuple, options: ContinuationOptions, *,
                  directions=(+1, -1), p2_range=(-math.inf, math.inf), tests=ALL_TESTS["LP curve"],
                  branch_id: str = "LP0", test: str = "bordered") -> Branch:
    """Fold curve through the fold point (x0, par0) in the parameters free = (a, b).

    `options.p_min/p_max` bound a, `p2_range` bounds b (internal units). Returns a Branch of kind
    'LP curve': `parameter` holds a, `extra[b]` holds b; codim-2 points CP, BT, ZH as special points.
    `test`: 'bordered' (minimally augmented, default) or 'det' (g = det f_x, as in the paper).
    """
    return _continue(FoldProblem(system, x0, par0, free, test=test), options, directions, p2_range, tests,
                     branch_id)


def continue_hopf(system: ODESystem, x0, par0, free: tuple, options: ContinuationOptions, *,
                  omega0: float | None = None, directions=(+1, -1), p2_range=(-math.inf, math.inf),
                  tests=ALL_TESTS["HB curve"], branch_id: str = "HB0") -> Branch:
    """Hopf curve through the Hopf point (x0, par0) in free = (a, b); `extra['omega']` is the frequency.

    The curve ends at a Bogdanov-Takens point (omega -> 0) when it meets one. Codim-2 points BT, ZH,
    GH, HH as special points.
    """
    prob = HopfProblem(system, x0, par0, free, omega0=omega0)
    return _continue(prob, options, directions, p2_range, tests, branch_id)


def _continue(prob, options, directions, p2_range, tests, branch_id) -> Branch:
    unknown = set(tests) - set(ALL_TESTS[prob.kind])
    if unknown:
        raise ValueError(f"`tests`: {sorted(unknown)} are not detected on a {prob.kind}; use any of "
                         f"{list(ALL_TESTS[prob.kind])}")
    lo, hi = float(p2_range[0]), float(p2_range[1])
    if not lo < hi:
        raise ValueError(f"`p2_range` ({lo}, {hi}) must have lo < hi")
    if options.check_jacobian:
        prob.system.check_jacobians(prob.x(prob.y0), prob.par(prob.y0), [prob.ia, prob.ib])
    borders = _save(prob)
    funs = {k: v for k, v in prob.tests().items() if k in tests}
    sc = Scaled(prob.G, prob.jac, {-2 % prob.y0.size: par_scale_of(options, prob.names[0], True),
                                   -1 % prob.y0.size: par_scale_of(options, prob.names[1], False)})
    ca, cb = (sc.scales.get(i % prob.y0.size, 1.0) for i in (-2, -1))
    step = compiled.step(prob, prob.kernels, ca, cb) if getattr(prob, "kernels", None) is not None else None
    traced = options if not sc.scales else options.replace(p_min=options.p_min / ca, p_max=options.p_max / ca)
    events = {k: (lambda f: (lambda y, t, J: f(sc.up(y))))(f) for k, f in funs.items()}
    users = _user_events(prob, options, sc)
    names = _component_names(prob)
    exact = options.exact_ends
    box = _state_box(prob, options) if exact else None
    describe = (lambda i, v: f"{names[i]} = {v * sc.scales.get(i, 1.0):g}") if sc.scales else None
    parts = []
    for d in directions:
        _restore(prob, borders)
        last = {"y": None}

        def monitor(y, t, J, _last=last):
            y = sc.up(y)
            prob.refresh(y)
            _last["y"] = y
            return None

        def stop(y, _last=last):
            if not exact and not lo <= y[-1] * cb <= hi:
                return f"second parameter {prob.names[1]} left [{lo:g}, {hi:g}]"
            if prob.kind == "HB curve" and _last["y"] is not None and prob.q(_last["y"])[2] < 0:
                return "Bogdanov-Takens point passed (omega < 0)"
            return None

        res = trace_curve(sc.G, sc.jac, sc.down(prob.y0), traced, direction=d, par_index=-2, stop=stop,
                          monitor=monitor, events=events, bounds=[(-1, lo / cb, hi / cb)] if exact else (), box=box,
                          box_names=names, describe=describe, user_events=users,
                          stop_at_user=options.stop_at_user_points, say_short_of=True, step=step)
        parts.append((d, sc.carry_back(res)))
    return _merge(prob, parts, funs, options, branch_id)


def _component_names(prob) -> list[str]:
    """Names of the unknowns of a fold or Hopf curve (for stop reasons)."""
    extra = ([f"Re q{i}" for i in range(prob.n)] + [f"Im q{i}" for i in range(prob.n)] + ["omega"]
             if prob.kind == "HB curve" else [])
    return list(prob.system.state_names) + extra + list(prob.names)


def _state_box(prob, o: ContinuationOptions):
    """The system's state bounds on the state part of the unknowns (None without them)."""
    if not o.check_state_bounds or prob.system.state_bounds is None:
        return None
    lo, hi = (np.asarray(b, dtype=float) for b in prob.system.state_bounds)
    rest = np.full(prob.y0.size - prob.n, np.inf)
    return np.concatenate([lo, -rest]), np.concatenate([hi, rest])


def _user_events(prob, o: ContinuationOptions, sc: Scaled) -> list:
    """(label, g(y)) in the traced coordinates: user points of either parameter, user functions of (x, par)."""
    a, b = prob.names
    others = sorted({u[0] for u in o.user_points if isinstance(u, tuple) and u[0] not in (a, b)})
    if others:
        raise ValueError(f"`user_points`: {others} are not among the free parameters {[a, b]} of this run")
    out = []
    for k, name in ((-2, a), (-1, b)):
        out += [(f"{name} = {v:g}", lambda y, k=k, v=v: sc.up(y)[k] - v)
                for v in user_point_values(o, name, k == -2)]
    out += [(label, lambda y, g=g: float(g(prob.x(sc.up(y)), prob.par(sc.up(y)))))
            for label, g in o.user_functions.items()]
    return out


def _save(prob):
    return {k: np.array(getattr(prob, k), copy=True) for k in ("b", "c") if hasattr(prob, k)}


def _restore(prob, saved):
    for k, v in saved.items():
        setattr(prob, k, v.copy())


def _merge(prob, parts, funs, o: ContinuationOptions, branch_id: str) -> Branch:
    ys, ss, reasons, sps = [], [], [], []
    offset = 0
    # backward direction first (reversed), then the forward one without its repeated start point
    ordered = sorted(parts, key=lambda p: p[0])
    for d, res in ordered:
        reasons.append(f"{'+' if d > 0 else '-'}: {res.stop_reason}")
        if res.n_points == 0:
            continue
        if d < 0 and len(ordered) > 1:
            ys.append(res.y[::-1])
            ss.append(-res.arclength[::-1])
            N = res.n_points
            for ev in res.events:
                sps += _locate(prob, res, ev, funs, o, index=N - 2 - ev.index)
            sps += [_user_point(prob, res.y[k], N - 1 - k, label) for k, label in res.user_points]
            offset = N - 1
        else:
            skip = 1 if ys else 0
            ys.append(res.y[skip:])
            ss.append(res.arclength[skip:])
            for ev in res.events:
                sps += _locate(prob, res, ev, funs, o, index=offset + ev.index)
            sps += [_user_point(prob, res.y[k], offset + k, label) for k, label in res.user_points]
    if not ys:
        raise CurveStartError(f"{prob.kind}: the start point did not converge ({'; '.join(reasons)})")
    Y = np.vstack(ys)
    S = np.concatenate(ss)
    if prob.kind == "HB curve":
        keep = np.array([prob.q(y)[2] >= 0 for y in Y])
        Y, S = Y[keep], S[keep]
    n = prob.n
    A = np.array([prob.system.dfdx(prob.x(y), prob.par(y)) for y in Y])
    W, _ = track_eigen(A)
    n_unst = np.sum(W.real > 1e-9 * (1 + np.abs(W)), axis=1)
    extra = {prob.names[1]: Y[:, -1].copy()}
    if prob.kind == "HB curve":
        extra["omega"] = np.array([prob.q(y)[2] for y in Y])
    sps.sort(key=lambda sp: sp.index)
    return Branch(id=branch_id, parameter_name=prob.names[0], state_names=tuple(prob.system.state_names),
                  parameter=Y[:, -2].copy(), states=Y[:, :n].copy(), arclength=S, eigenvalues=W,
                  stable=n_unst == 0, n_unstable=n_unst, extra=extra, special_points=sps,
                  kind=prob.kind, stop_reason="; ".join(reasons), options=o.to_dict())


def _user_point(prob, y, index: int, label: str) -> SpecialPoint:
    """A located user point (UZ) of a fold or Hopf curve."""
    w = np.linalg.eigvals(prob.system.dfdx(prob.x(y), prob.par(y)))
    return SpecialPoint(type=PointType.UZ, index=int(index),
                        parameter={prob.names[0]: float(y[-2]), prob.names[1]: float(y[-1])},
                        state=prob.x(y).copy(), status=PointStatus.LOCATED, data={"label": label, "eigenvalues": w})


def locate_bt(system: ODESystem, x0, par0, free: tuple, tol: float, max_iter: int = 30):
    """The Bogdanov-Takens point near (x0, par0): Newton on f = 0, g = 0 (the fold curve's bordered test)
    and w^T v = 0 (its BT test) in (x, p_a, p_b), the last row's derivative by central differences.
    Returns (ok, y = (x, p_a, p_b), last step max-norm)."""
    fp = FoldProblem(system, x0, par0, free)
    y = fp.y0.copy()
    step = math.inf
    for _ in range(max_iter):
        try:
            r = np.append(fp.G(y), fp.bt_test(y))
            J = np.empty((y.size, y.size))
            J[:-1] = fp.jac(y)
            for j in range(y.size):
                h = 1e-6 * (1.0 + abs(y[j]))
                e = np.zeros(y.size)
                e[j] = h
                J[-1, j] = (fp.bt_test(y + e) - fp.bt_test(y - e)) / (2 * h)
            dy = np.linalg.solve(J, r)
        except (ValueError, ArithmeticError):       # LinAlgError is a ValueError
            return False, y, step
        if not np.all(np.isfinite(dy)):
            return False, y, step
        y = y - dy
        step = float(np.max(np.abs(dy)))
        if step <= tol * (1.0 + float(np.max(np.abs(y)))):
            return True, y, step
    return False, y, step


def _bt_on_hopf_curve(prob, y_near, span: float, o: ContinuationOptions):
    """The BT point at which a Hopf curve ends, solved from a nearby point of it (None if not found within
    a few bracket widths): the Hopf system is singular there, the fold curve's BT system is not."""
    x, par = prob.x(y_near), prob.par(y_near)
    ok, yb, step = locate_bt(prob.system, x, par, (prob.ia, prob.ib), max(o.newton_tol, 1e-3 * o.locate_tol))
    if not ok:
        return None
    moved = float(np.linalg.norm(np.concatenate([yb[:-2] - x, yb[-2:] - y_near[-2:]])))
    return (yb, step) if moved <= 10.0 * span + 1e-6 else None


def _locate(prob, res, ev, funs, o, index) -> list[SpecialPoint]:
    k = ev.index
    fun = funs[ev.name]
    loc = locate_on_curve(prob.G, prob.jac, res.y[k], res.tangent[k], res.y[k + 1],
                          lambda y, t, J: fun(y), ev.values[0], ev.values[1], o.locate_tol,
                          o.newton_tol, o.newton_max_iter)
    bt = None
    if ev.name == "BT" and prob.kind == "HB curve":
        near = res.y[k] if abs(ev.values[0]) <= abs(ev.values[1]) else res.y[k + 1]
        bt = _bt_on_hopf_curve(prob, loc["y"] if loc["located"] else near,
                               float(np.linalg.norm(res.y[k + 1] - res.y[k])), o)
    if bt is not None:
        yb, step = bt
        sb = float(res.arclength[k])
        par = prob.par(yb)                     # (x, p_a, p_b): the parameters are its last two entries
        w = np.linalg.eigvals(prob.system.dfdx(yb[:-2], par))
        return [SpecialPoint(type=PointType.BT, index=int(index),
                             parameter={prob.names[0]: float(yb[-2]), prob.names[1]: float(yb[-1])},
                             state=yb[:-2].copy(), status=PointStatus.LOCATED,
                             bracket=(sb, float(res.arclength[k + 1])), tolerance=step,
                             data={"eigenvalues": w, "test": 0.0, "frequency": 0.0,
                                   "par": par, "solved_on": "fold curve's BT system"})]
    if loc["located"]:
        y, status, tol = loc["y"], PointStatus.LOCATED, float(loc["tolerance"])
        bracket = (float(res.arclength[k] + loc["bracket"][0]), float(res.arclength[k] + loc["bracket"][1]))
    else:
        y = res.y[k] if abs(ev.values[0]) <= abs(ev.values[1]) else res.y[k + 1]
        status, tol = PointStatus.BRACKETED, None
        bracket = (float(res.arclength[k]), float(res.arclength[k + 1]))
    w = np.linalg.eigvals(prob.system.dfdx(prob.x(y), prob.par(y)))
    if ev.name == "ZH" and prob.kind == "LP curve" and not has_imaginary_pair(np.delete(w, np.argmin(np.abs(w)))):
        return []          # a real pair +-mu: neutral saddle, no bifurcation
    if ev.name == "HH":
        om = abs(prob.q(y)[2])
        rest = np.delete(w, sorted({int(np.argmin(np.abs(w - 1j * om))), int(np.argmin(np.abs(w + 1j * om)))}))
        if not has_imaginary_pair(rest):
            return []
    data = {"eigenvalues": w, "test": float(fun(y)), **prob.point_data(y)}
    return [SpecialPoint(type=PointType(ev.name), index=int(index),
                         parameter={prob.names[0]: float(y[-2]), prob.names[1]: float(y[-1])},
                         state=prob.x(y).copy(), status=status, bracket=bracket, tolerance=tol, data=data)]


def curve_from_point(system: ODESystem, par0, branch: Branch, sp: SpecialPoint, second,
                     options: ContinuationOptions, *, p2_range=(-math.inf, math.inf),
                     directions=(+1, -1), branch_id: str | None = None) -> Branch:
    """Fold curve from an LP, Hopf curve from an HB of a one-parameter `branch`, in (its parameter, second).

    `par0` is the full parameter vector of the run; the special point's parameter values overwrite it.
    """
    t = getattr(sp.type, "value", str(sp.type))
    if t not in ("LP", "HB"):
        raise ValueError(f"a two-parameter curve starts at an LP or HB point, not at a {t} point")
    par = np.array(par0, dtype=float)
    for name, v in sp.parameter.items():
        par[system.par_index(name)] = v
    free = (branch.parameter_name, second)
    bid = branch_id or f"{t}_{branch.id}_{sp.index}"
    if t == "LP":
        return continue_fold(system, sp.state, par, free, options, directions=directions, p2_range=p2_range,
                             branch_id=bid)
    return continue_hopf(system, sp.state, par, free, options, omega0=sp.data.get("frequency"),
                         directions=directions, p2_range=p2_range, branch_id=bid)
