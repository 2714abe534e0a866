"""Adaptive mesh for collocation: equidistribute |u^(NCOL+1)|^(1/(NCOL+1)) over the intervals, as AUTO-07p."""

from __future__ import annotations

import numpy as np

from f4bif.periodic.collocation import Mesh, reference_basis


def derivative_measure(mesh: Mesh, U: np.ndarray) -> np.ndarray:
    """Per-interval density sum_c |u_c^(NCOL+1)|^(1/(NCOL+1)) estimated from jumps of u^(NCOL).

    The NCOL-th derivative is constant on each interval; its jumps between neighbouring intervals,
    divided by the distance of their midpoints, estimate the next derivative (periodic wrap-around).
    """
    ncol = mesh.ncol
    _, _, _, _, _, dn = reference_basis(ncol)
    h = mesh.h
    nodes = mesh.interval_nodes(U)                          # (NTST, NCOL+1, n)
    d = np.einsum("j,ijc->ic", dn, nodes) / h[:, None] ** ncol
    hm = 0.5 * (h + np.roll(h, 1))                          # distance of midpoints of i-1 and i
    g = np.abs(d - np.roll(d, 1, axis=0)) / hm[:, None]     # at the left end of interval i
    e = 0.5 * (g + np.roll(g, -1, axis=0))                  # interval average
    return np.sum(e ** (1.0 / (ncol + 1)), axis=1)


def adapted_mesh(mesh: Mesh, U: np.ndarray, ntst: int | None = None, floor: float = 0.05) -> Mesh:
    """A new mesh of `ntst` intervals (default: the same number) equidistributing the measure.

    `floor` (fraction of the mean density) keeps intervals from growing without bound where the
    solution is locally a low-degree polynomial. A zero measure (a constant orbit) gives a uniform mesh.
    """
    ntst = mesh.ntst if ntst is None else int(ntst)
    dens = derivative_measure(mesh, U)
    if not np.all(np.isfinite(dens)) or dens.sum() <= 0:
        return Mesh(np.linspace(0.0, 1.0, ntst + 1), mesh.ncol)
    dens = dens + floor * dens.mean()
    cum = np.concatenate([[0.0], np.cumsum(dens * mesh.h)])
    target = np.linspace(0.0, cum[-1], ntst + 1)
    t = np.interp(target, cum, mesh.t)
    t[0], t[-1] = 0.0, 1.0
    return Mesh(t, mesh.ncol)


def remesh(old: Mesh, U: np.ndarray, new: Mesh) -> np.ndarray:
    """Node values on `new` of the collocation polynomial U defined on `old`."""
    return np.vstack([old.evaluate(U, new.node_times()[:-1]), U[-1:]])
