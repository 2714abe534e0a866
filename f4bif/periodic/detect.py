"""Test functions of LPC, PD, NS and BP bifurcations of cycles and their location by a safeguarded secant."""

from __future__ import annotations

from functools import lru_cache
from typing import Callable

import numpy as np

from f4bif.results import PointType


def psi_lpc(tangent_p: float) -> float:
    """Fold of cycles: the free-parameter component of the unit tangent changes sign."""
    return float(tangent_p)


def _bounded_product(factors: np.ndarray) -> float:
    """Real part of the product of factors each divided by max(1, |factor|): the sign and the zeros of
    the plain product, without overflow when some multipliers are large."""
    f = np.asarray(factors, dtype=complex)
    return float(np.real(np.prod(f / np.maximum(1.0, np.abs(f)))))


def psi_pd(mu: np.ndarray) -> float:
    """Period doubling: prod over non-trivial multipliers of (mu + 1) (a real multiplier crosses -1)."""
    return _bounded_product(mu[1:] + 1.0)


def psi_ns(mu: np.ndarray) -> float:
    """Torus (Neimark-Sacker): prod over pairs i < j of non-trivial multipliers of (mu_i mu_j - 1)
    (factors bounded as in `_bounded_product`).

    Zero when a complex pair crosses the unit circle (and at a neutral saddle, mu_i mu_j = 1 with real
    multipliers, which `is_ns` rejects).
    """
    m = mu[1:]
    if m.size < 2:
        return 1.0
    i, j = _pairs(m.size)
    return _bounded_product(m[i] * m[j] - 1.0)


@lru_cache(maxsize=16)
def _pairs(k: int) -> tuple[np.ndarray, np.ndarray]:
    """The index pairs i < j of k multipliers (`np.triu_indices(k, 1)`), made once per k."""
    i, j = np.triu_indices(k, 1)
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def psi_bp(det: tuple[float, float] | None, ref: float | None = None) -> float:
    """Branch point of cycles: the determinant of the extended Jacobian (collocation, periodicity, phase and
    arclength rows) changes sign. `det` is its (sign, log|det|); the value is the sign times
    exp(log|det| - ref) (exponent clipped to +-700), the plain sign without `ref`; nan without `det`."""
    if det is None:
        return float("nan")
    sign, logdet = det
    if ref is None:
        return float(sign)
    return float(sign * np.exp(np.clip(logdet - ref, -700.0, 700.0)))


def is_bp(mu: np.ndarray, tol: float = 1e-3) -> bool:
    """A non-trivial real multiplier within `tol` of +1 (the second one at +1 of a branch point)."""
    m = mu[1:]
    return bool(np.any((np.abs(m.imag) < tol) & (np.abs(m.real - 1.0) < tol)))


def is_pd(mu: np.ndarray, tol: float = 1e-3) -> bool:
    """A real multiplier within `tol` of -1."""
    m = mu[1:]
    return bool(np.any((np.abs(m.imag) < tol) & (np.abs(m.real + 1.0) < tol)))


def is_ns(mu: np.ndarray, tol: float = 1e-3) -> bool:
    """A non-real multiplier within `tol` of the unit circle (excludes +-1)."""
    m = mu[1:]
    return bool(np.any((np.abs(m.imag) > tol) & (np.abs(np.abs(m) - 1.0) < tol)))


def ns_angle(mu: np.ndarray) -> float | None:
    """The argument (rad, in (0, pi)) of the critical NS multiplier, or None."""
    m = mu[1:]
    cand = m[m.imag > 0]
    if cand.size == 0:
        return None
    return float(np.angle(cand[np.argmin(np.abs(np.abs(cand) - 1.0))]))


def test_functions(mu: np.ndarray, tangent_p: float, detect, det: tuple[float, float] | None = None) -> dict:
    """Values of the enabled test functions at one orbit (`det`: (sign, log|det|) of the extended
    Jacobian, needed for BP; its value here is the sign)."""
    out = {}
    if PointType.LPC in detect:
        out[PointType.LPC] = psi_lpc(tangent_p)
    if PointType.PD in detect:
        out[PointType.PD] = psi_pd(mu)
    if PointType.NS in detect:
        out[PointType.NS] = psi_ns(mu)
    if PointType.BP in detect:
        out[PointType.BP] = psi_bp(det)
    return out


def locate_root(fun: Callable[[float], tuple[float, object]], a: float, b: float, fa: float, fb: float,
                par_of: Callable[[object], float], tol: float, max_iter: int, pa=None, pb=None,
                ftol: float = 0.0):
    """Root of fun(s) in (a, b) with fa * fb < 0 by the Illinois secant, bisecting when it stalls.

    `fun(s)` returns (value, point), or (nan, None) on failure; `pa`, `pb` are the points at a and b.
    Stops when the bracket in s is narrower than `tol` (or the value is exactly 0); with `ftol` > 0, when
    |value| <= ftol instead (or the bracket is narrower than 1e-6 tol). The Illinois rule (halving the
    value kept at an end that did not move twice running) closes the bracket from both sides; a
    bisection follows any three steps that neither halved the bracket nor cut the smallest |value|
    tenfold, and a secant point that falls outside it. The point returned is that of the secant through
    the final bracket's ends (their values unhalved), one more evaluation. Returns (s, point, converged,
    width) with width the difference of the free parameter across the bracket.
    """
    side = 0
    best = None
    width = np.inf
    w_ref = abs(b - a)                         # the bracket's width three steps ago
    seen = {a: (fa,), b: (fb,)}                # the true (unhalved) values at the points met
    f_small = min(abs(fa), abs(fb))            # the smallest |value| so far, and three steps ago
    f_ref = f_small
    for it in range(max_iter):
        if it % 3 == 2 and abs(b - a) > 0.5 * w_ref and f_small > 0.1 * f_ref:
            s = 0.5 * (a + b)                  # three steps that neither halved the bracket nor cut |value| tenfold
        else:
            s = b - fb * (b - a) / (fb - fa)
            if not (min(a, b) < s < max(a, b)):
                s = 0.5 * (a + b)
        if it % 3 == 2:
            w_ref, f_ref = abs(b - a), f_small
        fs, pt = fun(s)
        if pt is None or not np.isfinite(fs):
            s = 0.5 * (a + b)
            fs, pt = fun(s)
            if pt is None or not np.isfinite(fs):
                return s, best, False, width
        best = pt
        if fs == 0.0:
            return s, pt, True, 0.0
        if np.sign(fs) == np.sign(fb):
            b, fb, pb = s, fs, pt
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa, pa = s, fs, pt
            if side == 1:
                fb *= 0.5
            side = 1
        seen[s] = (fs,)
        f_small = min(f_small, abs(fs))
        if pa is not None and pb is not None:
            width = abs(par_of(pa) - par_of(pb))
        if ftol > 0.0 and abs(fs) <= ftol:
            return s, pt, True, width
        if abs(b - a) < (tol if ftol <= 0.0 else 1e-6 * tol):
            # the secant of the true values at the final bracket's ends
            va, vb = seen.get(a), seen.get(b)
            if va is not None and vb is not None and va[0] != vb[0]:
                s2 = b - vb[0] * (b - a) / (vb[0] - va[0])
                if min(a, b) < s2 < max(a, b):
                    f2, p2 = fun(s2)
                    if p2 is not None and np.isfinite(f2):
                        return s2, p2, True, width
            if s == a and vb is not None and abs(vb[0]) < abs(fs):
                return b, pb, True, width
            if s == b and va is not None and abs(va[0]) < abs(fs):
                return a, pa, True, width
            return s, pt, True, width
    return s, best, False, width
