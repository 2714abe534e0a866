"""`ODESystem`: the generic x' = f(x, par) every engine works on, with exact (complex-step) Jacobians by default."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

_H = 1e-30  # complex-step size: derivatives exact to rounding, no subtractive cancellation

# The check of the exact Jacobians against central differences (`ODESystem.check_jacobians`): an entry
# fails when it differs from the central, forward and backward differences all by more than
# JAC_RTOL * (|difference| + |entry|) + JAC_ATOL * (the largest entry of the Jacobian); agreeing with one of them is enough (a table's kink has two one-sided slopes).
JAC_RTOL = 1e-4
JAC_ATOL = 1e-6

_CAUSES = ("the right-hand side loses the imaginary part of a complex argument: math.* functions (math.exp, "
           "math.sin, math.sqrt, ...; use numpy's np.exp, np.sin, np.sqrt), abs() (use a smooth expression "
           "or give jac_x/jac_p), real-valued casts (float(), int(), np.real, .astype(float), assignment "
           "into a float array)")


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

    def check_jacobians(self, x, par, cols=None) -> None:
        """Compare f_x and f_par (columns `cols`, default all) at (x, par) with central finite differences.

        Raises ValueError naming the entries that disagree and the likely cause (for the complex step:
        math.* functions, abs(), real-valued casts; for a given jac_x/jac_p: the function itself), or
        when f cannot be evaluated on complex input. A table's kink (one-sided slopes) is not a mismatch.
        """
        x = np.asarray(x, dtype=float)
        par = np.asarray(par, dtype=float)
        cols = list(range(self.npar)) if cols is None else [int(c) for c in cols]
        own = {"state": self.jac_x is not None, "parameter": self.jac_p is not None}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                Jx = self.dfdx(x, par)
                Jp = self.dfdp(x, par)[:, cols] if cols else np.zeros((self.n, 0))
            except TypeError as exc:
                raise ValueError(f"the Jacobian of the system cannot be computed by the complex step "
                                 f"(f(x, par) with complex x raised TypeError: {exc}); write f with numpy "
                                 f"functions that accept complex numbers (np.exp, not math.exp), or give "
                                 f"jac_x and jac_p") from None
        lost = any(issubclass(w.category, np.exceptions.ComplexWarning if hasattr(np, "exceptions")
                              else np.ComplexWarning) for w in caught)
        f0 = np.asarray(self.rhs(x, par), dtype=float)
        checked = []                  # (kind, name, exact column, (central, forward, backward))
        for kind, J, names in (("state", Jx, self.state_names), ("parameter", Jp, [self.par_names[c] for c in cols])):
            for j in range(J.shape[1]):
                xx, pp = x.copy(), par.copy()
                z = xx if kind == "state" else pp
                k = j if kind == "state" else cols[j]
                h = 6e-6 * (1.0 + abs(z[k]))
                try:
                    z[k] += h
                    fp = np.asarray(self.rhs(xx, pp), dtype=float)
                    z[k] -= 2 * h
                    fm = np.asarray(self.rhs(xx, pp), dtype=float)
                except (ValueError, ArithmeticError):
                    continue                   # outside the region where f can be evaluated: not checked
                diffs = ((fp - fm) / (2 * h), (fp - f0) / h, (f0 - fm) / h)
                if all(np.all(np.isfinite(d)) for d in diffs):
                    checked.append((kind, names[j], J[:, j], diffs))
        scale = max([float(np.max(np.abs(d[0]))) for *_, d in checked] + [float(np.max(np.abs(Jx), initial=0.0)),
                                                                          1e-300])
        bad = []
        for kind, name, col, diffs in checked:
            ok = np.zeros(col.size, dtype=bool)
            for d in diffs:
                ok |= np.abs(col - d) <= JAC_RTOL * (np.abs(d) + np.abs(col)) + JAC_ATOL * scale
            bad += [(kind, int(i), name, float(col[i]), float(diffs[0][i])) for i in np.nonzero(~ok)[0]]
        if not bad:
            return                             # (a ComplexWarning without effect on the derivatives here)
        shown = "; ".join(f"d f[{self.state_names[i]}] / d {nm}: {v:.6g} (central difference {d:.6g})"
                          for _, i, nm, v, d in bad[:4])
        more = f" and {len(bad) - 4} more" if len(bad) > 4 else ""
        kinds = {k for k, *_ in bad}
        if all(own[k] for k in kinds):
            cause = ("the given " + " and ".join(("jac_x" if k == "state" else "jac_p") for k in sorted(kinds))
                     + " does not match f")
        else:
            cause = "likely cause: " + _CAUSES
            if lost:
                cause += " (NumPy warned: ComplexWarning, casting complex values to real discards the imaginary part)"
        raise ValueError(f"the exact Jacobian of the system disagrees with finite differences at the start "
                         f"point: {shown}{more}; {cause}")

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
