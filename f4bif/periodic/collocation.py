"""Orthogonal collocation of periodic orbits: Lagrange bases on NTST intervals, residual and sparse Jacobian.

The orbit u(t), t in [0, 1], solves u' = T f(u, p). Each mesh interval [t_i, t_i+1] carries NCOL+1
equidistant nodes (shared at interval ends, so NTST*NCOL+1 nodes in all) and NCOL Gauss-Legendre
collocation points, as in AUTO-07p. The unknown vector is y = (U.ravel(), T, p) with U of shape
(NTST*NCOL+1, n); equations are the collocation residuals, periodicity u(0) = u(1), the integral phase
condition against a reference orbit and (added by the continuation) the pseudo-arclength condition.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import factorial

import numpy as np
import scipy.sparse as sp

from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.condensed import CompiledCondensedLU, CondensedLU


@lru_cache(maxsize=16)
def reference_basis(ncol: int):
    """Lagrange basis on the nodes j/ncol of [0, 1], evaluated at the Gauss points.

    Returns (z, w, L, D, node_w, dn): Gauss points and weights on [0, 1]; L[k, j] and D[k, j] the basis
    and its derivative at z_k; node_w[j] = integral of basis j over [0, 1]; dn[j] its ncol-th derivative.
    """
    if ncol < 2:
        raise ValueError(f"ncol ({ncol}) must be >= 2")
    g, gw = np.polynomial.legendre.leggauss(ncol)
    z = 0.5 * (g + 1.0)
    w = 0.5 * gw
    tau = np.arange(ncol + 1) / ncol
    P = np.polynomial.polynomial
    L = np.empty((ncol, ncol + 1))
    D = np.empty((ncol, ncol + 1))
    node_w = np.empty(ncol + 1)
    dn = np.empty(ncol + 1)
    for j in range(ncol + 1):
        others = np.delete(tau, j)
        c = P.polyfromroots(others) / np.prod(tau[j] - others)
        L[:, j] = P.polyval(z, c)
        D[:, j] = P.polyval(z, P.polyder(c))
        ci = P.polyint(c)
        node_w[j] = P.polyval(1.0, ci) - P.polyval(0.0, ci)
        dn[j] = factorial(ncol) / np.prod(tau[j] - others)
    return z, w, L, D, node_w, dn


def lagrange_at(ncol: int, s: np.ndarray) -> np.ndarray:
    """Basis values l_j(s) for local coordinates s (any shape) -> (..., ncol+1)."""
    tau = np.arange(ncol + 1) / ncol
    s = np.asarray(s, dtype=float)
    den = tau[:, None] - tau[None, :]                       # (j, m)
    np.fill_diagonal(den, 1.0)
    fac = (s[..., None, None] - tau[None, :]) / den          # (..., j, m)
    jj = np.arange(ncol + 1)
    fac[..., jj, jj] = 1.0
    out = np.ones(s.shape + (ncol + 1,))
    for m in range(ncol + 1):                               # the product over m in the loop's order
        out *= fac[..., m]
    return out


@dataclass
class Mesh:
    """Mesh of NTST intervals on [0, 1] (t[0] = 0, t[-1] = 1) with NCOL collocation points each."""

    t: np.ndarray
    ncol: int

    @property
    def ntst(self) -> int:
        return self.t.size - 1

    @property
    def h(self) -> np.ndarray:
        return np.diff(self.t)

    @property
    def n_nodes(self) -> int:
        return self.ntst * self.ncol + 1

    def node_times(self) -> np.ndarray:
        """Normalised times of all NTST*NCOL+1 nodes."""
        frac = np.arange(self.ncol) / self.ncol
        tt = (self.t[:-1, None] + self.h[:, None] * frac[None, :]).ravel()
        return np.append(tt, 1.0)

    def node_weights(self) -> np.ndarray:
        """Quadrature weights on the nodes: integral over [0, 1] = sum_m w_m g(u_m)."""
        _, _, _, _, node_w, _ = reference_basis(self.ncol)
        wts = np.zeros(self.n_nodes)
        idx = np.arange(self.ntst)[:, None] * self.ncol + np.arange(self.ncol + 1)[None, :]
        np.add.at(wts, idx, self.h[:, None] * node_w[None, :])
        return wts

    def interval_nodes(self, U: np.ndarray) -> np.ndarray:
        """(NTST, NCOL+1, n) node values of each interval."""
        idx = np.arange(self.ntst)[:, None] * self.ncol + np.arange(self.ncol + 1)[None, :]
        return U[idx]

    def evaluate(self, U: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The collocation polynomial U at normalised times in [0, 1] -> (len(times), n)."""
        times = np.mod(np.asarray(times, dtype=float), 1.0)
        from f4bif.periodic import kernels  # deferred: numba, imported when an orbit is first computed
        U = np.asarray(U)
        if kernels.AVAILABLE and U.dtype == np.float64 and U.ndim == 2 and times.ndim == 1:
            out = np.empty((times.size, U.shape[1]))
            kernels._evaluate(np.ascontiguousarray(self.t, dtype=float), np.ascontiguousarray(self.h, dtype=float),
                              self.ncol, np.ascontiguousarray(U), times, out)
            return out
        i = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.ntst - 1)
        s = (times - self.t[i]) / self.h[i]
        lv = lagrange_at(self.ncol, s)                       # (M, ncol+1)
        nodes = self.interval_nodes(U)[i]                    # (M, ncol+1, n)
        return np.einsum("mj,mjc->mc", lv, nodes)


