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
