"""Condensation of parameters: solve the bordered collocation system by eliminating interior nodes per interval.

For each interval the NCOL*n collocation equations, solved for the interior and end nodes, express them
through the interval's first mesh point, T and p (the transfer matrices that also give the monodromy
matrix). What is left couples only the NTST+1 mesh points (block bidiagonal, plus periodicity and the
two border rows: phase and pseudo-arclength) and is solved by a sparse LU of size (NTST+1)*n + 2, as
AUTO-07p condenses its collocation system.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu


@lru_cache(maxsize=32)
def _csc_pattern(E: int, n: int):
    """(order, indices, indptr) of the condensed matrix for NTST = E and n states: its entries listed as
    `CondensedLU` lists their values (no position twice), `order` taking that list to CSC order."""
    nm = (E + 1) * n
    size = nm + 2
    e = np.arange(E)[:, None, None]
    r = np.arange(n)[None, :, None]
    c = np.arange(n)[None, None, :]
    rows_blk = np.broadcast_to(e * n + r, (E, n, n)).ravel()
    cols_A = np.broadcast_to(e * n + c, (E, n, n)).ravel()
    rr = np.arange(E * n)
    ci = np.arange(n)
    # periodicity first, so that the identity blocks of u_{i+1} sit on the diagonal (pivots)
    rows = [rows_blk + n, rr + n, rr + n, rr + n, ci, ci, np.full(size, nm), np.full(size, nm + 1)]
    cols = [cols_A, rr + n, np.full(E * n, nm), np.full(E * n, nm + 1), ci, E * n + ci,
            np.arange(size), np.arange(size)]
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    M = sp.csc_matrix((np.arange(rows.size, dtype=float), (rows, cols)), shape=(size, size))
    if M.nnz != rows.size:
        raise AssertionError("condensed pattern lists a position twice")
    return M.data.astype(np.int64), M.indices, M.indptr


class CondensedLU:
    """Factorisation of the square system [collocation; periodicity; phase; arclength] with a `solve`.

    blk: (NTST, NCOL, NCOL+1, n, n) blocks; col_T, col_p: (NTST, NCOL, n) columns of T and p;
    g: (n_nodes, n) phase gradient; arc: (nU + 2,) arclength row; rc: optionally the collocation part of
    the right-hand side to come (the Newton residual), solved in the same batched call as the factors.
    Right-hand sides and solutions use the layout of `Collocation`: rows (collocation, periodicity,
    phase, arclength), unknowns (U, T, p). `transfer` (NTST, n, n) are the per-interval transfer
    matrices of the variational equation.
    """

    def __init__(self, blk: np.ndarray, col_T: np.ndarray, col_p: np.ndarray, g: np.ndarray,
                 arc: np.ndarray, rc: np.ndarray | None = None):
        E, K, K1, n, _ = blk.shape
        self.E, self.K, self.n = E, K, n
        m1 = (K - 1) * n
        Kn = K * n
        self.nU = (E * K + 1) * n
        Bi = np.transpose(blk, (0, 1, 3, 2, 4)).reshape(E, Kn, K1 * n)
        C0 = Bi[:, :, :n]
        self.A = Bi[:, :, n:]                                        # (E, Kn, Kn): interior + end nodes
        self.cT, self.cp = col_T.reshape(E, Kn, 1), col_p.reshape(E, Kn, 1)
        cols = [C0, self.cT, self.cp]
        if rc is not None:
            cols.append(np.asarray(rc, dtype=float).reshape(E, Kn, 1))
        X = np.linalg.solve(self.A, np.concatenate(cols, axis=2))   # one batched solve, all columns
        self.X = X[:, :, : n + 2]                                    # A^-1 [C0, c_T, c_p]
        self._rc = None if rc is None else np.array(rc, dtype=float).ravel()
        self._Src = None if rc is None else X[:, :, n + 2]
        G = self.X[:, m1:, :n]                                       # u_end = s - G u0 - gT dT - gp dp
        self.transfer = -G
        gT, gp = self.X[:, m1:, n], self.X[:, m1:, n + 1]
        # border rows Z (2, nU + 2): phase (no T, p entries) and arclength
        Z = np.zeros((2, self.nU + 2))
        Z[0, : self.nU] = g.ravel()
        Z[1] = arc
        ZU = Z[:, : self.nU].reshape(2, E * K + 1, n)
        idx_int = np.arange(E)[:, None] * K + np.arange(1, K)[None, :]          # (E, K-1)
        self.Zint = np.transpose(ZU[:, idx_int, :], (1, 0, 2, 3)).reshape(E, 2, m1)
        HX = self.Zint @ self.X[:, :m1, :]                                      # (E, 2, n + 2)
        Zmesh = ZU[:, ::K, :].copy()                                            # (2, E+1, n)
        Zmesh[:, :-1, :] -= np.transpose(HX[:, :, :n], (1, 0, 2))
        ZT = Z[:, self.nU] - HX[:, :, n].sum(axis=0)
        Zp = Z[:, self.nU + 1] - HX[:, :, n + 1].sum(axis=0)
        size = (E + 1) * n + 2
        vals = [G.ravel(), np.ones(E * n), gT.ravel(), gp.ravel(), np.ones(n), -np.ones(n),
                Zmesh[0].ravel(), ZT[:1], Zp[:1], Zmesh[1].ravel(), ZT[1:], Zp[1:]]
        order, indices, indptr = _csc_pattern(E, n)
        M = sp.csc_matrix((np.concatenate(vals)[order], indices.copy(), indptr.copy()), shape=(size, size))
        self.lu = splu(M, permc_spec="NATURAL", diag_pivot_thresh=0.1)

    def slogdet(self) -> tuple[float, float]:
        """(sign, log|det|) of the full square system, up to a sign fixed by NTST, NCOL and n: the interval
        blocks' determinants times that of the condensed system (its LU: the row pivoting's parity and U's
        diagonal). Its sign changes where the system is singular (a branch point of the family)."""
        sa, la = np.linalg.slogdet(self.A)
        d = self.lu.U.diagonal()
        perm = self.lu.perm_r
        seen = np.zeros(perm.size, dtype=bool)
        swaps = 0
        for i in range(perm.size):                    # parity of the row permutation by its cycles
            if not seen[i]:
                j, length = i, 0
                while not seen[j]:
                    seen[j] = True
                    j = perm[j]
                    length += 1
                swaps += length - 1
        sign = float(np.prod(sa)) * float(np.prod(np.sign(d))) * (-1.0 if swaps % 2 else 1.0)
        with np.errstate(divide="ignore"):
            logdet = float(np.sum(la) + np.sum(np.log(np.abs(d))))
        return sign, logdet

    def _block_solve(self, rc: np.ndarray) -> np.ndarray:
        """A_i^-1 rc_i for every interval (E, Kn): cached for the rc given at construction, zero for 0."""
        if not np.any(rc):
            return np.zeros((self.E, self.K * self.n))
        if self._rc is not None and np.array_equal(rc.ravel(), self._rc):
            return self._Src
        return np.linalg.solve(self.A, rc.reshape(self.E, -1, 1))[:, :, 0]

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solution (nU + 2,) of the full system for a right-hand side (nU + 2,)."""
        E, K, n = self.E, self.K, self.n
        m1 = (K - 1) * n
        nc = E * K * n
        rc = rhs[:nc]
        rper = rhs[nc:nc + n]
        rz = rhs[nc + n:nc + n + 2]
        Src = self._block_solve(rc)                                   # (E, Kn)
        red = np.concatenate([rper, Src[:, m1:].ravel(),
                              rz - (self.Zint @ Src[:, :m1, None])[:, :, 0].sum(axis=0)])
        v = self.lu.solve(red)
        um = v[: (E + 1) * n].reshape(E + 1, n)
        w = np.concatenate([um[:-1], np.broadcast_to(v[-2:], (E, 2))], axis=1)   # (E, n + 2)
        uint = (Src[:, :m1] - (self.X[:, :m1, :] @ w[:, :, None])[:, :, 0]).reshape(E, K - 1, n)
        U = np.empty((E * K + 1, n))
        U[::K] = um
        U[(np.arange(E)[:, None] * K + np.arange(1, K)[None, :])] = uint
        return np.concatenate([U.ravel(), v[-2:]])


