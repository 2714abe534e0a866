"""`ODESystem`: the generic x' = f(x, par) every engine works on, with exact (complex-step) Jacobians by default."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

_H = 1e-30  # complex-step size: derivatives exact to rounding, no subtractive cancellation


def complex_step_jacobian(fun: Callable[[np.ndarray], np.ndarray], z: np.ndarray) -> np.ndarray:
    """d fun / d z at real z by the complex step, one column per component of z."""
    z = np.asarray(z, dtype=float)
    cols = []
    for j in range(z.size):
        zc = z.astype(complex)
        zc[j] += 1j * _H
        cols.append(np.imag(fun(zc)) / _H)
    return np.stack(cols, axis=-1)


@dataclass
class ODESystem:
    """x' = f(x, par), x in R^n, par in R^npar.

    `f(x, par)` must accept complex `x` and `par` when `jac_x`/`jac_p` are not given: the Jacobians are
    then computed by the complex step (exact to rounding). `symmetry` is an optional pair of callables
    (Sx, Spar) mapping a solution to its mirror image (used to deduplicate discovered branches).
    """

    f: Callable[[np.ndarray, np.ndarray], np.ndarray]
    n: int
    npar: int
    jac_x: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    jac_p: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    state_names: Sequence[str] = ()
    par_names: Sequence[str] = ()
    symmetry: tuple[Callable, Callable] | None = None
    state_bounds: tuple[np.ndarray, np.ndarray] | None = None   # valid region (e.g. table range)
    meta: dict = field(default_factory=dict)
    batched: bool = False   # f accepts complex batches x (k, n), par (k, npar) -> (k, n): fused Jacobians
    # display(name, value) -> (value, unit): a state or parameter value as people read it (e.g. radians
    # -> degrees); None: values are shown as they are, without units
    display: Callable[[str, float], tuple[float, str]] | None = None

    def __post_init__(self) -> None:
        if not self.state_names:
            self.state_names = tuple(f"x{i}" for i in range(self.n))
        if not self.par_names:
            self.par_names = tuple(f"p{i}" for i in range(self.npar))
        if len(self.state_names) != self.n:
            raise ValueError(f"state_names has {len(self.state_names)} names for n = {self.n}")
        if len(self.par_names) != self.npar:
            raise ValueError(f"par_names has {len(self.par_names)} names for npar = {self.npar}")

    def shown(self, name: str, value: float) -> str:
        """`name = value unit` in the system's display units (see `display`), else `name = value`."""
        return f"{name} = {self.shown_value(name, value)}"

    def shown_value(self, name: str, value: float) -> str:
        """`value unit` in the system's display units (see `display`), else the plain number."""
        if self.display is None:
            return f"{float(value):.6g}"
        v, unit = self.display(name, float(value))
        return f"{v:.6g} {unit}".rstrip()

    def rhs(self, x: np.ndarray, par: np.ndarray) -> np.ndarray:
        return np.asarray(self.f(x, par))

    def dfdx(self, x: np.ndarray, par: np.ndarray) -> np.ndarray:
        if self.jac_x is not None:
            return np.asarray(self.jac_x(x, par), dtype=float)
        par = np.asarray(par, dtype=float)
        return complex_step_jacobian(lambda z: self.f(z, par.astype(complex)), x)

    def dfdp(self, x: np.ndarray, par: np.ndarray) -> np.ndarray:
        if self.jac_p is not None:
            return np.asarray(self.jac_p(x, par), dtype=float)
        x = np.asarray(x, dtype=float)
        return complex_step_jacobian(lambda z: self.f(x.astype(complex), z), par)

    def dfdxp(self, x: np.ndarray, par: np.ndarray, cols) -> np.ndarray:
        """[f_x  f_par[:, cols]] (n, n + len(cols)); one batched complex-step call when `batched`."""
        cols = list(cols)
        if not self.batched:
            if not cols:
                return self.dfdx(x, par)
            return np.hstack([self.dfdx(x, par), self.dfdp(x, par)[:, cols]])
        x = np.asarray(x, dtype=float)
        par = np.asarray(par, dtype=float)
        m = self.n + len(cols)
        X = np.tile(x.astype(complex), (m, 1))
        P = np.tile(par.astype(complex), (m, 1))
        X[np.arange(self.n), np.arange(self.n)] += 1j * _H
        P[self.n + np.arange(len(cols)), cols] += 1j * _H
        return (np.imag(np.asarray(self.f(X, P))) / _H).T

    def par_index(self, name_or_index) -> int:
        if isinstance(name_or_index, (int, np.integer)):
            return int(name_or_index)
        try:
            return list(self.par_names).index(name_or_index)
        except ValueError:
            raise KeyError(f"unknown parameter {name_or_index!r}; have {list(self.par_names)}") from None
