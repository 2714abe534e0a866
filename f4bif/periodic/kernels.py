"""Compiled loops of the collocation system (numba): the Jacobian blocks of `Collocation.linearise`.

The module imports numba; `collocation` imports it only when the blocks are built (and uses numpy where
numba is missing). Each loop does the numpy expression's operations in its order: the same numbers.
"""

from __future__ import annotations

import numpy as np

try:
    from numba import njit
except ImportError:           # pragma: no cover - numba is a dependency; numpy does the same
    njit = None

AVAILABLE = njit is not None

if AVAILABLE:
    @njit(cache=True)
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
