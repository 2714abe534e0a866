"""Basins of attraction on a grid of initial conditions: batch runs, each final state labelled by its attractor."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from f4bif.simulate.integrate_batch import BatchOptions, BatchResult, simulate_batch

DEPARTED = "departed"    # the run left the aerodynamic tables
UNSETTLED = "none"       # the final state is near no given attractor


def initial_grid(x_ref, state_names: Sequence[str], axes: Mapping[str, tuple[float, float, int]]):
    """(X0 (N, n), shape): x_ref with the named states on a regular grid (internal units), C order."""
    x_ref = np.asarray(x_ref, dtype=float)
    names = list(state_names)
    for k, (lo, hi, m) in axes.items():
        if k not in names:
            raise KeyError(f"grid axis {k!r} is not a state; have {names}")
        if not (hi > lo and int(m) >= 1):
            raise ValueError(f"grid axis {k!r}: need lo < hi and at least one point (got {lo}, {hi}, {m})")
    vals = [np.linspace(lo, hi, int(m)) for lo, hi, m in axes.values()]
    mesh = np.meshgrid(*vals, indexing="ij")
    X0 = np.tile(x_ref, (mesh[0].size, 1))
    for k, g in zip(axes, mesh):
        X0[:, names.index(k)] = g.ravel()
    return X0, tuple(int(m) for _, _, m in axes.values())


@dataclass
class BasinMap:
    labels: np.ndarray            # (N,) attractor label, DEPARTED or UNSETTLED
    distance: np.ndarray          # (N,) scaled distance to the nearest attractor
    shape: tuple[int, ...]
    batch: BatchResult

    def grid(self) -> np.ndarray:
        return self.labels.reshape(self.shape)

    def fractions(self) -> dict[str, float]:
        u, c = np.unique(self.labels, return_counts=True)
        return {str(k): float(v) / self.labels.size for k, v in zip(u, c)}


def classify(batch: BatchResult, attractors: Mapping[str, np.ndarray], scale, tol: float = 1.0):
    """Label each final state by the nearest attractor within `tol` in the norm max_i |dx_i| / scale_i.

    `attractors` maps a label to a state (internal units; e.g. stable equilibria from branches);
    `scale` (n,) sets what counts as near (e.g. 2 deg in angles, 5 deg/s in rates, 5 m/s in V).
    Returns (labels, distance).
    """
    scale = np.broadcast_to(np.asarray(scale, dtype=float), (batch.x_final.shape[1],))
    if not np.all(scale > 0):
        raise ValueError("scale must be > 0 in every state")
    labels = np.full(batch.n, UNSETTLED, dtype=object)
    dist = np.full(batch.n, np.inf)
    for lab, xa in attractors.items():
        d = np.max(np.abs(batch.x_final - np.asarray(xa, dtype=float)) / scale, axis=1)
        better = (d < dist)
        dist[better] = d[better]
        labels[better & (d <= tol)] = lab
        labels[better & (d > tol)] = UNSETTLED
    labels[batch.status != 0] = DEPARTED
    return labels, dist


def basin_map(model, x_ref, axes, controls, t_span, attractors, scale, *, tol: float = 1.0,
              options: BatchOptions | None = None, **kw) -> BasinMap:
    """Run the grid of initial conditions together and classify where each one ends."""
    X0, shape = initial_grid(x_ref, model.state_names, axes)
    b = simulate_batch(model, X0, controls, t_span, options=options, **kw)
    labels, dist = classify(b, attractors, scale, tol)
    return BasinMap(labels, dist, shape, b)
