"""Test functions of LPC, PD, NS and BP bifurcations of cycles and their location by a safeguarded secant."""

from __future__ import annotations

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
    i, j = np.triu_indices(m.size, 1)
    return _bounded_product(m[i] * m[j] - 1.0)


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
                par_of: Callable[[object], float], tol: float, max_iter: int, pa=None, pb=None):
    """Root of fun(s) in (a, b) with fa * fb < 0 by the Illinois secant, bisecting when it stalls.

    `fun(s)` returns (value, point), or (nan, None) on failure; `pa`, `pb` are the points at a and b.
    Stops when the bracket in s is narrower than `tol` (or the value is exactly 0). Returns
    (s, point, converged, width) with width the difference of the free parameter across the bracket.
    """
    side = 0
    best = None
    width = np.inf
    for it in range(max_iter):
        if it % 3 == 2:                        # every third step a bisection: guaranteed progress
            s = 0.5 * (a + b)
        else:
            s = b - fb * (b - a) / (fb - fa)
            if not (min(a, b) < s < max(a, b)):
                s = 0.5 * (a + b)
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
        if pa is not None and pb is not None:
            width = abs(par_of(pa) - par_of(pb))
        if abs(b - a) < tol:
            return s, pt, True, width
    return s, best, False, width
