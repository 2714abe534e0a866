"""Initial conditions: a regular grid over a slice of states, or Sobol quasi-random points in a box."""

from __future__ import annotations

import warnings
from typing import Mapping, Sequence

import numpy as np

from f4bif.errors import DataError
from f4bif.simulate.basins import initial_grid


def _check_axes(state_names: Sequence[str], axes: Mapping[str, tuple]) -> None:
    for k, ax in axes.items():
        if k not in state_names:
            raise DataError(f"is not a state of this model (states: {', '.join(state_names)})", key=k)
        lo, hi = ax[0], ax[1]
        if not hi > lo:
            raise DataError(f"needs lo < hi (got {lo:g}, {hi:g})", key=k)
        if len(ax) > 2 and int(ax[2]) < 1:
            raise DataError(f"needs at least one point (got {ax[2]})", key=k)


def grid_samples(x_ref, state_names: Sequence[str], axes: Mapping[str, tuple[float, float, int]]):
    """(X0 (N, n), shape): `x_ref` with the named states on a regular grid (internal units, C order: the
    last axis varies fastest). A bad axis raises `DataError` keyed by the state name."""
    _check_axes(state_names, axes)
    return initial_grid(x_ref, state_names, axes)


def sobol_samples(x_ref, state_names: Sequence[str], box: Mapping[str, tuple[float, float]], n: int,
                  seed: int = 0):
    """(X0 (n, n_states), shape=(n,)): `x_ref` with the named states set from a scrambled Sobol sequence
    (scipy.stats.qmc) in the box, the same points for the same seed."""
    from scipy.stats import qmc  # deferred: scipy.stats is slow to import and needed only here
    _check_axes(state_names, box)
    if int(n) < 1:
        raise DataError(f"needs at least one sample (got {n})", key="samples")
    names = list(state_names)
    eng = qmc.Sobol(d=len(box), scramble=True, seed=int(seed))
    with warnings.catch_warnings():     # n need not be a power of two here
        warnings.simplefilter("ignore", UserWarning)
        u = eng.random(int(n))
    lo = np.array([b[0] for b in box.values()], float)
    hi = np.array([b[1] for b in box.values()], float)
    X0 = np.tile(np.asarray(x_ref, float), (int(n), 1))
    for j, k in enumerate(box):
        X0[:, names.index(k)] = lo[j] + u[:, j] * (hi[j] - lo[j])
    return X0, (int(n),)


def segment_samples(x_from, x_to, state_names: Sequence[str], s_axis: tuple[float, float, int],
                    offset: Mapping[str, tuple[float, float, int]] | None = None):
    """(X0 (N, n), shape, coords (N, 1 or 2)): points of the straight line through two states,
    x_from + s (x_to - x_from) for s on a regular grid (s = 0 at x_from, 1 at x_to), and with `offset`
    (one state: (lo, hi, points), internal units) that state shifted by each offset from every point of the
    line: the plane through both states and that state's direction. C order, the offset varying fastest;
    coords holds (s, offset) of every sample. A bad axis raises `DataError`."""
    offset = dict(offset or {})
    x_from, x_to = np.asarray(x_from, float), np.asarray(x_to, float)
    lo, hi, m = s_axis
    if not hi > lo or int(m) < 1:
        raise DataError(f"needs lo < hi and at least one point (got {lo:g}, {hi:g}, {m})", key="s")
    if len(offset) > 1:
        raise DataError(f"takes at most one state (got {', '.join(offset)})", key="offset")
    _check_axes(state_names, offset)
    s = np.linspace(lo, hi, int(m))
    line = x_from[None, :] + s[:, None] * (x_to - x_from)[None, :]
    if not offset:
        return line, (int(m),), s[:, None]
    (k, (olo, ohi, om)), = offset.items()
    d = np.linspace(olo, ohi, int(om))
    X0 = np.repeat(line, d.size, axis=0)
    X0[:, list(state_names).index(k)] += np.tile(d, s.size)
    coords = np.column_stack([np.repeat(s, d.size), np.tile(d, s.size)])
    return X0, (int(m), int(om)), coords
