"""Tracing fold and Hopf curves in two parameters with the shared tracer, and locating codim-2 points on them."""

from __future__ import annotations

import math

import numpy as np

from ..curve import locate_on_curve, trace_curve
from ..eigen import track_eigen
from ..options import ContinuationOptions
from ..system import ODESystem
from f4bif.results import Branch, PointStatus, PointType, SpecialPoint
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
    events = {k: (lambda f: (lambda y, t, J: f(y)))(f) for k, f in funs.items()}
    parts = []
    for d in directions:
        _restore(prob, borders)
        last = {"y": None}

        def monitor(y, t, J, _last=last):
            prob.refresh(y)
            _last["y"] = y
            return None

        def stop(y, _last=last):
            if not lo <= y[-1] <= hi:
                return f"second parameter {prob.names[1]} left [{lo:g}, {hi:g}]"
            if prob.kind == "HB curve" and _last["y"] is not None and prob.q(_last["y"])[2] < 0:
                return "Bogdanov-Takens point passed (omega < 0)"
            return None

        res = trace_curve(prob.G, prob.jac, prob.y0, options, direction=d, par_index=-2, stop=stop,
                          monitor=monitor, events=events)
        parts.append((d, res))
    return _merge(prob, parts, funs, options, branch_id)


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
            offset = N - 1
        else:
            skip = 1 if ys else 0
            ys.append(res.y[skip:])
            ss.append(res.arclength[skip:])
            for ev in res.events:
                sps += _locate(prob, res, ev, funs, o, index=offset + ev.index)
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


def _locate(prob, res, ev, funs, o, index) -> list[SpecialPoint]:
    k = ev.index
    fun = funs[ev.name]
    loc = locate_on_curve(prob.G, prob.jac, res.y[k], res.tangent[k], res.y[k + 1],
                          lambda y, t, J: fun(y), ev.values[0], ev.values[1], o.locate_tol,
                          o.newton_tol, o.newton_max_iter)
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
