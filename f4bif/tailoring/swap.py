"""The state–control swap of bifurcation tailoring (paper §5 step 4): a state becomes the free parameter, a control an unknown."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from f4bif.continuation.system import ODESystem


def _index(names, key, what: str) -> int:
    """Position of `key` (name or integer index) in `names`, with an error naming the offending value."""
    names = list(names)
    if isinstance(key, (int, np.integer)):
        if not 0 <= int(key) < len(names):
            raise ValueError(f"{what} index {key} is out of range 0..{len(names) - 1}")
        return int(key)
    try:
        return names.index(key)
    except ValueError:
        raise ValueError(f"unknown {what} {key!r}; have {names}") from None


@dataclass
class Swap:
    """A swapped system y' = h(y, q) and the maps between (x, par) and (y, q).

    y is the original state x with x_i replaced by the control par_k; q is the new parameter vector
    (x_i, then the original parameters without par_k, in their order). Original parameters named in
    `prescribed` are functions of the original state x (complex-safe callables) and ignore their entry of q.
    """

    original: ODESystem
    state_index: int
    control_index: int
    prescribed: dict[int, Callable[[np.ndarray], object]]
    system: ODESystem

    @property
    def state_name(self) -> str:
        return self.original.state_names[self.state_index]

    @property
    def control_name(self) -> str:
        return self.original.par_names[self.control_index]

    def _other(self) -> list[int]:
        return [j for j in range(self.original.npar) if j != self.control_index]

    def to_original(self, y, q) -> tuple[np.ndarray, np.ndarray]:
        """(y, q) of the swapped system -> (x, par) of the original one (complex-safe)."""
        y = np.asarray(y)
        q = np.asarray(q)
        i, k = self.state_index, self.control_index
        dtype = np.result_type(y, q, float)
        x = np.array(y, dtype=dtype, copy=True)
        x[i] = q[0]
        par = np.empty(self.original.npar, dtype=dtype)
        par[k] = y[i]
        par[self._other()] = q[1:]
        for j, fun in self.prescribed.items():
            par[j] = fun(x)
        return x, par

    def from_original(self, x, par) -> tuple[np.ndarray, np.ndarray]:
        """(x, par) of the original system -> (y, q) of the swapped one."""
        x = np.asarray(x)
        par = np.asarray(par)
        i, k = self.state_index, self.control_index
        dtype = np.result_type(x, par, float)
        y = np.array(x, dtype=dtype, copy=True)
        y[i] = par[k]
        q = np.concatenate([[x[i]], par[self._other()]]).astype(dtype)
        return y, q


def swap(system: ODESystem, state, control,
         prescribed: Mapping[object, Callable[[np.ndarray], object]] | None = None) -> Swap:
    """Swap state `state` (becomes the free parameter) with control `control` (becomes an unknown).

    The original free parameter is either held fixed (it stays in q, and continuation in q[0] keeps it at
    its value) or prescribed as a function of the original states via `prescribed` {name: fun(x)}.
    The swapped f is complex-safe when the original one is, so its Jacobians are exact by complex step;
    where the original system supplies analytic Jacobians they are composed by the chain rule instead.
    """
    i = _index(system.state_names, state, "state")
    k = _index(system.par_names, control, "control")
    pres: dict[int, Callable] = {}
    for key, fun in (prescribed or {}).items():
        j = _index(system.par_names, key, "prescribed parameter")
        if j == k:
            raise ValueError(f"prescribed parameter {key!r} is the control being swapped")
        if not callable(fun):
            raise ValueError(f"prescribed parameter {key!r}: expected a callable of the state, got {fun!r}")
        pres[j] = fun
    state_names = list(system.state_names)
    state_names[i] = system.par_names[k]
    other = [j for j in range(system.npar) if j != k]
    par_names = [system.state_names[i]] + [system.par_names[j] for j in other]
    holder: dict[str, Swap] = {}

    def f(y, q):
        x, par = holder["s"].to_original(y, q)
        return system.f(x, par)

    analytic = system.jac_x is not None and system.jac_p is not None and not pres

    def jac_x(y, q):
        # d h / d y: column i is d f / d par_k, the others are those of f_x
        x, par = holder["s"].to_original(y, q)
        J = np.array(system.dfdx(x, par), dtype=float)
        J[:, i] = system.dfdp(x, par)[:, k]
        return J

    def jac_p(y, q):
        x, par = holder["s"].to_original(y, q)
        fx = system.dfdx(x, par)
        fp = system.dfdp(x, par)
        return np.column_stack([fx[:, i]] + [fp[:, j] for j in other])

    new = ODESystem(f, system.n, system.npar, jac_x=jac_x if analytic else None,
                    jac_p=jac_p if analytic else None, state_names=tuple(state_names),
                    par_names=tuple(par_names), state_bounds=None,
                    meta={**system.meta, "swap": {"state": system.state_names[i],
                                                  "control": system.par_names[k]}})
    s = Swap(system, i, k, pres, new)
    holder["s"] = s
    return s
