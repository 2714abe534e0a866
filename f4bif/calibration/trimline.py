"""Symmetric trim line parameterised by alpha (the alpha <-> delta_stab swap), its eigenvalues and its Hopf point."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

# state indices
P, Q, R, ALPHA, BETA, V, PHI, THETA = range(8)
LATERAL = (P, R, BETA, PHI)


class TrimLineError(RuntimeError):
    """Newton on the symmetric trim equations did not converge."""


@dataclass
class TrimPoint:
    alpha: float
    x: np.ndarray          # 8-state, internal units
    u: np.ndarray          # 5 controls, internal units
    eig: np.ndarray        # eigenvalues of jac_x, sorted by real part (descending)


def _residual(model, alpha, z, u_fixed, free):
    vt, th, c = z
    x = np.array([0, 0, 0, alpha, 0, vt, 0, th], dtype=complex if np.iscomplexobj(z) else float)
    u = np.array(u_fixed, dtype=x.dtype)
    u[free] = c
    f = model.f(x, u)
    return np.array([f[ALPHA], f[V], f[Q]]), x, u


def symmetric_trim(model, alpha: float, u_fixed, free: int = 0, guess=(100.0, 0.1, -0.1),
                   tol: float = 1e-11, max_iter: int = 30) -> TrimPoint:
    """Solve alpha_dot = V_dot = q_dot = 0 at p=q=r=beta=phi=0 for (V, theta, u[free]) at given alpha."""
    z = np.array(guess, dtype=float)
    for _ in range(max_iter):
        g, _, _ = _residual(model, alpha, z, u_fixed, free)
        J = np.empty((3, 3))
        for j in range(3):
            zc = z.astype(complex)
            zc[j] += 1e-30j
            J[:, j] = np.imag(_residual(model, alpha, zc, u_fixed, free)[0]) / 1e-30
        dz = np.linalg.solve(J, -g)
        dz[0] = np.clip(dz[0], -0.5 * z[0], 0.5 * z[0])
        z = z + dz
        if np.max(np.abs(dz / np.array([max(abs(z[0]), 1.0), 1.0, 1.0]))) < tol:
            break
    else:
        raise TrimLineError(f"symmetric trim at alpha = {np.degrees(alpha):.3f} deg did not converge")
    _, x, u = _residual(model, alpha, z, u_fixed, free)
    x, u = np.real(x), np.real(u)
    if x[V] <= 0:
        raise TrimLineError(f"symmetric trim at alpha = {np.degrees(alpha):.3f} deg gave V = {x[V]:.3g} m/s")
    ev = np.linalg.eigvals(model.jac_x(x, u))
    return TrimPoint(alpha, x, u, ev[np.argsort(-ev.real)])


def trim_line(model, alphas, u_fixed, free: int = 0, guess=(250.0, 0.05, 0.0)) -> list[TrimPoint]:
    """Trim points along increasing |alpha| steps, each started from its neighbour."""
    pts, g = [], guess
    for a in alphas:
        tp = symmetric_trim(model, a, u_fixed, free, g)
        g = (tp.x[V], tp.x[THETA], tp.u[free])
        pts.append(tp)
    return pts


def oscillatory_growth(tp_or_ev, min_freq: float = 0.3) -> float:
    """Largest real part over complex pairs with |Im| > min_freq (rad/s)."""
    ev = tp_or_ev.eig if isinstance(tp_or_ev, TrimPoint) else tp_or_ev
    c = ev[np.abs(ev.imag) > min_freq]
    return float(np.max(c.real)) if c.size else -np.inf


@dataclass
class HopfOnLine:
    alpha: float
    control: float
    frequency: float
    x: np.ndarray
    u: np.ndarray
    eigenvector: np.ndarray      # complex, normalised to unit max modulus
    lateral_share: float         # |v| share of p, r, beta, phi (scaled states, see below)


def hopf_on_line(model, a_lo: float, a_hi: float, u_fixed, free: int = 0, guess=(120.0, 0.1, -0.1),
                 xtol: float = 1e-12) -> HopfOnLine:
    """Locate (brentq to xtol in alpha) the crossing of the least-damped complex pair between a_lo and a_hi."""
    cache = {"g": guess}

    def g(a):
        tp = symmetric_trim(model, a, u_fixed, free, cache["g"])
        cache["g"] = (tp.x[V], tp.x[THETA], tp.u[free])
        return oscillatory_growth(tp)

    a = brentq(g, a_lo, a_hi, xtol=xtol)
    tp = symmetric_trim(model, a, u_fixed, free, cache["g"])
    w, vecs = np.linalg.eig(model.jac_x(tp.x, tp.u))
    k = int(np.argmin(np.where(w.imag > 0.3, np.abs(w.real), np.inf)))
    v = vecs[:, k]
    # angles and rates compared in rad, rad/s; V scaled by itself so a 1 % speed change counts as 0.01
    s = v.copy()
    s[V] = v[V] / tp.x[V]
    s = s / np.max(np.abs(s))
    share = float(np.sum(np.abs(s[list(LATERAL)]) ** 2) / np.sum(np.abs(s) ** 2))
    return HopfOnLine(a, float(tp.u[free]), float(abs(w[k].imag)), tp.x, tp.u, s, share)


def stable_intervals(points: list[TrimPoint], tol: float = 0.0) -> list[tuple[float, float]]:
    """Alpha intervals (ends at sample points) where every eigenvalue has real part < tol."""
    out, start, prev = [], None, None
    for tp in points:
        st = np.max(tp.eig.real) < tol
        if st and start is None:
            start = tp.alpha
        if not st and start is not None:
            out.append((start, prev))
            start = None
        prev = tp.alpha
    if start is not None:
        out.append((start, prev))
    return out
