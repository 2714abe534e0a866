"""Test functions and location of folds (LP), Hopf points (HB) and branch points (BP) on equilibrium branches."""

from __future__ import annotations

import numpy as np

from .curve import locate_on_curve
from .lyapunov import first_lyapunov
from .options import ContinuationOptions, Detection
from .system import ODESystem
from f4bif.results import PointStatus, PointType, SpecialPoint

# a complex eigenvalue needs Im > OMEGA_MIN * (1 + |lambda|) to count as one of a Hopf pair
OMEGA_MIN = 1e-8


def lp_test(y, t, J) -> float:
    """Fold test function: the free-parameter component of the unit tangent."""
    return float(t[-1])


def bp_test(y, t, J) -> float:
    """Branch-point test function: det [f_x f_p; t^T] (changes sign at a simple BP, not at a fold)."""
    return float(np.linalg.det(np.vstack([J, t[None, :]])))


def _tracked_re(n: int, lam_ref: list):
    """Re of the eigenvalue (Im > 0) of f_x nearest to the last one seen: the HB test function."""
    def fun(y, t, J):
        w = np.linalg.eigvals(J[:, :n])
        up = w[w.imag > 0]
        if up.size == 0:
            return np.nan
        lam = up[np.argmin(np.abs(up - lam_ref[0]))]
        lam_ref[0] = lam
        return float(lam.real)
    return fun


def hopf_candidates(eigvals: np.ndarray) -> list[tuple[int, int]]:
    """(k, j): eigenvalue column j (Im > 0 at k and k+1) has a real part that changes sign between k and k+1.

    Real pairs +-mu (neutral saddles) never count: only complex eigenvalues are followed. Where no column
    changes sign but the number of complex eigenvalues with Re > 0 does (the ordering lost the crossing
    pair), the complex one at k nearest the imaginary axis is taken. Sorted by k, then j.
    """
    E = np.asarray(eigvals)
    if E.shape[0] < 2:
        return []
    c = E.imag > OMEGA_MIN * (1 + np.abs(E))                   # complex with Im > 0, per point and column
    s = np.sign(E.real)
    hit = c[:-1] & c[1:] & (s[:-1] * s[1:] < 0)
    n_pos = np.sum(c & (E.real > 0), axis=1)
    n_c = np.sum(c, axis=1)
    lost = ~hit.any(axis=1) & (n_pos[:-1] != n_pos[1:]) & (n_c[:-1] == n_c[1:]) & c[:-1].any(axis=1)
    out = [(int(k), int(j)) for k, j in zip(*np.nonzero(hit))]
    if lost.any():
        j_near = np.argmin(np.where(c[:-1], np.abs(E.real[:-1]), np.inf), axis=1)
        out += [(int(k), int(j_near[k])) for k in np.nonzero(lost)[0]]
        out.sort(key=lambda kj: kj[0])                           # stable: columns stay in order per k
    return out


def bp_values(ts: np.ndarray, Js: np.ndarray) -> np.ndarray:
    """`bp_test` at every point of a branch: det [f_x f_p; t^T] of the stacked (N, n+1, n+1) matrices."""
    ts, Js = np.asarray(ts, dtype=float), np.asarray(Js, dtype=float)
    return np.linalg.det(np.concatenate([Js, ts[:, None, :]], axis=1))


def _sign_changes(v: np.ndarray, floor: float) -> list[int]:
    """k where v changes sign between k and k+1 (both values above `floor` in magnitude)."""
    s = np.sign(v)
    big = np.abs(v) > floor
    return [int(k) for k in np.nonzero((s[:-1] * s[1:] < 0) & big[:-1] & big[1:])[0]]


def refine_bp(jac, y0: np.ndarray, tol: float, max_iter: int = 12, h_rel: float = 1e-6):
    """Newton on the branch-point system  G(y) + beta psi = 0, G_y^T psi = 0, psi.psi = 1  (2n+2 unknowns).

    Regular at a simple BP (where beta = 0); G is not needed beyond G_y because the first block is solved
    through jac's consistency: the residual uses G itself, passed as jac.G. The y-derivative of G_y^T psi
    is a central difference of the exact Jacobian (step h_rel relative). Returns (ok, y, step_norm).
    """
    G = jac.G
    y = np.array(y0, dtype=float)
    m1 = y.size
    n = m1 - 1
    J = jac(y)
    u, _, _ = np.linalg.svd(J)
    psi = u[:, -1]
    beta = 0.0
    step = np.inf
    for _ in range(max_iter):
        J = jac(y)
        F = np.concatenate([G(y) + beta * psi, J.T @ psi, [psi @ psi - 1.0]])
        h = h_rel * (1.0 + np.linalg.norm(y))
        D = np.empty((m1, m1))
        for j in range(m1):
            e = np.zeros(m1)
            e[j] = h
            D[:, j] = ((jac(y + e) - jac(y - e)).T @ psi) / (2 * h)
        A = np.zeros((2 * m1, 2 * m1))
        A[:n, :m1] = J
        A[:n, m1] = psi
        A[:n, m1 + 1:] = beta * np.eye(n)
        A[n:n + m1, :m1] = D
        A[n:n + m1, m1 + 1:] = J.T
        A[-1, m1 + 1:] = 2 * psi
        try:
            dz = np.linalg.solve(A, F)
        except np.linalg.LinAlgError:
            return False, y, step
        if not np.all(np.isfinite(dz)):
            return False, y, step
        y = y - dz[:m1]
        beta -= dz[m1]
        psi = psi - dz[m1 + 1:]
        step = float(np.max(np.abs(dz)))
        if step <= tol:
            return True, y, step
    return False, y, step


