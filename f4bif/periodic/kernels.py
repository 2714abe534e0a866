"""Compiled loops of the collocation system (numba): the Jacobian blocks of `Collocation.linearise`.

The module imports numba; `collocation` imports it only when the blocks are built (and uses numpy where
numba is missing). Each loop does the numpy expression's operations in its order: the same numbers.
"""

from __future__ import annotations

import numpy as np

try:
    from numba import njit
    from numba.core.dispatcher import Dispatcher
except ImportError:           # pragma: no cover - numba is a dependency; numpy does the same
    njit = None
    Dispatcher = type(None)

AVAILABLE = njit is not None

if AVAILABLE:
    @njit(cache=True, error_model="numpy")
    def _blocks(D, L, h, T, A, out):
        E, K, K1, n = out.shape[0], out.shape[1], out.shape[2], out.shape[3]
        for i in range(E):
            for k in range(K):
                for j in range(K1):
                    dh = D[k, j] / h[i]
                    tl = T * L[k, j]
                    for c in range(n):
                        for d in range(n):
                            out[i, k, j, c, d] = dh * (1.0 if c == d else 0.0) - tl * A[i, k, c, d]


def blocks(D: np.ndarray, L: np.ndarray, h: np.ndarray, T: float, A: np.ndarray) -> np.ndarray | None:
    """blk[i, k, j] = D[k, j] / h[i] I - T L[k, j] A[i, k] (NTST, NCOL, NCOL+1, n, n), or None without numba."""
    if not AVAILABLE:
        return None
    E, K, n = A.shape[0], A.shape[1], A.shape[2]
    out = np.empty((E, K, D.shape[1], n, n))
    _blocks(np.ascontiguousarray(D, float), np.ascontiguousarray(L, float), np.ascontiguousarray(h, float),
            float(T), np.ascontiguousarray(A, float), out)
    return out


# ---- condensation of the collocation system, compiled (see `condensed.CompiledCondensedLU`) -------------
#
# Interval i: the NCOL*n collocation equations in the unknowns of its nodes j = 0..NCOL, the columns of
# node 0 (C0), of T and p, and the right-hand side; the block A_i of nodes 1..NCOL is factorised by
# Gaussian elimination with partial pivoting (kept for later right-hand sides), and A_i^-1 [C0, c_T, c_p,
# r] is formed. The condensed system in the mesh points (u_0 .. u_NTST, T, p) -- periodicity, the interval
# rows G_i u_i + u_i+1 + g_T dT + g_p dp = s_i and the two border rows -- is factorised by a structured
# elimination: per interval a 2n x n panel (the rows carried from the previous interval and the interval's
# rows) with partial pivoting, the border rows eliminated against the pivot rows, and a final dense
# (n + 2) system in (u_NTST, T, p) with partial pivoting.

