"""Attractors a trajectory can end on: an equilibrium (one state) or a periodic orbit (the points of its
profile, its amplitude and period), each with a label and its stability."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from f4bif.model.trim import newton


@dataclass(frozen=True)
class Attractor:
    """`points` (P, n): the equilibrium (P = 1) or the orbit's profile, internal units.
    `amplitude` (n,): max - min over the orbit (zeros for an equilibrium); `period` in s (nan: none)."""

    label: str
    kind: str                          # equilibrium | cycle
    points: np.ndarray
    stable: bool | None = None
    amplitude: np.ndarray | None = None
    period: float = float("nan")
    source: dict[str, Any] = field(default_factory=dict)   # result file, branch id, point index, parameter

    @property
    def state(self) -> np.ndarray:
        """The equilibrium, or the orbit's mean state."""
        return self.points.mean(axis=0)


def jacobian(f: Callable, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of a batched f (rows of states) at x."""
    x = np.asarray(x, float)
    n = x.size
    E = np.eye(n) * h * np.maximum(1.0, np.abs(x))[:, None]
    rows = np.concatenate([x + E, x - E])
    F = np.asarray(f(rows), float)
    return ((F[:n] - F[n:]) / (2 * np.diag(E))[:, None]).T


def equilibrium_attractor(label: str, f: Callable, x_guess, *, refine: bool = True, names=None,
                          source: dict | None = None) -> Attractor:
    """The equilibrium of the batched vector field `f` near `x_guess` (Newton when `refine`), its stability
    from the eigenvalues of a finite-difference Jacobian (all Re < 0: stable)."""
    x = np.asarray(x_guess, float)
    if refine:
        x = newton(f, x, names=names, what=f"equilibrium {label}")
    ev = np.linalg.eigvals(jacobian(f, x))
    src = dict(source or {})
    src["max_real_eigenvalue"] = float(np.max(ev.real))
    return Attractor(label, "equilibrium", x[None, :], bool(np.all(ev.real < 0)), np.zeros(x.size),
                     float("nan"), src)


def cycle_attractor(label: str, profile, period: float, *, stable: bool | None = None,
                    source: dict | None = None) -> Attractor:
    """A periodic orbit from its profile (M, n) (e.g. one orbit of a `PeriodicBranch`) and period (s)."""
    P = np.asarray(profile, float)
    return Attractor(label, "cycle", P, stable, P.max(axis=0) - P.min(axis=0), float(period), dict(source or {}))
