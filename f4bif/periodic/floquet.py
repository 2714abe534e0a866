"""Floquet multipliers from the collocation Jacobian: per-interval condensation into transfer matrices."""

from __future__ import annotations

import numpy as np


def transfer_matrices(blk: np.ndarray) -> np.ndarray:
    """Per-interval transfer matrices Phi_i (NTST, n, n) with u(t_i+1) = Phi_i u(t_i) for the linearised
    collocation equations; `blk` (NTST, NCOL, NCOL+1, n, n) holds the blocks d r_ik / d u_ij.

    The interior nodes of each interval are eliminated (condensation of parameters, as AUTO-07p does).
    """
    ntst, ncol, ncp1, n, _ = blk.shape
    B = np.transpose(blk, (0, 1, 3, 2, 4)).reshape(ntst, ncol * n, ncp1 * n)
    left = B[:, :, :n]
    rest = B[:, :, n:]
    X = np.linalg.solve(rest, -left)          # (NTST, ncol*n, n): interior and end nodes from u(t_i)
    return X[:, -n:, :]


def monodromy(blk: np.ndarray | None = None, phis: np.ndarray | None = None) -> np.ndarray:
    """The monodromy matrix Phi_{N-1} ... Phi_0 of the discretised variational equation, from the
    collocation blocks or from already condensed transfer matrices `phis` (NTST, n, n)."""
    phis = transfer_matrices(blk) if phis is None else phis
    from f4bif.periodic import kernels  # deferred: numba, imported when an orbit is first computed
    if kernels.AVAILABLE:
        M = np.empty((phis.shape[1], phis.shape[1]))
        kernels._monodromy(np.ascontiguousarray(phis, dtype=float), M)
        return M
    M = np.eye(phis.shape[1])
    for P in phis:
        M = P @ M
    return M


def floquet_multipliers(blk: np.ndarray | None = None, phis: np.ndarray | None = None
                        ) -> tuple[np.ndarray, float]:
    """Multipliers ordered trivial first (the one nearest 1), then by decreasing modulus; and |mu_0 - 1|."""
    mu = np.linalg.eigvals(monodromy(blk, phis))
    i0 = int(np.argmin(np.abs(mu - 1.0)))
    rest = np.delete(mu, i0)
    rest = rest[np.argsort(-np.abs(rest), kind="stable")]
    out = np.concatenate([[mu[i0]], rest])
    return out, float(abs(mu[i0] - 1.0))


def is_stable(mu: np.ndarray, tol: float = 1e-6) -> bool:
    """Orbitally asymptotically stable: every non-trivial multiplier strictly inside the unit circle."""
    return bool(np.all(np.abs(mu[1:]) < 1.0 - tol)) if mu.size > 1 else True


def n_unstable(mu: np.ndarray, tol: float = 1e-6) -> int:
    """Number of non-trivial multipliers outside the unit circle."""
    return int(np.sum(np.abs(mu[1:]) > 1.0 + tol))


def floquet_function(blk: np.ndarray, target: complex) -> tuple[complex, np.ndarray]:
    """The multiplier nearest `target` and its eigenfunction at all NTST*NCOL+1 nodes (real part, max-norm 1):
    v(0) an eigenvector of the monodromy matrix, carried interval by interval through the linearised
    collocation equations (interior nodes included)."""
    ntst, ncol, ncp1, n, _ = blk.shape
    B = np.transpose(blk, (0, 1, 3, 2, 4)).reshape(ntst, ncol * n, ncp1 * n)
    X = np.linalg.solve(B[:, :, n:], -B[:, :, :n])           # (NTST, ncol*n, n): nodes 1..ncol from node 0
    M = np.eye(n)
    for P in X[:, -n:, :]:
        M = P @ M
    mu, V = np.linalg.eig(M)
    k = int(np.argmin(np.abs(mu - target)))
    v = V[:, k]
    v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))
    out = np.empty((ntst * ncol + 1, n), dtype=complex)
    out[0] = v
    for i in range(ntst):
        nodes = X[i] @ out[i * ncol]
        out[i * ncol + 1:(i + 1) * ncol + 1] = nodes.reshape(ncol, n)
    re = out.real
    return complex(mu[k]), re / np.abs(re).max()