if AVAILABLE:
    @njit(cache=True, error_model="numpy")
    def _lu_inplace(M, piv):
        """LU with partial pivoting of the square M in place (unit lower L below the diagonal); piv[k] the
        row swapped with k. Returns (number of swaps, sum log|u_kk|, sign of prod u_kk); a zero pivot
        leaves log = -inf."""
        m = M.shape[0]
        swaps = 0
        logd = 0.0
        sgn = 1.0
        for k in range(m):
            p = k
            amax = abs(M[k, k])
            for r in range(k + 1, m):
                a = abs(M[r, k])
                if a > amax:
                    amax = a
                    p = r
            piv[k] = p
            if p != k:
                swaps += 1
                for c in range(m):
                    t = M[k, c]
                    M[k, c] = M[p, c]
                    M[p, c] = t
            d = M[k, k]
            if d == 0.0:
                logd = -np.inf
                sgn = 0.0
                continue
            logd += np.log(abs(d))
            if d < 0.0:
                sgn = -sgn
            inv = 1.0 / d
            for r in range(k + 1, m):
                l = M[r, k] * inv
                M[r, k] = l
                for c in range(k + 1, m):
                    M[r, c] -= l * M[k, c]
        return swaps, logd, sgn

    @njit(cache=True, error_model="numpy")
    def _lu_solve_inplace(M, piv, R):
        """R <- M^-1 R for the factors of `_lu_inplace` (R: (m, q))."""
        m, q = R.shape[0], R.shape[1]
        for k in range(m):
            p = piv[k]
            if p != k:
                for c in range(q):
                    t = R[k, c]
                    R[k, c] = R[p, c]
                    R[p, c] = t
        for k in range(m):
            for r in range(k + 1, m):
                l = M[r, k]
                for c in range(q):
                    R[r, c] -= l * R[k, c]
        for k in range(m - 1, -1, -1):              # column-oriented: row k final, then taken out of the rows above
            inv = 1.0 / M[k, k]
            for c in range(q):
                R[k, c] *= inv
            for r in range(k):
                u = M[r, k]
                for c in range(q):
                    R[r, c] -= u * R[k, c]

    @njit(cache=True, error_model="numpy")
    def _condense_intervals(D, L, h, T, A, cT, cp, rc, LUf, piv, X, ld):
        """Per interval: LUf[i] = the factors of the block of nodes 1..K, X[i] = its inverse times
        [C0, c_T, c_p, rc] (Kn, n + 3), ld[i] = (swaps, log|det|, sign of the pivots' product)."""
        E, K, n = A.shape[0], A.shape[1], A.shape[2]
        for i in range(E):
            Mi = LUf[i]
            Xi = X[i]
            for k in range(K):
                for c in range(n):
                    row = k * n + c
                    for j in range(K + 1):
                        dh = D[k, j] / h[i]
                        tl = T * L[k, j]
                        for d in range(n):
                            v = dh * (1.0 if c == d else 0.0) - tl * A[i, k, c, d]
                            if j == 0:
                                Xi[row, d] = v
                            else:
                                Mi[row, (j - 1) * n + d] = v
                    Xi[row, n] = cT[i, row]
                    Xi[row, n + 1] = cp[i, row]
                    Xi[row, n + 2] = rc[i, row]
            sw, lg, sg = _lu_inplace(Mi, piv[i])
            ld[i, 0] = sw
            ld[i, 1] = lg
            ld[i, 2] = sg
            _lu_solve_inplace(Mi, piv[i], Xi)

    @njit(cache=True, error_model="numpy")
    def _block_solves(LUf, piv, R):
        """R[i] <- A_i^-1 R[i] for every interval (R: (E, Kn, q))."""
        for i in range(LUf.shape[0]):
            _lu_solve_inplace(LUf[i], piv[i], R[i])

    @njit(cache=True, error_model="numpy")
    def _reduced_factor(G, gT, gp, Zmesh, ZT, Zp, W, pw, Ub, F, pf, ids):
        """Structured elimination of the condensed matrix (see the module comment).

        G (E, n, n); gT, gp (E, n); Zmesh (2, E+1, n); ZT, Zp (2,). Out: W (E, 2n, 3n+2) the eliminated
        panels (rows 0..n-1 the pivot rows in [u_j, u_j+1, u_E, T, p], multipliers below the diagonal of the
        first n columns), pw (E, n) their swaps, Ub (E, 2, n) the border multipliers, F (n+2, n+2) the final
        factors with swaps pf, ids (size,) the matrix row of each position of the triangular factor.
        Returns (log|det|, sign of det) of the condensed matrix."""
        E, n = G.shape[0], G.shape[1]
        nm = (E + 1) * n
        ns = n + 2                                   # spike columns: u_E, T, p
        wc = 3 * n + 2
        carry = np.zeros((n, wc))                    # periodicity: u_0 - u_E
        carry_ids = np.empty(n, np.int64)
        for c in range(n):
            carry[c, c] = 1.0
            carry[c, 2 * n + c] = -1.0
            carry_ids[c] = c
        bord = np.zeros((2, wc))
        for b in range(2):
            for d in range(n):
                bord[b, d] = Zmesh[b, 0, d]
            for d in range(n):
                bord[b, 2 * n + d] = Zmesh[b, E, d]
            bord[b, 3 * n] = ZT[b]
            bord[b, 3 * n + 1] = Zp[b]
        logd = 0.0
        sgn = 1.0
        rid = np.empty(2 * n, np.int64)
        for j in range(E):
            Wj = W[j]
            for r in range(n):
                for c in range(wc):
                    Wj[r, c] = carry[r, c]
                rid[r] = carry_ids[r]
            for r in range(n):
                rr = n + r
                for c in range(wc):
                    Wj[rr, c] = 0.0
                for d in range(n):
                    Wj[rr, d] = G[j, r, d]
                if j < E - 1:
                    Wj[rr, n + r] = 1.0
                else:
                    Wj[rr, 2 * n + r] += 1.0
                Wj[rr, 3 * n] = gT[j, r]
                Wj[rr, 3 * n + 1] = gp[j, r]
                rid[rr] = n + j * n + r
            for k in range(n):                       # partial pivoting over the 2n rows of the panel
                p = k
                amax = abs(Wj[k, k])
                for r in range(k + 1, 2 * n):
                    a = abs(Wj[r, k])
                    if a > amax:
                        amax = a
                        p = r
                pw[j, k] = p
                if p != k:
                    for c in range(wc):
                        t = Wj[k, c]
                        Wj[k, c] = Wj[p, c]
                        Wj[p, c] = t
                    t2 = rid[k]
                    rid[k] = rid[p]
                    rid[p] = t2
                d = Wj[k, k]
                if d == 0.0:
                    logd = -np.inf
                    sgn = 0.0
                    continue
                logd += np.log(abs(d))
                if d < 0.0:
                    sgn = -sgn
                inv = 1.0 / d
                for r in range(k + 1, 2 * n):
                    l = Wj[r, k] * inv
                    Wj[r, k] = l
                    if l != 0.0:
                        for c in range(k + 1, wc):
                            Wj[r, c] -= l * Wj[k, c]
            for r in range(n):
                ids[j * n + r] = rid[r]
            # border rows: eliminate u_j against the pivot rows (l U_jj = border's u_j part)
            for b in range(2):
                for k in range(n):
                    s = bord[b, k]
                    for q in range(k):
                        s -= Ub[j, b, q] * Wj[q, k]
                    l = s / Wj[k, k] if Wj[k, k] != 0.0 else 0.0
                    Ub[j, b, k] = l
                nb = np.zeros(wc)
                if j < E - 1:
                    for d in range(n):
                        nb[d] = Zmesh[b, j + 1, d]
                for c in range(n, wc):
                    s = 0.0
                    for q in range(n):
                        s += Ub[j, b, q] * Wj[q, c]
                    if c < 2 * n:
                        nb[c - n] -= s
                    else:
                        nb[c] = bord[b, c] - s
                for c in range(wc):
                    bord[b, c] = nb[c]
            # the carried rows: entries in u_j+1 (moved to the first n columns) and the spike
            for r in range(n):
                for d in range(n):
                    carry[r, d] = Wj[n + r, n + d]
                    carry[r, n + d] = 0.0
                for c in range(2 * n, wc):
                    carry[r, c] = Wj[n + r, c]
                carry_ids[r] = rid[n + r]
        for r in range(n):
            for c in range(ns):
                F[r, c] = carry[r, 2 * n + c]
        for b in range(2):
            for c in range(ns):
                F[n + b, c] = bord[b, 2 * n + c]
        fid = np.empty(ns, np.int64)
        for r in range(n):
            fid[r] = carry_ids[r]
        fid[n] = nm
        fid[n + 1] = nm + 1
        _, lg, sg = _lu_inplace(F, pf)
        for k in range(ns):
            p = pf[k]
            if p != k:
                t = fid[k]
                fid[k] = fid[p]
                fid[p] = t
        for r in range(ns):
            ids[E * n + r] = fid[r]
        logd += lg
        sgn *= sg
        # parity of the row permutation (position -> row of the matrix)
        size = ids.shape[0]
        seen = np.zeros(size, np.bool_)
        par = 0
        for i in range(size):
            if not seen[i]:
                j = i
                length = 0
                while not seen[j]:
                    seen[j] = True
                    j = ids[j]
                    length += 1
                par += length - 1
        if par % 2 == 1:
            sgn = -sgn
        return logd, sgn

    @njit(cache=True, error_model="numpy")
    def _reduced_solve(W, pw, Ub, F, pf, rper, s, rz, out):
        """Solution (u_0 .. u_E, T, p) -> out ((E+1) n + 2) of the condensed system for the right-hand
        side (periodicity rper (n), interval rows s (E, n), border rows rz (2)), with `_reduced_factor`'s
        factors."""
        E, n = s.shape[0], s.shape[1]
        ns = n + 2
        y = np.empty((E, n))                        # right-hand sides of the pivot rows
        cr = rper.copy()
        bz = rz.copy()
        pan = np.empty(2 * n)
        for j in range(E):
            Wj = W[j]
            for r in range(n):
                pan[r] = cr[r]
                pan[n + r] = s[j, r]
            for k in range(n):                      # the swaps, then L (swapped with its rows, as LAPACK's)
                p = pw[j, k]
                if p != k:
                    t = pan[k]
                    pan[k] = pan[p]
                    pan[p] = t
            for k in range(n):
                for r in range(k + 1, 2 * n):
                    pan[r] -= Wj[r, k] * pan[k]
            for r in range(n):
                y[j, r] = pan[r]
                cr[r] = pan[n + r]
            for b in range(2):
                a = 0.0
                for q in range(n):
                    a += Ub[j, b, q] * pan[q]
                bz[b] -= a
        fr = np.empty((ns, 1))
        for r in range(n):
            fr[r, 0] = cr[r]
        fr[n, 0] = bz[0]
        fr[n + 1, 0] = bz[1]
        _lu_solve_inplace(F, pf, fr)
        nm = (E + 1) * n
        for c in range(n):
            out[E * n + c] = fr[c, 0]
        out[nm] = fr[n, 0]
        out[nm + 1] = fr[n + 1, 0]
        for j in range(E - 1, -1, -1):              # back substitution, last interval first
            Wj = W[j]
            for k in range(n - 1, -1, -1):
                v = y[j, k]
                for c in range(k + 1, n):
                    v -= Wj[k, c] * out[j * n + c]
                if j < E - 1:
                    for d in range(n):
                        v -= Wj[k, n + d] * out[(j + 1) * n + d]
                for d in range(ns):
                    v -= Wj[k, 2 * n + d] * out[E * n + d]
                out[j * n + k] = v / Wj[k, k]

    @njit(cache=True, error_model="numpy")
    def _condense_all(D, L, h, T, A, cT, cp, rc, g, arc, LUf, piv, X, ld, Zint, W, pw, Ub, F, pf, ids):
        """`_condense_intervals`, the border rows (phase g (n_nodes, n), arclength arc (nU + 2)) reduced to the
        mesh points (Zint (E, 2, (K-1) n) their interior-node parts) and `_reduced_factor` in one call.
        Returns (log|det|, sign) of the condensed matrix."""
        E, K, n = A.shape[0], A.shape[1], A.shape[2]
        m1 = (K - 1) * n
        nU = (E * K + 1) * n
        _condense_intervals(D, L, h, T, A, cT, cp, rc, LUf, piv, X, ld)
        for i in range(E):
            if ld[i, 2] == 0.0:                      # an interval block is exactly singular
                return -np.inf, 0.0
        Zmesh = np.zeros((2, E + 1, n))
        ZT = np.zeros(2)
        Zp = np.zeros(2)
        ZT[1] = arc[nU]
        Zp[1] = arc[nU + 1]
        for i in range(E + 1):
            for d in range(n):
                Zmesh[0, i, d] = g[i * K, d]
                Zmesh[1, i, d] = arc[i * K * n + d]
        for i in range(E):
            for q in range(m1):
                node = i * K + 1 + q // n
                d = q % n
                Zint[i, 0, q] = g[node, d]
                Zint[i, 1, q] = arc[node * n + d]
            for b in range(2):
                for c in range(n + 2):
                    s = 0.0
                    for q in range(m1):
                        s += Zint[i, b, q] * X[i, q, c]
                    if c < n:
                        Zmesh[b, i, c] -= s
                    elif c == n:
                        ZT[b] -= s
                    else:
                        Zp[b] -= s
        G = np.empty((E, n, n))
        gT = np.empty((E, n))
        gp = np.empty((E, n))
        for i in range(E):
            for r in range(n):
                for d in range(n):
                    G[i, r, d] = X[i, m1 + r, d]
                gT[i, r] = X[i, m1 + r, n]
                gp[i, r] = X[i, m1 + r, n + 1]
        return _reduced_factor(G, gT, gp, Zmesh, ZT, Zp, W, pw, Ub, F, pf, ids)

    @njit(cache=True, error_model="numpy")
    def _solve_all(LUf, piv, X, Zint, W, pw, Ub, F, pf, rhs, Src, have_src, out):
        """The solution (U, T, p) -> out (nU + 2) of the full system for rhs (nU + 2), with the factors of
        `_condense_all`; Src (E, Kn): A_i^-1 rc_i when have_src (the right-hand side of the factorisation),
        else overwritten with them."""
        E, Kn, n = X.shape[0], X.shape[1], W.shape[1] // 2
        K = Kn // n
        m1 = Kn - n
        nc = E * Kn
        nU = (E * K + 1) * n
        if not have_src:
            R = np.empty((Kn, 1))
            for i in range(E):
                for q in range(Kn):
                    R[q, 0] = rhs[i * Kn + q]
                _lu_solve_inplace(LUf[i], piv[i], R)
                for q in range(Kn):
                    Src[i, q] = R[q, 0]
        rz = np.empty(2)
        rz[0] = rhs[nc + n]
        rz[1] = rhs[nc + n + 1]
        s = np.empty((E, n))
        for i in range(E):
            for b in range(2):
                a = 0.0
                for q in range(m1):
                    a += Zint[i, b, q] * Src[i, q]
                rz[b] -= a
            for r in range(n):
                s[i, r] = Src[i, m1 + r]
        rper = rhs[nc:nc + n].copy()
        v = np.empty((E + 1) * n + 2)
        _reduced_solve(W, pw, Ub, F, pf, rper, s, rz, v)
        for i in range(E + 1):
            for d in range(n):
                out[i * K * n + d] = v[i * n + d]
        out[nU] = v[(E + 1) * n]
        out[nU + 1] = v[(E + 1) * n + 1]
        for i in range(E):                          # interior nodes: Src - X [u_i, T, p]
            for q in range(m1):
                a = Src[i, q]
                for d in range(n):
                    a -= X[i, q, d] * v[i * n + d]
                a -= X[i, q, n] * v[(E + 1) * n] + X[i, q, n + 1] * v[(E + 1) * n + 1]
                out[(i * K + 1) * n + q] = a

    @njit(cache=True, error_model="numpy")
    def _at_points(L, D, h, U, ucol, dcol):
        """Values ucol and normalised-time derivatives dcol (NTST, NCOL, n) of the collocation polynomial U
        (n_nodes, n) at the Gauss points."""
        E, K, n = ucol.shape[0], ucol.shape[1], ucol.shape[2]
        for i in range(E):
            for k in range(K):
                for c in range(n):
                    a = 0.0
                    b = 0.0
                    for j in range(K + 1):
                        x = U[i * K + j, c]
                        a += L[k, j] * x
                        b += D[k, j] * x
                    ucol[i, k, c] = a
                    dcol[i, k, c] = b / h[i]

    @njit(cache=True, error_model="numpy")
    def _evaluate(t, h, K, U, times, out):
        """out[m] = the collocation polynomial U at the normalised time times[m] in [0, 1) (`Mesh.evaluate`)."""
        E = t.shape[0] - 1
        n = U.shape[1]
        tau = np.empty(K + 1)
        for j in range(K + 1):
            tau[j] = j / K
        lv = np.empty(K + 1)
        for m in range(times.shape[0]):
            x = times[m]
            i = np.searchsorted(t, x, side="right") - 1
            if i < 0:
                i = 0
            elif i > E - 1:
                i = E - 1
            s = (x - t[i]) / h[i]
            for j in range(K + 1):
                v = 1.0
                for q in range(K + 1):
                    if q != j:
                        v *= (s - tau[q]) / (tau[j] - tau[q])
                lv[j] = v
            for c in range(n):
                a = 0.0
                for j in range(K + 1):
                    a += lv[j] * U[i * K + j, c]
                out[m, c] = a

    @njit(cache=True, error_model="numpy")
    def _phase_gradient(L, D, w, U, g):
        """g (n_nodes, n) <- the gradient of the phase integral against U (`Collocation.phase_gradient`):
        sum over the Gauss points of interval i of w_k L[k, j] (D U_i)_k (the widths h_i cancel)."""
        K = L.shape[0]
        n = U.shape[1]
        E = (U.shape[0] - 1) // K
        g[:, :] = 0.0
        dref = np.empty((K, n))
        for i in range(E):
            for k in range(K):
                for c in range(n):
                    a = 0.0
                    for j in range(K + 1):
                        a += D[k, j] * U[i * K + j, c]
                    dref[k, c] = a
            for j in range(K + 1):
                for c in range(n):
                    a = 0.0
                    for k in range(K):
                        a += w[k] * L[k, j] * dref[k, c]
                    g[i * K + j, c] += a

    @njit(cache=True, error_model="numpy")
    def _monodromy(phis, M):
        """M <- phis[E-1] ... phis[0]."""
        E, n = phis.shape[0], phis.shape[1]
        T = np.empty((n, n))
        for r in range(n):
            for c in range(n):
                M[r, c] = 1.0 if r == c else 0.0
        for i in range(E):
            for r in range(n):
                for c in range(n):
                    a = 0.0
                    for q in range(n):
                        a += phis[i, r, q] * M[q, c]
                    T[r, c] = a
            for r in range(n):
                for c in range(n):
                    M[r, c] = T[r, c]

    NEWTON_CONVERGED, NEWTON_NONFINITE, NEWTON_DIVERGED, NEWTON_MAX_ITER, NEWTON_SINGULAR = 0, 1, 2, 3, 4
    NEWTON_CONTINUE = 5

    @njit(cache=True, error_model="numpy")
    def _newton_residual(Fc, Bj, dcol, y, y_prev, wt, ds, Uref, g, K, cT, cp, rc, rhs):
        """The residual of a Newton iteration from f and f_p (Fc (M, n), Bj (M, n)) at the Gauss points and
        the derivatives dcol (NTST, NCOL, n) there: rhs (nU + 2) and the interval columns cT, cp, rc
        (NTST, NCOL n) for `_condense_all`. Returns the max-norm of the collocation, periodicity and phase
        rows (inf where a collocation row is nan)."""
        E = dcol.shape[0]
        n = g.shape[1]
        nn = E * K + 1
        nU = nn * n
        U = y[:nU].reshape(nn, n)
        T = y[nU]
        rmax = 0.0
        for i in range(E):
            for k in range(K):
                for c in range(n):
                    q = k * n + c
                    m = i * K + k
                    v = dcol[i, k, c] - T * Fc[m, c]
                    rc[i, q] = v
                    cT[i, q] = -Fc[m, c]
                    cp[i, q] = -T * Bj[m, c]
                    rhs[i * K * n + q] = v
                    if np.isnan(v):
                        rmax = np.inf
                    elif abs(v) > rmax:
                        rmax = abs(v)
        nc = E * K * n
        for c in range(n):
            v = U[0, c] - U[nn - 1, c]
            rhs[nc + c] = v
            if abs(v) > rmax:
                rmax = abs(v)
        ph = 0.0
        for j in range(nn):
            for c in range(n):
                ph += g[j, c] * (U[j, c] - Uref[j, c])
        rhs[nc + n] = ph
        if abs(ph) > rmax:
            rmax = abs(ph)
        ra = 0.0
        for j in range(nU + 2):
            ra += wt[j] * (y[j] - y_prev[j])
        rhs[nc + n + 1] = ra - ds
        return rmax

    @njit(cache=True, error_model="numpy")
    def _newton_update(y, dy, tol, rtol, rmax, out):
        """y -= dy (nU + 2) and the convergence tests of a Newton iteration (residual max-norm rmax):
        out[0] = the step, out[3] = the previous iteration's step (negative before the first; updated).
        Returns a NEWTON_* code (NEWTON_CONTINUE: not converged yet)."""
        step = 0.0
        ymax = 0.0
        for j in range(dy.shape[0]):
            d = dy[j]
            if not np.isfinite(d):
                out[0] = np.inf
                return NEWTON_NONFINITE
            y[j] -= d
            if abs(d) > step:
                step = abs(d)
            if abs(y[j]) > ymax:
                ymax = abs(y[j])
        out[0] = step
        prev_step = out[3]
        out[3] = step
        if step <= tol and rmax <= max(rtol, 1e3 * step):
            return NEWTON_CONVERGED
        if prev_step >= 0.0 and step <= 1e2 * tol and step < 1e-2 * prev_step \
                and step ** 3 <= tol * prev_step ** 2:
            return NEWTON_CONVERGED
        if step > 1e6 * (1.0 + ymax):
            return NEWTON_DIVERGED
        return NEWTON_CONTINUE

    @njit(cache=True, error_model="numpy")
    def _newton_iteration(Fc, Aj, Bj, dcol, y, y_prev, wt, ds, Uref, g, D, L, h, K, tol, rtol,
                          LUf, piv, X, ld, Zint, W, pw, Ub, F, pf, ids, out):
        """One iteration of `_newton` from f, f_x and f_p (Fc (M, n), Aj (M, n, n), Bj (M, n)) at the Gauss
        points and the derivatives dcol (NTST, NCOL, n) there: residual, condensation, solution, y updated
        in place. out[0] = the step, out[1] = log|det|, out[2] = sign of the condensed matrix, out[3] = the
        previous iteration's step (negative before the first; updated). Returns a NEWTON_* code
        (NEWTON_CONTINUE: not converged yet). `newton_iteration` makes the same calls from Python."""
        E = h.shape[0]
        n = g.shape[1]
        nU = (E * K + 1) * n
        T = y[nU]
        cT = np.empty((E, K * n))
        cp = np.empty((E, K * n))
        rc = np.empty((E, K * n))
        rhs = np.empty(nU + 2)
        dy = np.empty(nU + 2)
        rmax = _newton_residual(Fc, Bj, dcol, y, y_prev, wt, ds, Uref, g, K, cT, cp, rc, rhs)
        logd, sgn = _condense_all(D, L, h, T, Aj.reshape(E, K, n, n), cT, cp, rc, g, wt, LUf, piv, X, ld,
                                  Zint, W, pw, Ub, F, pf, ids)
        out[1] = logd
        out[2] = sgn
        if sgn == 0.0:
            return NEWTON_SINGULAR
        Src = np.ascontiguousarray(X[:, :, n + 2])
        _solve_all(LUf, piv, X, Zint, W, pw, Ub, F, pf, rhs, Src, True, dy)
        return _newton_update(y, dy, tol, rtol, rmax, out)

    @njit(cache=True, error_model="numpy")
    def _chord_residual(Fc, dcol, y, y_prev, wt, ds, Uref, g, K, rhs):
        """The residual rhs (nU + 2) of a chord iteration from f (Fc (M, n)) and the derivatives dcol
        (NTST, NCOL, n) at the Gauss points."""
        E = dcol.shape[0]
        n = g.shape[1]
        nn = E * K + 1
        nU = nn * n
        U = y[:nU].reshape(nn, n)
        T = y[nU]
        for i in range(E):
            for k in range(K):
                for c in range(n):
                    rhs[(i * K + k) * n + c] = dcol[i, k, c] - T * Fc[i * K + k, c]
        nc = E * K * n
        for c in range(n):
            rhs[nc + c] = U[0, c] - U[nn - 1, c]
        ph = 0.0
        for j in range(nn):
            for c in range(n):
                ph += g[j, c] * (U[j, c] - Uref[j, c])
        rhs[nc + n] = ph
        ra = 0.0
        for j in range(nU + 2):
            ra += wt[j] * (y[j] - y_prev[j])
        rhs[nc + n + 1] = ra - ds

    @njit(cache=True, error_model="numpy")
    def _chord_update(y, dy, out):
        """y -= dy and out[0] = the step (inf where it is not finite: y then unchanged)."""
        step = 0.0
        for j in range(dy.shape[0]):
            if not np.isfinite(dy[j]):
                out[0] = np.inf
                return
            if abs(dy[j]) > step:
                step = abs(dy[j])
        for j in range(dy.shape[0]):
            y[j] -= dy[j]
        out[0] = step

    @njit(cache=True, error_model="numpy")
    def _newton(fjac, y, y_prev, wt, ds, par, free, Uref, g, D, L, h, K, tol, rtol, max_iter,
                LUf, piv, X, ld, Zint, W, pw, Ub, F, pf, ids, out):
        """Newton on (collocation, periodicity, phase, arclength) for a compiled f_jac kernel
        fjac(X, par, free, F, A, B) (`compiled_system`), the arithmetic and tests of `_Engine._newton`
        (`_newton_iteration` at each step): y is updated in place, the factors of the last linearisation
        are left in the work arrays. out[0] = last step, out[1] = log|det|, out[2] = sign of the condensed
        matrix (out (4,)). Returns (code, iterations)."""
        E = h.shape[0]
        n = g.shape[1]
        nn = E * K + 1
        nU = nn * n
        M = E * K
        ucol = np.empty((E, K, n))
        dcol = np.empty((E, K, n))
        Fc = np.empty((M, n))
        Aj = np.empty((M, n, n))
        Bj = np.empty((M, n))
        pv = par.copy()
        out[3] = -1.0
        for it in range(1, max_iter + 1):
            U = y[:nU].reshape(nn, n)
            pv[free] = y[nU + 1]
            _at_points(L, D, h, U, ucol, dcol)
            fjac(ucol.reshape(M, n), pv, free, Fc, Aj, Bj)
            code = _newton_iteration(Fc, Aj, Bj, dcol, y, y_prev, wt, ds, Uref, g, D, L, h, K, tol, rtol,
                                     LUf, piv, X, ld, Zint, W, pw, Ub, F, pf, ids, out)
            if code != NEWTON_CONTINUE:
                return code, it
        return NEWTON_MAX_ITER, max_iter


