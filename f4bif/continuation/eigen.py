"""Eigen data along a branch: eigenpairs ordered by continuity, figure-4 indicators, exact sensitivities."""

from __future__ import annotations

import numpy as np

from .system import ODESystem

# step of the central differences of the exact Jacobian used for the second derivatives in the
# sensitivities (parameter step SENS_STEP (1 + |par_j|)):
# truncation ~ h^2 |J'''| ~ 1e-12, rounding ~ eps |J| / h ~ 1e-10
SENS_STEP = 1e-6


def eig_normalised(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and unit-2-norm right eigenvectors (columns), each scaled so its largest entry is real > 0."""
    w, V = np.linalg.eig(A)
    V = V / np.linalg.norm(V, axis=0)
    k = np.argmax(np.abs(V), axis=0)
    ph = V[k, np.arange(V.shape[1])]
    V = V * (np.abs(ph) / ph)
    return w, V


def match_order(w_prev: np.ndarray, V_prev: np.ndarray, w: np.ndarray, V: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Reorder (w, V) so that column j continues column j of the previous point.

    The assignment minimises |lambda_i - lambda_j| / (1 + |lambda_i|) + (1 - |v_i^H v_j|) (a minimum-cost
    assignment); each eigenvector's phase is then turned so that v_prev^H v is real and positive.
    """
    ov = np.abs(V_prev.conj().T @ V)
    dl = np.abs(w_prev[:, None] - w[None, :]) / (1.0 + np.abs(w_prev[:, None]))
    col = _hungarian(dl + (1.0 - ov))
    w, V = w[col], V[:, col]
    d = np.sum(V_prev.conj() * V, axis=0)
    ph = np.where(np.abs(d) > 1e-14, np.abs(d) / np.where(d == 0, 1, d), 1.0)
    return w, V * ph


def _eig_normalised_batch(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`eig_normalised` of every matrix of A (N, n, n) in one call."""
    w, V = np.linalg.eig(A)
    V = V / np.linalg.norm(V, axis=1)[:, None, :]
    k = np.argmax(np.abs(V), axis=1)
    ph = np.take_along_axis(V, k[:, None, :], axis=1)
    return w, V * (np.abs(ph) / ph)


def _assignment(cost: np.ndarray) -> np.ndarray:
    """Column of each row in the minimum-cost assignment: the row minima when they form a permutation
    (then no other assignment costs less), else `_hungarian`."""
    col = np.argmin(cost, axis=1)
    if len(set(col.tolist())) == col.size:
        return col
    return _hungarian(cost)


def _hungarian(cost: np.ndarray) -> np.ndarray:
    """Column of each row in the minimum-cost assignment of a square cost matrix (>= 0), by scipy's sparse
    bipartite matching (LAPJVsp); scipy.optimize's `linear_sum_assignment` solves the same problem but its
    import costs about 0.5 s of every start-up. Every entry is an edge: 1 is added so that none is zero (a
    zero would read as a missing edge), which shifts every full matching's cost by n alike."""
    from scipy.sparse import csr_array  # deferred: only when the row minima are not a permutation
    from scipy.sparse.csgraph import min_weight_full_bipartite_matching  # deferred: as above

    return np.asarray(min_weight_full_bipartite_matching(csr_array(np.asarray(cost, float) + 1.0))[1])


def track_eigen(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (N, n) and eigenvectors (N, n, n) of the matrices A (N, n, n), ordered along the branch.

    The ordering and phases of `match_order` applied point after point. The eigen-decompositions, the
    overlaps v_i(k-1)^H v_j(k) of the raw decompositions and the eigenvalue distances are computed for all
    points at once; point by point there remain the assignment (on the rows permuted to the previous
    order) and the phase chain. (Rounding differs from `match_order` by ~1e-16, which can only matter
    where two assignments cost exactly the same, e.g. the two members of a complex pair as it turns real.)
    """
    A = np.asarray(A)
    N, n = A.shape[0], A.shape[1]
    if N == 0:
        return np.empty((0, n), complex), np.empty((0, n, n), complex)
    w, V = _eig_normalised_batch(A)
    order = np.empty((N, n), dtype=np.intp)
    order[0] = np.lexsort((-w[0].imag, -w[0].real))   # first point: by real part, descending
    phase = np.ones((N, n), complex)
    if N > 1:
        D = np.matmul(np.swapaxes(V[:-1], 1, 2).conj(), V[1:])          # (N-1, n, n), raw orders
        cost = (np.abs(w[:-1, :, None] - w[1:, None, :]) / (1.0 + np.abs(w[:-1, :, None]))
                + (1.0 - np.abs(D)))
        # the row minima of every cost matrix at once: on the rows permuted to the previous order they
        # are these minima permuted, and they form a permutation there exactly when they do here
        mins = np.argmin(cost, axis=2)
        srt = np.sort(mins, axis=1)
        perm = np.all(srt[:, 1:] != srt[:, :-1], axis=1) if n > 1 else np.ones(N - 1, bool)
        prev = order[0]
        for k in range(1, N):
            prev = order[k] = mins[k - 1][prev] if perm[k - 1] else _assignment(cost[k - 1, prev])
        # phases: v(k) turned so that v(k-1)^H v(k) is real > 0, i.e. phase(k) = phase(k-1) |d| / d with
        # d the raw overlap; the chain restarts at 1 where |d| <= 1e-14 (as in match_order)
        d = D[np.arange(N - 1)[:, None], order[:-1], order[1:]]
        ad = np.abs(d)
        ok = ad > 1e-14
        step = np.where(ok, ad / np.where(d == 0, 1, d), 1.0)
        for j in range(n):
            starts = np.concatenate([[0], 1 + np.nonzero(~ok[:, j])[0], [N]])
            for a, b in zip(starts[:-1], starts[1:]):
                if b - a > 1:
                    c = np.cumprod(step[a:b - 1, j])
                    phase[a + 1:b, j] = c / np.abs(c)
    W = np.take_along_axis(w, order, axis=1)
    VV = np.take_along_axis(V, order[:, None, :], axis=2) * phase[:, None, :]
    return W, VV


def figure4_indicators(eigvals: np.ndarray) -> dict[str, np.ndarray]:
    """Per point: the real eigenvalue of smallest magnitude and the complex eigenvalue with Im > 0 whose
    real part is nearest zero (NaN where there is none), as plotted in the paper's figure 4, and their
    column indices in `eigvals` (-1 where there is none; e.g. to pick their sensitivities)."""
    w = np.asarray(eigvals)
    N = w.shape[0]
    tol = 1e-12 * (1 + np.abs(w))
    real = np.abs(w.imag) <= tol
    cplx = w.imag > tol
    rows = np.arange(N)
    i_r = np.argmin(np.where(real, np.abs(w.real), np.inf), axis=1)
    i_c = np.argmin(np.where(cplx, np.abs(w.real), np.inf), axis=1)
    has_r, has_c = real.any(axis=1), cplx.any(axis=1)
    lam_r = np.where(has_r, w[rows, i_r].real, np.nan) if N else np.full(0, np.nan)
    c_re = np.where(has_c, w[rows, i_c].real, np.nan) if N else np.full(0, np.nan)
    c_im = np.where(has_c, w[rows, i_c].imag, np.nan) if N else np.full(0, np.nan)
    return {"lambda_real_min": lam_r, "lambda_complex_re": c_re, "lambda_complex_im": c_im,
            "lambda_real_min_index": np.where(has_r, i_r, -1), "lambda_complex_index": np.where(has_c, i_c, -1)}


def left_eigenvectors(V: np.ndarray) -> np.ndarray:
    """Left eigenvectors W (columns) with W^H V = I, i.e. w_i^H A = lambda_i w_i^H and w_i^H v_i = 1."""
    return np.linalg.inv(V).conj().T


def _djac(system: ODESystem, x, par, dx, j: int) -> np.ndarray:
    """d f_x / d par_j along (dx, e_j): central difference with parameter step SENS_STEP (1 + |par_j|)."""
    h = SENS_STEP * (1.0 + abs(par[j]))
    e = np.zeros_like(par)
    e[j] = h
    Jp = system.dfdxp(x + h * dx, par + e, ())
    Jm = system.dfdxp(x - h * dx, par - e, ())
    return (Jp - Jm) / (2 * h)


def eigen_sensitivities(system: ODESystem, x, par, V: np.ndarray, A: np.ndarray | None = None,
                        ) -> tuple[np.ndarray, np.ndarray]:
    """d lambda_i / d par_j at the equilibrium (x, par) for eigenvectors V (columns) of f_x.

    Returns (total, partial), both (n, npar) complex:
      partial = w_i^H (d f_x / d par_j) v_i / (w_i^H v_i)                     (state held fixed)
      total   = w_i^H (d f_x / d par_j + f_xx[., dx/dpar_j]) v_i / (w_i^H v_i), dx/dpar_j = -f_x^{-1} f_par_j
    (the equilibrium moves with par_j, all other parameters fixed). The second derivatives are central
    differences of the exact Jacobian (parameter step SENS_STEP (1 + |par_j|), the state moving with it;
    error ~1e-9 relative).
    """
    x = np.asarray(x, float)
    par = np.asarray(par, float)
    A = system.dfdxp(x, par, ()) if A is None else A
    W = left_eigenvectors(V)
    fp = system.dfdp(x, par)
    try:
        dxdp = -np.linalg.solve(A, fp)
    except np.linalg.LinAlgError:
        dxdp = np.full_like(fp, np.nan)
    n, npar = A.shape[0], par.size
    total = np.empty((n, npar), complex)
    partial = np.empty((n, npar), complex)
    zero_x = np.zeros_like(x)
    for j in range(npar):
        Dp = _djac(system, x, par, zero_x, j)
        partial[:, j] = np.sum(W.conj() * (Dp @ V), axis=0)
        if np.all(np.isfinite(dxdp[:, j])):
            Dt = _djac(system, x, par, dxdp[:, j], j)
            total[:, j] = np.sum(W.conj() * (Dt @ V), axis=0)
        else:
            total[:, j] = np.nan
    return total, partial