class CompiledCondensedLU:
    """`CondensedLU` from the Jacobians at the collocation points, in compiled loops (`kernels`): the interval
    blocks are formed and factorised (Gaussian elimination, partial pivoting) in one pass, and the condensed
    system by a structured elimination of its interval panels (partial pivoting over each panel's 2n rows)
    instead of SuperLU. Same interface and layout as `CondensedLU` (solve, transfer, slogdet); the same
    solutions to rounding.

    D, L, h, T: the reference basis derivatives and values at the Gauss points, the mesh widths and the
    period; A (NTST, NCOL, n, n): f_x at the collocation points; col_T, col_p, g, arc, rc as for
    `CondensedLU`.
    """

    def __init__(self, D, L, h, T, A, col_T, col_p, g, arc, rc=None):
        E, K, n = A.shape[0], A.shape[1], A.shape[2]
        Kn = K * n
        self._work(E, K, n)
        rcv = np.zeros((E, Kn)) if rc is None else np.ascontiguousarray(rc, dtype=float).reshape(E, Kn)
        c = np.ascontiguousarray
        logdet, sign = self._kn._condense_all(
            c(D, float), c(L, float), c(h, float), float(T), c(A, float), c(col_T, float).reshape(E, Kn),
            c(col_p, float).reshape(E, Kn), rcv, c(g, float), c(arc, float), *self.factors())
        self._done(logdet, sign, rcv.ravel() if rc is not None else None)

    def _work(self, E: int, K: int, n: int) -> None:
        """The work arrays of the factors (filled by `kernels._condense_all`)."""
        from f4bif.periodic import kernels as kn  # deferred: numba, imported when an orbit is first computed

        self.E, self.K, self.n = E, K, n
        Kn, m1 = K * n, (K - 1) * n
        self.nU = (E * K + 1) * n
        self._kn = kn
        self.LUf = np.empty((E, Kn, Kn))
        self.piv = np.empty((E, Kn), dtype=np.int64)
        self._X = np.empty((E, Kn, n + 3))
        self._ld = np.empty((E, 3))
        self.Zint = np.empty((E, 2, m1))
        self.W = np.empty((E, 2 * n, 3 * n + 2))
        self.pw = np.empty((E, n), dtype=np.int64)
        self.Ub = np.empty((E, 2, n))
        self.F = np.empty((n + 2, n + 2))
        self.pf = np.empty(n + 2, dtype=np.int64)
        self._ids = np.empty((E + 1) * n + 2, dtype=np.int64)

    def factors(self) -> tuple:
        """The work arrays in the order `kernels._condense_all` and `kernels._newton` take them."""
        return (self.LUf, self.piv, self._X, self._ld, self.Zint, self.W, self.pw, self.Ub, self.F, self.pf,
                self._ids)

    def _done(self, logdet: float, sign: float, rc) -> None:
        if sign == 0.0:
            raise RuntimeError("condensed collocation matrix is exactly singular")
        n, m1 = self.n, (self.K - 1) * self.n
        self._logdet, self._sign = float(logdet), float(sign)
        X = self._X
        self.X = X[:, :, : n + 2]
        self._rc = rc
        self._Src = None if rc is None else np.ascontiguousarray(X[:, :, n + 2])
        self.transfer = -X[:, m1:, :n]

    @classmethod
    def newton(cls, fjac, y, y_prev, wt, ds, par, free, Uref, g, D, L, h, K, tol, rtol, max_iter):
        """`kernels._newton` on fresh work arrays -> (code, iterations, last step, the factorisation of the
        last linearisation or None where the matrix was singular); y is updated in place.

        `fjac` is a compiled kernel fjac(X, par, free, F, A, B) (the whole loop is then one compiled call)
        or a Python callable fjac(X, par) -> (F, A, B) (f, f_x, f_p[free] at the states X (M, n)): each
        iteration is then that call and `kernels.newton_iteration` (the calls of `kernels._newton_iteration`'s
        compiled parts from Python), the same arithmetic."""
        n = g.shape[1]
        E = h.shape[0]
        self = cls.__new__(cls)
        self._work(E, K, n)
        kn = self._kn
        out = np.zeros(4)
        if isinstance(fjac, kn.Dispatcher):
            code, it = kn._newton(fjac, y, y_prev, wt, float(ds), par, int(free), Uref, g, D, L, h, int(K),
                                  float(tol), float(rtol), int(max_iter), *self.factors(), out)
        else:
            code, it = self._python_loop(fjac, y, y_prev, wt, float(ds), par, int(free), Uref, g, D, L, h,
                                         int(K), float(tol), float(rtol), int(max_iter), out)
        if code == kn.NEWTON_SINGULAR:
            return code, it, float(out[0]), None
        # the residual of the last linearisation is X[..., n + 2]'s right-hand side: not kept (rc None)
        self._done(out[1], out[2], None)
        return code, it, float(out[0]), self

    def _python_loop(self, fjac, y, y_prev, wt, ds, par, free, Uref, g, D, L, h, K, tol, rtol, max_iter, out):
        """`kernels._newton`'s loop with the Jacobians from the Python callable fjac(X, par) -> (F, A, B)."""
        kn = self._kn
        E, n = self.E, self.n
        nn = E * K + 1
        nU = nn * n
        ucol = np.empty((E, K, n))
        dcol = np.empty((E, K, n))
        pv = np.array(par, dtype=float)
        U = y[:nU].reshape(nn, n)
        out[3] = -1.0
        fac = self.factors()
        for it in range(1, max_iter + 1):
            pv[free] = y[nU + 1]
            kn._at_points(L, D, h, U, ucol, dcol)
            Fc, Aj, Bj = fjac(ucol.reshape(E * K, n), pv)
            code = kn.newton_iteration(np.ascontiguousarray(Fc, dtype=float), np.ascontiguousarray(Aj, dtype=float),
                                       np.ascontiguousarray(Bj, dtype=float), dcol, y, y_prev, wt, ds, Uref, g,
                                       D, L, h, K, tol, rtol, *fac, out)
            if code != kn.NEWTON_CONTINUE:
                return code, it
        return kn.NEWTON_MAX_ITER, max_iter

    def chord(self, f, y, y_prev, wt, ds, par, free, Uref, g, D, L, h, tol, max_iter):
        """Chord iterations with these factors (of a nearby orbit's linearisation, same mesh), f(X, par) -> f
        at the states X (M, n) evaluated afresh at each: y (updated in place) once a step is <= tol ->
        (converged, iterations). Given up (False) when a step is not finite or not below half the one
        before, or after max_iter."""
        kn = self._kn
        E, K, n = self.E, self.K, self.n
        nU = self.nU
        ucol = np.empty((E, K, n))
        dcol = np.empty((E, K, n))
        pv = np.array(par, dtype=float)
        U = y[:nU].reshape(E * K + 1, n)
        out = np.zeros(1)
        prev = np.inf
        for it in range(1, max_iter + 1):
            pv[free] = y[nU + 1]
            kn._at_points(L, D, h, U, ucol, dcol)
            Fc = np.ascontiguousarray(f(ucol.reshape(E * K, n), pv), dtype=float)
            kn.chord_iteration(Fc, dcol, y, y_prev, wt, ds, Uref, g, K, self.LUf, self.piv, self._X, self.Zint,
                               self.W, self.pw, self.Ub, self.F, self.pf, out)
            step = float(out[0])
            if step <= tol:
                return True, it
            if not step < 0.5 * prev:
                return False, it
            prev = step
        return False, max_iter

    @property
    def A(self):
        """The factorised interval blocks (their LU factors, rows pivoted)."""
        return self.LUf

    def slogdet(self) -> tuple[float, float]:
        """(sign, log|det|) of the full square system, as `CondensedLU.slogdet`: the interval blocks'
        determinants (pivots and swaps) times the condensed matrix's."""
        ld = self._ld
        sa = np.prod(ld[:, 2]) * (-1.0 if int(np.sum(ld[:, 0])) % 2 else 1.0)
        return float(sa * self._sign), float(np.sum(ld[:, 1]) + self._logdet)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Solution (nU + 2,) of the full system for a right-hand side (nU + 2,)."""
        rhs = np.ascontiguousarray(rhs, dtype=float)
        nc = self.E * self.K * self.n
        known = self._rc is not None and np.array_equal(rhs[:nc], self._rc)
        if known:
            Src = self._Src
        elif not np.any(rhs[:nc]):
            Src, known = np.zeros((self.E, self.K * self.n)), True
        else:
            Src = np.empty((self.E, self.K * self.n))
        out = np.empty(self.nU + 2)
        self._kn._solve_all(self.LUf, self.piv, self._X, self.Zint, self.W, self.pw, self.Ub, self.F, self.pf,
                            rhs, Src, known, out)
        return out