class Collocation:
    """Residual and sparse Jacobian of the collocation system for one system, mesh and free parameter."""

    def __init__(self, rhs: BatchedRHS, mesh: Mesh, free: int):
        self.rhs = rhs
        self.mesh = mesh
        self.free = free
        self.n = rhs.n
        z, w, L, D, node_w, dn = reference_basis(mesh.ncol)
        self.z, self.w, self.L, self.D = z, w, L, D
        self.nU = mesh.n_nodes * self.n
        self.size = self.nU + 2            # unknowns: U, T, p
        self._h = np.ascontiguousarray(mesh.h, dtype=float)
        self._pattern()

    # ---- layout helpers -------------------------------------------------------------------------
    def split(self, y: np.ndarray):
        return y[: self.nU].reshape(self.mesh.n_nodes, self.n), y[self.nU], y[self.nU + 1]

    def join(self, U: np.ndarray, T: float, p: float) -> np.ndarray:
        return np.concatenate([np.ravel(U), [T, p]])

    def par_vector(self, par0: np.ndarray, p: float) -> np.ndarray:
        par = np.array(par0, dtype=float, copy=True)
        par[self.free] = p
        return par

    def at_points(self, U: np.ndarray):
        """Values and derivatives (d/dt, normalised time) at all collocation points -> 2 x (NTST, NCOL, n)."""
        nodes = self.mesh.interval_nodes(U)
        ucol = np.einsum("kj,ijc->ikc", self.L, nodes)
        dcol = np.einsum("kj,ijc->ikc", self.D, nodes) / self.mesh.h[:, None, None]
        return ucol, dcol

    def phase_gradient(self, Uref: np.ndarray) -> np.ndarray:
        """Gradient g (n_nodes, n) of the phase integral  int_0^1 <u, u_ref'> dt = sum g * U."""
        m = self.mesh
        from f4bif.periodic import kernels  # deferred: numba, imported when an orbit is first computed
        if kernels.AVAILABLE:
            g = np.empty((m.n_nodes, self.n))
            kernels._phase_gradient(self.L, self.D, self.w, np.ascontiguousarray(Uref, dtype=float), g)
            return g
        _, dref = self.at_points(Uref)
        contrib = np.einsum("k,kj,ikc->ijc", self.w, self.L, dref) * m.h[:, None, None]
        g = np.zeros((m.n_nodes, self.n))
        idx = np.arange(m.ntst)[:, None] * m.ncol + np.arange(m.ncol + 1)[None, :]
        np.add.at(g, idx, contrib)
        return g

    # ---- sparsity pattern (fixed for a mesh) ------------------------------------------------------
    def _pattern(self) -> None:
        m, n = self.mesh, self.n
        ntst, ncol = m.ntst, m.ncol
        i = np.arange(ntst)[:, None, None, None, None]
        k = np.arange(ncol)[None, :, None, None, None]
        j = np.arange(ncol + 1)[None, None, :, None, None]
        c = np.arange(n)[None, None, None, :, None]
        d = np.arange(n)[None, None, None, None, :]
        shape = (ntst, ncol, ncol + 1, n, n)
        self._blk_rows = np.broadcast_to((i * ncol + k) * n + c, shape).ravel()
        self._blk_cols = np.broadcast_to((i * ncol + j) * n + d, shape).ravel()
        self.n_colloc = ntst * ncol * n
        self._eye_n = np.eye(n)

    # ---- residual and Jacobian --------------------------------------------------------------------
    def residual(self, y: np.ndarray, par0: np.ndarray, Uref: np.ndarray) -> np.ndarray:
        """Collocation, periodicity and phase residuals (nU + 1 equations)."""
        U, T, p = self.split(y)
        par = self.par_vector(par0, p)
        ucol, dcol = self.at_points(U)
        fc = self.rhs.f(ucol.reshape(-1, self.n), par).reshape(ucol.shape)
        r_col = (dcol - T * fc).ravel()
        r_per = U[0] - U[-1]
        r_ph = np.sum(self.phase_gradient(Uref) * (U - Uref))
        return np.concatenate([r_col, r_per, [r_ph]])

    def linearise(self, y: np.ndarray, par0: np.ndarray, Uref: np.ndarray, gphase: np.ndarray | None = None):
        """Residual (nU + 1,) and the pieces of its Jacobian: blocks (NTST, NCOL, NCOL+1, n, n) of
        d r_ik / d u_ij, the T and p columns (NTST, NCOL, n) and the phase gradient (n_nodes, n)."""
        U, T, p = self.split(y)
        par = self.par_vector(par0, p)
        m, n = self.mesh, self.n
        ucol, dcol = self.at_points(U)
        X = ucol.reshape(-1, n)
        fc, A, B = self.rhs.f_jac(X, par, self.free)       # (M, n), (M, n, n), (M, n)
        A = A.reshape(m.ntst, m.ncol, n, n)
        # block (i, k, j): D[k, j]/h_i I - T L[k, j] A_ik
        from f4bif.periodic.kernels import blocks  # deferred: numba, imported when an orbit is first corrected

        blk = blocks(self.D, self.L, m.h, T, A)
        if blk is None:
            blk = (self.D[None, :, :, None, None] / m.h[:, None, None, None, None]) * self._eye_n \
                - T * self.L[None, :, :, None, None] * A[:, :, None, :, :]
        fc = fc.reshape(dcol.shape)
        g = self.phase_gradient(Uref) if gphase is None else gphase
        r = np.concatenate([(dcol - T * fc).ravel(), U[0] - U[-1], [np.sum(g * (U - Uref))]])
        return r, blk, -fc, -T * B.reshape(dcol.shape), g

    def condensed(self, y: np.ndarray, par0: np.ndarray, Uref: np.ndarray, g: np.ndarray, arc: np.ndarray):
        """Residual (nU + 1,) and the factorised square system [Jacobian; arc] for the Newton step: the compiled
        condensation (`condensed.CompiledCondensedLU`, from f_x at the collocation points, no blocks formed)
        where numba is present, else `condensed.CondensedLU` on the blocks of `linearise`. Both factor the
        same matrix; their solutions agree to rounding."""
        from f4bif.periodic import kernels  # deferred: numba, imported when an orbit is first computed

        if not kernels.AVAILABLE:
            r, blk, cT, cp, _ = self.linearise(y, par0, Uref, g)
            return r, CondensedLU(blk, cT, cp, g, arc, rc=r[: self.n_colloc])
        U, T, p = self.split(y)
        par = self.par_vector(par0, p)
        m, n = self.mesh, self.n
        h = self._h
        ucol = np.empty((m.ntst, m.ncol, n))
        dcol = np.empty((m.ntst, m.ncol, n))
        kernels._at_points(self.L, self.D, h, np.ascontiguousarray(U), ucol, dcol)
        fc, A, B = self.rhs.f_jac(ucol.reshape(-1, n), par, self.free)
        fc = fc.reshape(dcol.shape)
        rc = (dcol - T * fc).ravel()
        r = np.concatenate([rc, U[0] - U[-1], [np.sum(g * (U - Uref))]])
        lu = CompiledCondensedLU(self.D, self.L, h, T, A.reshape(m.ntst, m.ncol, n, n), -fc,
                                 -T * B.reshape(dcol.shape), g, arc, rc=rc)
        return r, lu

    def fused_kernel(self):
        """The compiled f_jac kernel of the system (`compiled_system`: fjac(X, par, free, F, A, B)), or None."""
        ks = getattr(self.rhs.system, "kernels", None)
        return ks.get("f_jac_batch") if isinstance(ks, dict) else None

    def compiled_newton(self):
        """The system's compiled f_jac kernel (`fused_kernel`) for `kernels._newton`, or None where the system
        has none or numba is missing."""
        from f4bif.periodic import kernels  # deferred: numba, imported when an orbit is first computed

        return self.fused_kernel() if kernels.AVAILABLE else None

    def compiled_iterations(self) -> bool:
        """Whether the Newton iterations run in compiled code (`kernels.newton_iteration`) around the
        system's own f and Jacobians: numba is present."""
        from f4bif.periodic import kernels  # deferred: numba, imported when an orbit is first computed

        return kernels.AVAILABLE

    def sparse_jacobian(self, blk, col_T, col_p, g):
        """The (nU + 1) x (nU + 2) Jacobian as a CSR matrix (used as an oracle and for small systems)."""
        n = self.n
        nc = self.n_colloc
        rr = np.arange(nc)
        ci = np.arange(n)
        rows = [self._blk_rows, rr, rr, nc + ci, nc + ci, np.full(self.nU, nc + n)]
        cols = [self._blk_cols, np.full(nc, self.nU), np.full(nc, self.nU + 1), ci, self.nU - n + ci,
                np.arange(self.nU)]
        vals = [blk.ravel(), col_T.ravel(), col_p.ravel(), np.ones(n), -np.ones(n), g.ravel()]
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(self.nU + 1, self.size))

    def jacobian(self, y: np.ndarray, par0: np.ndarray, Uref: np.ndarray, gphase: np.ndarray | None = None):
        """Residual (nU + 1,), its sparse Jacobian ((nU + 1) x (nU + 2), CSR) and the collocation blocks."""
        r, blk, cT, cp, g = self.linearise(y, par0, Uref, gphase)
        return r, self.sparse_jacobian(blk, cT, cp, g), blk
