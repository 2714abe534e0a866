"""Fold (LP) curves in two parameters: f = 0, g = 0 with g = 0 iff det f_x = 0 (bordered or plain determinant).

g comes from the bordered system [[A, b], [c^T, 0]] [v; g] = [0; 1] with A = f_x (MatCont's choice):
g vanishes exactly where A is singular, v is then its null vector, and g_z = -w^T (A_z v) with w from
the transposed bordered system. The borders b, c are refreshed at each accepted point.
With `test='det'` g is det f_x itself (scaled by its start magnitude), as the paper describes, with
g_z = tr(adj(f_x) d f_x/dz) from the singular value decomposition (adj exact also where f_x is singular).
Codim-2 test functions along the curve: cusp (CP, w^T f_xx[v, v] = 0), Bogdanov-Takens
(BT, w^T v = 0: the zero eigenvalue becomes double) and zero-Hopf (ZH, a pair +-i omega appears).
"""

from __future__ import annotations

import math

import numpy as np

from ..system import ODESystem
from . import compiled
from .common import TwoPar, dir_jacobians, sum_pairs_product


class FoldProblem(TwoPar):
    """Unknowns y = (x, p_a, p_b) in R^(n+2); G(y) = (f, g) in R^(n+1)."""

    kind = "LP curve"

    def __init__(self, system: ODESystem, x0, par0, free: tuple, test: str = "bordered"):
        super().__init__(system, par0, free, n_extra=0)
        if test not in ("bordered", "det"):
            raise ValueError(f"fold test {test!r}: use 'bordered' or 'det'")
        self.test = test
        x0 = np.asarray(x0, dtype=float)
        A = system.dfdx(x0, self.par0)
        U, sv, Vt = np.linalg.svd(A)
        self.det_scale = float(np.prod(sv[:-1])) if sv.size > 1 else 1.0
        self.b = U[:, -1].copy()      # left singular vector of the smallest singular value
        self.c = Vt[-1].copy()        # right singular vector
        self.y0 = self.pack(x0, [], self.par0[self.ia], self.par0[self.ib])
        # a compiled system: G, G_y, the corrector step and the null vectors as compiled calls
        self.kernels = compiled.kernels(system) if test == "bordered" else None
        self._fast = compiled.functions(self, self.kernels) if self.kernels is not None else None
        self._last = (None, None)

    # ------------------------------------------------------------------ bordered solves
    def _bordered(self, A: np.ndarray):
        n = self.n
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = self.b
        M[n, :n] = self.c
        rhs = np.zeros(n + 1)
        rhs[n] = 1.0
        vg = np.linalg.solve(M, rhs)
        wg = np.linalg.solve(M.T, rhs)
        return vg[:n], wg[:n], float(vg[n])

    def G(self, y) -> np.ndarray:
        if self._fast is not None:
            return self._fast[0](y)
        x, par = self.x(y), self.par(y)
        f = np.asarray(self.system.f(x, par), dtype=float)
        A = self.system.dfdx(x, par)
        g = np.linalg.det(A) / self.det_scale if self.test == "det" else self._bordered(A)[2]
        return np.append(f, g)

    def jac(self, y) -> np.ndarray:
        if self._fast is not None:
            return self._fast[1](y)
        x, par = self.x(y), self.par(y)
        A = self.system.dfdx(x, par)
        fp = self.fp2(self.system.dfdp(x, par))
        if self.test == "det":
            grow = self._det_gradient(x, par, A)
        else:
            v, w, _ = self._bordered(A)
            Dx, Dp = dir_jacobians(self.system, x, par, v)
            grow = -np.concatenate([w @ Dx, w @ self.fp2(Dp)])
        return np.vstack([np.hstack([A, fp]), grow[None, :]])

    def _det_gradient(self, x, par, A) -> np.ndarray:
        """d det(A) / d(x, p_a, p_b) / det_scale = tr(adj(A) dA/dz) / det_scale."""
        U, sv, Vt = np.linalg.svd(A)
        n = sv.size
        cof = np.array([np.prod(np.delete(sv, i)) for i in range(n)])
        adj = np.linalg.det(U) * np.linalg.det(Vt) * (Vt.T * cof) @ U.T
        out = np.empty(n + 2)
        # dA/dx_k v summed: tr(adj dA/dx_k) = sum_ij adj_ji (dA/dx_k)_ij; dA/dx_k = d/de f_x(x + e e_k)
        for k in range(n):
            e = np.zeros(n)
            e[k] = 1.0
            Dx, _ = dir_jacobians(self.system, x, par, e)
            out[k] = np.sum(adj.T * Dx)
        for m, ip in enumerate((self.ia, self.ib)):
            h = 1e-5 * (1.0 + abs(par[ip]))
            pp, pm = par.copy(), par.copy()
            pp[ip] += h
            pm[ip] -= h
            D = (self.system.dfdx(x, pp) - self.system.dfdx(x, pm)) / (2 * h)
            out[n + m] = np.sum(adj.T * D)
        return out / self.det_scale

    def refresh(self, y) -> None:
        """New borders at an accepted point: b, c along the current left and right null vectors."""
        v, w, _ = self._vectors(y)
        if np.all(np.isfinite(v)) and np.all(np.isfinite(w)):
            self.c = v / math.sqrt(v @ v)          # np.linalg.norm's arithmetic
            self.b = w / math.sqrt(w @ w)

    # ------------------------------------------------------------------ codim-2 tests
    def _vectors(self, y):
        """(v, w, d(f_x v)/dx for the unit v or None) of the bordered systems at y with the current borders;
        the compiled call's result is kept for the next call at the same y and borders."""
        if self.kernels is None:
            return *self._bordered(self.system.dfdx(self.x(y), self.par(y)))[:2], None
        y = np.ascontiguousarray(y, dtype=float)
        key = (y.tobytes(), self.b.tobytes(), self.c.tobytes())
        if self._last[0] == key:
            return self._last[1]
        v, w, D = np.empty(self.n), np.empty(self.n), np.empty((self.n, self.n))
        self.kernels["fold_vectors"](y, compiled.context(self, 1.0, 1.0), v, w, D)
        self._last = (key, (v, w, D))
        return v, w, D

    def null_vectors(self, y):
        """Unit right and left null vectors v, w of f_x at a fold point (signs continuous along the curve)."""
        v, w, _ = self._vectors(y)
        return v / math.sqrt(v @ v), w / math.sqrt(w @ w)          # np.linalg.norm's arithmetic

    def cusp_test(self, y) -> float:
        """Quadratic normal-form coefficient w^T f_xx[v, v] (zero at a cusp)."""
        v, w = self.null_vectors(y)
        Dx = self._vectors(y)[2]
        if Dx is None:
            Dx, _ = dir_jacobians(self.system, self.x(y), self.par(y), v)
        return float(w @ (Dx @ v))

    def bt_test(self, y) -> float:
        """w^T v (zero when the zero eigenvalue is double, a Bogdanov-Takens point)."""
        v, w = self.null_vectors(y)
        return float(w @ v)

    def zh_test(self, y) -> float:
        """Product of sums of pairs of the eigenvalues other than the zero one (zero at zero-Hopf)."""
        if self.n < 3:
            return 1.0
        ev = (compiled.eigenvalues(self, y) if self.kernels is not None
              else np.linalg.eigvals(self.system.dfdx(self.x(y), self.par(y))))
        k = int(np.argmin(np.abs(ev)))
        return sum_pairs_product(np.delete(ev, k))

    def tests(self) -> dict:
        return {"CP": self.cusp_test, "BT": self.bt_test, "ZH": self.zh_test}

    def point_data(self, y) -> dict:
        v, w = self.null_vectors(y)
        return {"null_vector": v, "left_null_vector": w}