# The iterations called from Python (the F-4's f and Jacobians are Python calls) are these calls of the
# compiled parts, not one compiled kernel each: a kernel that calls others is optimised again with their
# code inlined, so that `_newton_iteration` alone would take about as long to compile as its parts together.

def newton_iteration(Fc, Aj, Bj, dcol, y, y_prev, wt, ds, Uref, g, D, L, h, K, tol, rtol,
                     LUf, piv, X, ld, Zint, W, pw, Ub, F, pf, ids, out) -> int:
    """`_newton_iteration` (same arguments, same arithmetic) as calls of its compiled parts."""
    E, n = h.shape[0], g.shape[1]
    nU = (E * K + 1) * n
    T = y[nU]
    cT = np.empty((E, K * n))
    cp = np.empty((E, K * n))
    rc = np.empty((E, K * n))
    rhs = np.empty(nU + 2)
    dy = np.empty(nU + 2)
    rmax = _newton_residual(Fc, Bj, dcol, y, y_prev, wt, ds, Uref, g, K, cT, cp, rc, rhs)
    logd, sgn = _condense_all(D, L, h, T, Aj.reshape(E, K, n, n), cT, cp, rc, g, wt, LUf, piv, X, ld,
                              Zint, W, pw, Ub, F, pf, ids)
    out[1] = logd
    out[2] = sgn
    if sgn == 0.0:
        return NEWTON_SINGULAR
    Src = np.ascontiguousarray(X[:, :, n + 2])
    _solve_all(LUf, piv, X, Zint, W, pw, Ub, F, pf, rhs, Src, True, dy)
    return _newton_update(y, dy, tol, rtol, rmax, out)


def chord_iteration(Fc, dcol, y, y_prev, wt, ds, Uref, g, K, LUf, piv, X, Zint, W, pw, Ub, F, pf, out) -> None:
    """One chord iteration: the residual from f (Fc (M, n)) and the derivatives dcol (NTST, NCOL, n) at
    the Gauss points, solved with the factors of an earlier linearisation (`_condense_all`'s, of a
    nearby orbit), y updated in place. out[0] = the step (inf where it is not finite: y then
    unchanged)."""
    E, n = dcol.shape[0], g.shape[1]
    nU = (E * K + 1) * n
    rhs = np.empty(nU + 2)
    dy = np.empty(nU + 2)
    _chord_residual(Fc, dcol, y, y_prev, wt, ds, Uref, g, K, rhs)
    Src = np.empty((E, K * n))
    _solve_all(LUf, piv, X, Zint, W, pw, Ub, F, pf, rhs, Src, False, dy)
    _chord_update(y, dy, out)