def find_special_points(system: ODESystem, G, jac, ys, ts, Js, arclength, eigvals, par, ifree: int,
                        options: ContinuationOptions) -> list[SpecialPoint]:
    """Detect (sign changes) and locate LP, HB and BP between consecutive points of a merged branch.

    `ys` (N, n+1) are (x, p_free) points, `ts` their unit tangents along increasing arclength,
    `Js` the (n, n+1) Jacobians [f_x f_p]; `par` is the full parameter vector (free entry overwritten).
    """
    o = options
    if o.detection == Detection.OFF or not o.detect or ys.shape[0] < 2:
        return []
    n = ys.shape[1] - 1
    name = system.par_names[ifree]
    cands: list[tuple[PointType, int, object, float, float]] = []
    if PointType.LP in o.detect:
        v = np.asarray(ts, dtype=float)[:, -1]                  # lp_test at every point
        cands += [(PointType.LP, k, lp_test, v[k], v[k + 1]) for k in _sign_changes(v, 1e-12)]
    if PointType.BP in o.detect:
        v = bp_values(ts, Js)
        scale = np.max(np.abs(v)) if v.size else 1.0
        cands += [(PointType.BP, k, bp_test, v[k], v[k + 1]) for k in _sign_changes(v, 1e-14 * scale)]
    if PointType.HB in o.detect:
        for k, j in hopf_candidates(eigvals):
            ref = [eigvals[k, j]]
            fun = _tracked_re(n, ref)
            fb = fun(ys[k + 1], ts[k + 1], Js[k + 1])      # the same eigenvalue followed to point k+1
            ref[0] = eigvals[k, j]
            if eigvals[k, j].real * fb < 0:
                cands.append((PointType.HB, k, fun, eigvals[k, j].real, fb))
    out = []
    for typ, k, fun, fa, fb in sorted(cands, key=lambda c: (c[1], c[0].value)):
        sp = _locate(system, G, jac, ys, ts, arclength, k, typ, fun, fa, fb, par, ifree, name, o)
        if sp is not None:
            out.append(sp)
    return out


def _locate(system, G, jac, ys, ts, arclength, k, typ, fun, fa, fb, par, ifree, name, o):
    s0 = float(arclength[k])
    if o.detection == Detection.LOCATE:
        loc = locate_on_curve(G, jac, ys[k], ts[k], ys[k + 1], fun, fa, fb, o.locate_tol, o.newton_tol,
                              o.newton_max_iter)
    else:
        loc = dict(located=False, y=None)
    if typ == PointType.BP and o.detection == Detection.LOCATE:
        # near a BP the corrector may land on the crossing branch: finish on the BP system itself
        guess = loc["y"] if loc.get("y") is not None else 0.5 * (ys[k] + ys[k + 1])
        jac_g = _with_G(jac, G)
        ok, yb, step = refine_bp(jac_g, guess, max(o.newton_tol, 1e-3 * o.locate_tol))
        span = np.linalg.norm(ys[k + 1] - ys[k])
        if ok and np.linalg.norm(yb - guess) <= span:
            sb = float(ts[k] @ (yb - ys[k]))
            loc = dict(located=True, y=yb, J=jac(yb), t=ts[k], bracket=(sb, sb), tolerance=step)
        else:
            loc = dict(located=False, y=None)
    if loc["located"]:
        y, J, status = loc["y"], loc["J"], PointStatus.LOCATED
        bracket = (s0 + loc["bracket"][0], s0 + loc["bracket"][1])
        tol = float(loc["tolerance"])
    else:
        # bracketed only: report the end of the interval with the smaller test value
        i = k if abs(fa) <= abs(fb) else k + 1
        y, J, status = ys[i], jac(ys[i]), PointStatus.BRACKETED
        bracket = (s0, float(arclength[k + 1]))
        tol = None
    x, p = y[:-1].copy(), float(y[-1])
    full = np.array(par, dtype=float)
    full[ifree] = p
    A = J[:, :-1]
    w = np.linalg.eigvals(A)
    data: dict = {"eigenvalues": w}
    if typ == PointType.HB:
        up = w[w.imag > OMEGA_MIN * (1 + np.abs(w))]
        if up.size == 0:
            return None                       # the pair became real: a neutral saddle, not a Hopf point
        lam = up[np.argmin(np.abs(up.real))]
        omega = float(lam.imag)
        ww, V = np.linalg.eig(A)
        q = V[:, int(np.argmin(np.abs(ww - lam)))]
        q = q / np.linalg.norm(q)
        q = q * (np.abs(q[np.argmax(np.abs(q))]) / q[np.argmax(np.abs(q))])
        data.update(frequency=omega, eigenvector=q, critical_eigenvalue=complex(lam))
        try:
            data["lyapunov"] = first_lyapunov(system, x, full, omega, A)
        except np.linalg.LinAlgError:
            data["lyapunov"] = float("nan")
    elif typ == PointType.BP:
        t = loc.get("t") if loc["located"] else ts[k]
        data["tangent"] = np.asarray(t, float)
    return SpecialPoint(type=typ, index=int(k), parameter={name: p}, state=x, status=status,
                        bracket=bracket, tolerance=tol, data=data)


def _with_G(jac, G):
    """jac with the residual function attached (refine_bp needs both)."""
    def j(y):
        return jac(y)
    j.G = G
    return j
