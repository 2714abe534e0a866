"""Shared pieces of two-parameter continuation: parameter packing, second derivatives, eigen test products."""

from __future__ import annotations

import numpy as np

from ..system import ODESystem

# Central-difference step on the exact Jacobians for second derivatives, relative to 1 + |x| along a
# unit direction: truncation ~h^2 |f'''| ~ 1e-10, rounding ~eps |f'| / h ~ 1e-11.
H2 = 1e-5


class TwoPar:
    """Unknowns (x, extra..., p_a, p_b) <-> (x, par) for a system with two free parameters."""

    def __init__(self, system: ODESystem, par0, free: tuple, n_extra: int = 0):
        if len(free) != 2:
            raise ValueError(f"two-parameter continuation needs exactly two free parameters, got {free!r}")
        self.system = system
        self.ia, self.ib = system.par_index(free[0]), system.par_index(free[1])
        if self.ia == self.ib:
            raise ValueError(f"the two free parameters must differ (got {free!r})")
        self.names = (system.par_names[self.ia], system.par_names[self.ib])
        self.par0 = np.asarray(par0, dtype=float).copy()
        if self.par0.size != system.npar:
            raise ValueError(f"par0 has {self.par0.size} entries, the system has {system.npar} parameters")
        self.n = system.n
        self.n_extra = n_extra

    def pack(self, x, extra, pa, pb) -> np.ndarray:
        return np.concatenate([np.asarray(x, float), np.asarray(extra, float).ravel(), [pa, pb]])

    def x(self, y) -> np.ndarray:
        return y[: self.n]

    def extra(self, y) -> np.ndarray:
        return y[self.n: self.n + self.n_extra]

    def par(self, y) -> np.ndarray:
        p = self.par0.copy()
        p[self.ia], p[self.ib] = y[-2], y[-1]
        return p

    def fp2(self, fp: np.ndarray) -> np.ndarray:
        """Columns of f_par (or of any (.., npar) derivative) for the two free parameters."""
        return fp[:, [self.ia, self.ib]]


def dir_jacobians(system: ODESystem, x, par, v) -> tuple[np.ndarray, np.ndarray]:
    """(d(f_x v)/dx, d(f_x v)/dpar) at (x, par) for a real direction v.

    By symmetry of second derivatives d(f_x v)/dx = d/de f_x(x + e v) and d(f_x v)/dpar_j =
    d/de f_par_j(x + e v): one central difference along v of the exact Jacobians gives both blocks, unless
    the system gives them exactly (`dir_jacobians(x, par, v)`, e.g. `compiled_system.system_from_expressions`).
    """
    v = np.asarray(v, dtype=float)
    exact = getattr(system, "dir_jacobians", None)     # a system that knows its second derivatives
    if exact is not None:
        out = exact(x, par, v)
        if out is not None:
            return out
    nv = float(np.linalg.norm(v))
    if nv == 0.0:
        return np.zeros((x.size, x.size)), np.zeros((x.size, par.size))
    h = H2 * (1.0 + float(np.linalg.norm(x))) / nv
    xp, xm = x + h * v, x - h * v
    Dx = (system.dfdx(xp, par) - system.dfdx(xm, par)) / (2 * h)
    Dp = (system.dfdp(xp, par) - system.dfdp(xm, par)) / (2 * h)
    return Dx, Dp


def sum_pairs_product(w: np.ndarray) -> float:
    """Sign-carrying product over i < j of (l_i + l_j) / (1 + |l_i| + |l_j|): zero at a pair +-i omega
    (or a real pair +-mu, a neutral saddle); real for a real matrix's spectrum."""
    out = 1.0 + 0j
    for i in range(w.size):
        for j in range(i + 1, w.size):
            out *= (w[i] + w[j]) / (1.0 + abs(w[i]) + abs(w[j]))
    return float(out.real)


def has_imaginary_pair(w: np.ndarray, tol: float = 1e-6) -> bool:
    """True when w holds a pair +-i omega (omega > 0) up to tol: a genuine Hopf-type zero of the test."""
    for i in range(w.size):
        for j in range(i + 1, w.size):
            s = w[i] + w[j]
            if abs(s) <= tol * (1 + abs(w[i])) and abs(w[i].imag) > 10 * tol * (1 + abs(w[i])):
                return True
    return False
