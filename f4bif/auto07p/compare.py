"""Helpers to compare f4bif results with AUTO-07p's: orbit extrema from stored profiles, multiplier matching, relative gaps."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from f4bif.auto07p.parser import AutoSolution
from f4bif.periodic.continue_ import continue_periodic
from f4bif.periodic.hopf_start import OrbitStart


def profile_extrema(t: np.ndarray, u: np.ndarray, ncol: int, per_interval: int = 32):
    """Max and min of each state over a collocation profile stored as AUTO-07p stores it.

    `t` (NTST*NCOL+1,) and `u` (same, n) hold, per mesh interval, NCOL+1 equally spaced points of the
    interval's polynomial; the polynomial is evaluated at `per_interval` points of every interval."""
    t = np.asarray(t, float)
    u = np.asarray(u, float)
    if (t.size - 1) % ncol:
        raise ValueError(f"profile of {t.size} points is not NTST*{ncol}+1")
    ntst = (t.size - 1) // ncol
    s = np.linspace(0.0, 1.0, per_interval + 1)
    nodes = np.linspace(0.0, 1.0, ncol + 1)
    # Lagrange basis of the NCOL+1 equally spaced nodes at the sample points s
    L = np.ones((s.size, ncol + 1))
    for j in range(ncol + 1):
        for m in range(ncol + 1):
            if m != j:
                L[:, j] *= (s - nodes[m]) / (nodes[j] - nodes[m])
    vals = np.concatenate([L @ u[i * ncol:(i + 1) * ncol + 1] for i in range(ntst)], axis=0)
    return vals.max(axis=0), vals.min(axis=0)


def solution_extrema(sol: AutoSolution, per_interval: int = 32):
    """`profile_extrema` of a periodic AUTO-07p solution."""
    return profile_extrema(sol.t, sol.u, sol.ncol, per_interval)


def match_multipliers(reference: np.ndarray, other: np.ndarray) -> np.ndarray:
    """`other` reordered so that entry i is the multiplier nearest `reference[i]` (optimal assignment)."""
    reference = np.asarray(reference, complex)
    other = np.asarray(other, complex)
    if reference.shape != other.shape:
        raise ValueError(f"multiplier sets differ in size: {reference.shape} vs {other.shape}")
    cost = np.abs(reference[:, None] - other[None, :])
    rows, cols = linear_sum_assignment(cost)
    out = np.empty_like(other)
    out[rows] = other[cols]
    return out


def relative_gap(a, b, floor: float = 0.0) -> float:
    """max |a - b| / max(|b|, floor), elementwise over arrays (b is the reference)."""
    a = np.asarray(a)
    b = np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), floor)))


def f4bif_orbit_at(system, family, options, par0, free: int, p_target: float):
    """f4bif's orbit at exactly `p_target`: the family's nearest orbit corrected by f4bif at that value.

    Returns a one-orbit-and-one-step `PeriodicBranch` whose point 0 is the corrected orbit (uniform mesh
    of `options.ntst` intervals)."""
    k = int(np.argmin(np.abs(family.parameter - p_target)))
    par = np.array(par0, float)
    par[free] = p_target
    start = OrbitStart(family.mesh[k][:-1], family.profiles[k][:-1], float(family.period[k]), par)
    one = continue_periodic(system, start, free, options.replace(max_steps=1, adapt_mesh=0))
    if abs(one.parameter[0] - p_target) > 1e-12 * max(1.0, abs(p_target)):
        raise RuntimeError(f"orbit correction moved the parameter from {p_target!r} to {one.parameter[0]!r}")
    return one


def multipliers_by_integration(system, x0, par, period: float, rtol: float = 1e-12) -> np.ndarray:
    """Floquet multipliers of the orbit through x0 by integrating the variational equations over one
    period (DOP853, exact Jacobian): an oracle independent of either code's collocation."""
    from scipy.integrate import solve_ivp  # deferred: scipy.integrate only for this check
    n = system.n
    par = np.asarray(par, float)

    def rhs(t, y):
        x = y[:n]
        return np.concatenate([system.rhs(x, par), (system.dfdx(x, par) @ y[n:].reshape(n, n)).ravel()])

    out = solve_ivp(rhs, (0.0, float(period)), np.concatenate([np.asarray(x0, float), np.eye(n).ravel()]),
                    method="DOP853", rtol=rtol, atol=rtol)
    if not out.success:
        raise RuntimeError(f"variational integration failed: {out.message}")
    return np.linalg.eigvals(out.y[n:, -1].reshape(n, n))


def family_multipliers_at(family, p_target: float, reference: np.ndarray, k: int = 4) -> np.ndarray:
    """The family's own Floquet multipliers (on its adapted meshes) interpolated to `p_target`.

    The `k` orbits nearest in the parameter (a stretch where it is monotone) each have their multipliers
    ordered as `reference`; each is then interpolated by the Lagrange polynomial through the k points."""
    p = np.asarray(family.parameter, float)
    order = np.argsort(np.abs(p - p_target))
    idx = np.sort(order[:k])
    if np.any(np.diff(idx) != 1) or not (np.all(np.diff(p[idx]) > 0) or np.all(np.diff(p[idx]) < 0)):
        raise ValueError(f"no monotone stretch of {k} consecutive orbits around {p_target!r}")
    if not min(p[idx]) <= p_target <= max(p[idx]):
        raise ValueError(f"{p_target!r} is outside the orbits {p[idx]}")
    mus = np.array([match_multipliers(reference, family.multipliers[i]) for i in idx])
    out = np.zeros(mus.shape[1], complex)
    for a, i in enumerate(idx):
        w = np.prod([(p_target - p[j]) / (p[i] - p[j]) for j in idx if j != i])
        out += w * mus[a]
    return out
