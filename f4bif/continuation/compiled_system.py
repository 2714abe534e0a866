"""Compiled user systems: an `ODESystem` whose f, f_x and f_par are numba-compiled calls.

Two ways in (see docs/api.md):

- `compiled_system(f, n, npar, ...)`: f(x, par, out) writes x' into `out`, written as scalar code
  (numba-compilable: loops, `math`/numpy scalar functions). It is compiled for float64 and complex128;
  the Jacobians are the complex step inside the compiled code (exact to rounding). `math.exp` and the
  like do not take complex numbers, so a `math` used by f is replaced by numpy's functions of the same
  name (`math.atan2` -> `np.arctan2`, `math.pow` -> `np.power`). The second derivatives of the
  two-parameter curves are exact: from a given Jacobian `jac` by its complex step, or from SymPy
  expressions f is traced into (central differences of the exact Jacobian where f cannot be traced;
  `CompiledSystem.second_derivatives` says which).
- `system_from_expressions(exprs, states, params)`: strings or SymPy expressions of the states and
  parameters (SymPy, the optional extra `sympy`); f, the exact symbolic Jacobians and the exact second
  derivatives along a direction (`dir_jacobians`, used by the two-parameter curves) are generated as
  Python source and compiled.

Either returns a `CompiledSystem`, an `ODESystem` that every engine takes as it is; it also offers
single compiled calls of G(y) and G_y for an equilibrium branch (`point_functions`) and f with its
Jacobians over a batch of states (`f_jac_batch`, used by the collocation of periodic orbits).
"""

from __future__ import annotations

import functools
import inspect
import math
import types as _pytypes
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from . import curve
from .lyapunov import H_B
from .system import ODESystem

H = 1e-30    # complex step

# `math` names whose numpy function differs in name (the others are found by the same name in numpy)
_MATH_RENAMED = {"atan2": "arctan2", "pow": "power", "asin": "arcsin", "acos": "arccos", "atan": "arctan",
                 "asinh": "arcsinh", "acosh": "arccosh", "atanh": "arctanh"}
_MATH_NAMES = ("exp", "expm1", "log", "log1p", "log10", "log2", "sqrt", "sin", "cos", "tan", "sinh", "cosh",
               "tanh", "hypot", "pi", "e", "inf", "nan", "tau")


def _complex_math():
    """A module standing in for `math` in a user's f: numpy's functions, which take complex numbers."""
    mod = _pytypes.ModuleType("f4bif_complex_math")
    for name in _MATH_NAMES:
        if hasattr(np, name):
            setattr(mod, name, getattr(np, name))
    mod.tau = 2 * np.pi
    for name, npname in _MATH_RENAMED.items():
        setattr(mod, name, getattr(np, npname))
    return mod


def _complex_safe(fun: Callable) -> Callable:
    """`fun` (a Python function or a numba dispatcher) as a Python function whose `math` is numpy's."""
    py = getattr(fun, "py_func", fun)
    if not isinstance(py, _pytypes.FunctionType):
        raise TypeError(f"f must be a Python function or a numba-compiled one, got {type(fun).__name__}")
    g = py.__globals__
    uses = [k for k, v in g.items() if v is math and k in py.__code__.co_names]
    if not uses:
        return py
    glb = dict(g)
    cm = _complex_math()
    for k in uses:
        glb[k] = cm
    return _pytypes.FunctionType(py.__code__, glb, py.__name__, py.__defaults__, py.__closure__)


def _complex_step_jac(fu, n: int, npar: int):
    """ju(x, par, Jx, Jp): f_x and f_par of the compiled fu(x, par, out) by the complex step."""
    from numba import njit  # deferred: numba

    @njit
    def ju(x, p, Jx, Jp):
        xc = np.empty(n, np.complex128)
        pc = np.empty(npar, np.complex128)
        fc = np.empty(n, np.complex128)
        for k in range(n):
            xc[k] = x[k]
        for k in range(npar):
            pc[k] = p[k]
        for j in range(n):
            xc[j] = x[j] + 1j * H
            fu(xc, pc, fc)
            xc[j] = x[j]
            for i in range(n):
                Jx[i, j] = fc[i].imag / H
        for j in range(npar):
            pc[j] = p[j] + 1j * H
            fu(xc, pc, fc)
            pc[j] = p[j]
            for i in range(n):
                Jp[i, j] = fc[i].imag / H
    return ju


def _kernels(fu, ju, n: int, npar: int):
    """The compiled calls of a `CompiledSystem` built on fu(x, par, out) and ju(x, par, Jx, Jp)."""
    from numba import njit  # deferred: numba

    @njit
    def f_batch(X, p, out):
        for m in range(X.shape[0]):
            fu(X[m], p, out[m])

    @njit
    def f_batch_p(X, P, out):
        for m in range(X.shape[0]):
            fu(X[m], P[m], out[m])

    @njit
    def jac_full(x, p, Jx, Jp):
        ju(x, p, Jx, Jp)

    @njit
    def jac_xp(x, p, cols, J):
        Jx = np.empty((n, n))
        Jp = np.empty((n, npar))
        ju(x, p, Jx, Jp)
        for i in range(n):
            for j in range(n):
                J[i, j] = Jx[i, j]
            for k in range(cols.shape[0]):
                J[i, n + k] = Jp[i, cols[k]]

    @njit
    def f_jac_batch(X, p, free, F, A, B):
        Jp = np.empty((n, npar))
        for m in range(X.shape[0]):
            fu(X[m], p, F[m])
            ju(X[m], p, A[m], Jp)
            for i in range(n):
                B[m, i] = Jp[i, free]

    @njit
    def jac_x_batch(X, p, A):
        Jp = np.empty((n, npar))
        for m in range(X.shape[0]):
            ju(X[m], p, A[m], Jp)

    @njit
    def point_G(y, base, ifree, out):
        p = base.copy()
        p[ifree] = y[n]
        fu(y[:n], p, out)

    @njit
    def point_jac(y, base, ifree, J):
        p = base.copy()
        p[ifree] = y[n]
        Jx = np.empty((n, n))
        Jp = np.empty((n, npar))
        ju(y[:n], p, Jx, Jp)
        for i in range(n):
            for j in range(n):
                J[i, j] = Jx[i, j]
            J[i, n] = Jp[i, ifree]

    codes = (curve.STEP_ACCEPTED, curve.STEP_NO_CONVERGENCE, curve.STEP_SINGULAR, curve.STEP_NONFINITE_TANGENT,
             curve.STEP_TURNED, curve.STEP_JUMPED)
    step, run = _corrector(fu, ju, n, npar, codes)
    return dict(step=step, run=run, f=fu, f_batch=f_batch, f_batch_p=f_batch_p, jac_full=jac_full, jac_xp=jac_xp,
                f_jac_batch=f_jac_batch, jac_x_batch=jac_x_batch, point_G=point_G, point_jac=point_jac)


def _corrector(fu, ju, n: int, npar: int, codes: tuple):
    """step(...) and run(...) of `curve.CompiledStep` for y = (x, par[ifree] / c), compiled on fu and ju:
    `newton_kernels` on G(y) = f(x, par) and G_y = [f_x, c f_par[:, ifree]], the context (c, base, ifree)."""
    from numba import njit  # deferred: numba

    @njit
    def G_into(y, ctx, out):
        c, base, ifree = ctx
        p = base.copy()
        p[ifree] = y[n] * c
        fu(y[:n], p, out)

    @njit
    def J_into(y, ctx, J):
        c, base, ifree = ctx
        p = base.copy()
        p[ifree] = y[n] * c
        Jx = np.empty((n, n))
        Jp = np.empty((n, npar))
        ju(y[:n], p, Jx, Jp)
        for i in range(n):
            for j in range(n):
                J[i, j] = Jx[i, j]
            J[i, n] = Jp[i, ifree] * c if c != 1.0 else Jp[i, ifree]

    return newton_kernels(G_into, J_into, n, codes)


@functools.cache
def linalg_kernels():
    """(lu, lu_solve, maxabs): compiled Gaussian elimination with partial pivoting in place, its solve, and
    the max-norm of a vector (NaN when an entry is NaN)."""
    from numba import njit  # deferred: numba

    @njit
    def lu(A, piv):
        """A = P L U in place (partial pivoting); False when a pivot is exactly zero."""
        m = A.shape[0]
        for k in range(m):
            q, big = k, abs(A[k, k])
            for i in range(k + 1, m):
                if abs(A[i, k]) > big:
                    q, big = i, abs(A[i, k])
            piv[k] = q
            if big == 0.0:
                return False
            if q != k:
                for j in range(m):
                    A[k, j], A[q, j] = A[q, j], A[k, j]
            inv = 1.0 / A[k, k]
            for i in range(k + 1, m):
                A[i, k] *= inv
                a = A[i, k]
                if a != 0.0:
                    for j in range(k + 1, m):
                        A[i, j] -= a * A[k, j]
        return True

    @njit
    def lu_solve(A, piv, b):
        m = A.shape[0]
        for k in range(m):
            q = piv[k]
            if q != k:
                b[k], b[q] = b[q], b[k]
        for i in range(m):
            s = b[i]
            for j in range(i):
                s -= A[i, j] * b[j]
            b[i] = s
        for i in range(m - 1, -1, -1):
            s = b[i]
            for j in range(i + 1, m):
                s -= A[i, j] * b[j]
            b[i] = s / A[i, i]

    @njit
    def maxabs(v):
        s = 0.0
        for k in range(v.shape[0]):
            a = abs(v[k])
            if a != a:
                return a
            if a > s:
                s = a
        return s

    return lu, lu_solve, maxabs


def newton_kernels(G_into, J_into, m: int, codes: tuple):
    """step(...) and run(...) of `curve.CompiledStep` for any curve G(y) = 0, G: R^(m+1) -> R^m, given as
    compiled G_into(y, ctx, out) and J_into(y, ctx, J) (J: G_y, (m, m+1)); `ctx` is whatever the two take
    (a tuple of the curve's fixed data), handed through by step(..., ctx, ...) and run(..., ctx, ...).

    The arithmetic of `curve.correct` and `CurveTracer.correct` (bordered Newton with chord iterations on
    the previous G_y, the tangent from [G_y; t_prev] t = e, the turn and jump tests), with the linear
    systems solved by Gaussian elimination with partial pivoting in compiled code (equal to LAPACK's to
    rounding, so curves agree with the Python corrector to about 1e-15 relative, not to the bit)."""
    from numba import njit  # deferred: numba
    ACC, NOCONV, SING, NONFIN, TURN, JUMP = codes
    lu, lu_solve, maxabs = linalg_kernels()

    @njit
    def step(yprev, tprev, Jprev, ds, tol, max_iter, chord, chord_rate, cos_max, ctx, y_out, t_out, J_out):
        m1 = m + 1
        r = np.empty(m)
        ypred = np.empty(m1)
        for k in range(m1):
            ypred[k] = yprev[k] + ds * tprev[k]
        y = ypred.copy()
        A = np.empty((m1, m1))
        for k in range(m1):
            A[m, k] = tprev[k]
        LU = np.empty((m1, m1))
        F = np.empty((m1, m1))
        piv = np.empty(m1, np.int64)
        lpiv = np.empty(m1, np.int64)
        have_lu = False
        if chord:
            for i in range(m):
                for k in range(m1):
                    A[i, k] = Jprev[i, k]
            LU[:, :] = A
            have_lu = lu(LU, lpiv)
        rhs = np.empty(m1)
        dy = np.empty(m1)
        step_ = np.inf
        res = np.inf
        n_newton = 0
        it = 0
        converged = False
        while True:
            G_into(y, ctx, r)
            res = maxabs(r) if m else 0.0
            if not math.isfinite(res):
                return NOCONV, it, res
            if res <= tol and (it == 0 or step_ <= tol * (1.0 + maxabs(y))):
                converged = True
                break
            if n_newton >= max_iter or it >= 3 * max_iter:
                break
            for k in range(m):
                rhs[k] = r[k]
            s = 0.0
            for k in range(m1):
                s += tprev[k] * (y[k] - ypred[k])
            rhs[m] = s
            use_dy = False
            size = 0.0
            if have_lu:
                for k in range(m1):
                    dy[k] = rhs[k]
                lu_solve(LU, lpiv, dy)
                size = maxabs(dy)
                use_dy = True
                if not math.isfinite(size) or (step_ < np.inf and size > chord_rate * step_):
                    have_lu = False
                    use_dy = not (not math.isfinite(size) or size > step_)
            if not use_dy:
                J_into(y, ctx, A)
                F[:, :] = A
                if not lu(F, piv):
                    return NOCONV, it, res
                for k in range(m1):
                    dy[k] = rhs[k]
                lu_solve(F, piv, dy)
                n_newton += 1
                size = maxabs(dy)
            if not math.isfinite(size):
                return NOCONV, it, res
            for k in range(m1):
                y[k] = y[k] - dy[k]
            step_ = size
            it += 1
        if not converged:
            return NOCONV, it, res
        J_into(y, ctx, J_out)
        for i in range(m):
            for k in range(m1):
                F[i, k] = J_out[i, k]
        for k in range(m1):
            F[m, k] = tprev[k]
            t_out[k] = 0.0
        t_out[m] = 1.0
        if not lu(F, piv):
            return SING, it, res
        lu_solve(F, piv, t_out)
        for k in range(m1):
            if not math.isfinite(t_out[k]):
                return NONFIN, it, res
        nt = 0.0
        for k in range(m1):
            nt += t_out[k] * t_out[k]
        nt = math.sqrt(nt)
        cs = 0.0
        for k in range(m1):
            t_out[k] = t_out[k] / nt
            y_out[k] = y[k]
            cs += t_out[k] * tprev[k]
        if cs < cos_max:
            return TURN, it, res
        d2 = 0.0
        for k in range(m1):
            d = y[k] - yprev[k] - ds * tprev[k]
            d2 += d * d
        if math.sqrt(d2) > ds:
            return JUMP, it, res
        return ACC, it, res

    @njit
    def closes(y0, t0, ya, yb, ds):
        m1 = y0.shape[0]
        sa = 0.0
        sb = 0.0
        for k in range(m1):
            sa += (ya[k] - y0[k]) * t0[k]
            sb += (yb[k] - y0[k]) * t0[k]
        if not (sa < 0 <= sb):
            return False
        dd = 0.0
        ad = 0.0
        for k in range(m1):
            d = yb[k] - ya[k]
            dd += d * d
            ad += (y0[k] - ya[k]) * d
        lam = min(max(ad / max(dd, 1e-300), 0.0), 1.0)
        s = 0.0
        for k in range(m1):
            b = ya[k] + lam * (yb[k] - ya[k]) - y0[k]
            s += b * b
        return math.sqrt(s) < 0.1 * abs(ds) + 1e-9

    @njit
    def run(y0, t0, J0, ds, ds_max, grow, easy_iter, k_max, tol, max_iter, chord, chord_rate, cos_max, ctx,
            box_lo, box_hi, pi, p_lo, p_hi, y_start, t_start, n_before, Y, T, JJ, NIT):
        m1 = y0.shape[0]
        k = 0
        yp, tp, Jq = y0, t0, J0
        while k < k_max:
            for i in range(m1):
                v = yp[i] + ds * tp[i]
                if v < box_lo[i] or v > box_hi[i]:
                    return k
            code, it, res = step(yp, tp, Jq, ds, tol, max_iter, chord, chord_rate, cos_max, ctx, Y[k], T[k], JJ[k])
            if code != ACC:
                return k
            v = Y[k, pi]
            if v > p_hi or v < p_lo:
                return k
            if n_before + k + 1 > 3 and closes(y_start, t_start, yp, Y[k], ds):
                return k
            NIT[k] = it
            if it <= easy_iter:
                ds = min(ds * grow, ds_max)
            yp, tp, Jq = Y[k], T[k], JJ[k]
            k += 1
        return k

    return step, run






@dataclass
class CompiledSystem(ODESystem):
    """An `ODESystem` evaluated by compiled kernels (`compiled_system`, `system_from_expressions`).

    `f(x, par)` takes one state (n,) or a batch (M, n) (par (npar,) or (M, npar)), real or complex;
    `dfdx`, `dfdp`, `dfdxp` are single compiled calls with exact derivatives."""

    kernels: dict = field(default_factory=dict, repr=False)
    dir_kernel: Callable | None = field(default=None, repr=False)    # exact d(f_x v)/d(x, par), if known
    dir2_kernel: Callable | None = field(default=None, repr=False)   # d^2(f_x)/dx^2 [v, w], if known
    # builds (dir_kernel, dir2_kernel, kind, note) on first need (the SymPy trace of a user's f)
    second_builder: Callable | None = field(default=None, repr=False)
    second_kind: str = "central differences"
    second_note: str = "d(f_x v)/d(x, par) by central differences of the exact Jacobian"
    # a given jac not yet checked against the complex step of f (at no sample point were both finite):
    # jac_pending([(x, par)]) checks it at the first start point (`check_jacobians`)
    jac_pending: Callable | None = field(default=None, repr=False)
    # the whole corrector step of an equilibrium branch as one compiled call (`curve.CompiledStep`);
    # False: G and jac are compiled calls and the Python corrector does the steps
    compiled_steps: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        self.meta.setdefault("analytic_jacobian", True)
        self.meta.setdefault("compiled", True)

    def check_jacobians(self, x, par, cols=None) -> None:
        """`ODESystem.check_jacobians`; first, for a given jac not yet checked at a sample point, the check of
        jac against the complex step of f at (x, par) (ValueError where they disagree)."""
        if self.jac_pending is not None and self.jac_pending([(x, par)])[0]:
            self.jac_pending = None
        super().check_jacobians(x, par, cols)

    # ---- second derivatives -----------------------------------------------------------------------
    def second_derivative_kernels(self) -> tuple:
        """(dir_kernel, dir2_kernel): the compiled d(f_x v)/d(x, par) and d^2(f_x)/dx^2 [v, w] (None where
        the system has none and the engines take central differences of the exact Jacobian)."""
        if self.second_builder is not None:
            build, self.second_builder = self.second_builder, None
            self.dir_kernel, self.dir2_kernel, self.second_kind, self.second_note = build()
        return self.dir_kernel, self.dir2_kernel

    @property
    def second_derivatives(self) -> str:
        """How the second derivatives d(f_x v)/d(x, par) of the two-parameter curves are computed: 'exact'
        (SymPy's, or the complex step of a given Jacobian) or 'central differences' (of the exact Jacobian);
        `second_derivatives_note` says where they come from or why they are not exact."""
        self.second_derivative_kernels()
        return self.second_kind

    @property
    def second_derivatives_note(self) -> str:
        self.second_derivative_kernels()
        return self.second_note

    # ---- evaluations ------------------------------------------------------------------------------
    def rhs(self, x, par) -> np.ndarray:
        return self._f(x, par)

    def _f(self, x, par) -> np.ndarray:
        x = np.asarray(x)
        par = np.asarray(par)
        dt = np.complex128 if (np.iscomplexobj(x) or np.iscomplexobj(par)) else np.float64
        x = np.ascontiguousarray(x, dtype=dt)
        par = np.ascontiguousarray(par, dtype=dt)
        k = self.kernels
        if x.ndim == 1 and par.ndim == 1:
            out = np.empty(self.n, dt)
            k["f"](x, par, out)
            return out
        if x.ndim == 2:
            out = np.empty(x.shape, dt)
            if par.ndim == 1:
                k["f_batch"](x, par, out)
            else:
                k["f_batch_p"](x, np.ascontiguousarray(np.broadcast_to(par, (x.shape[0], self.npar))), out)
            return out
        X = x.reshape(-1, self.n)
        P = np.ascontiguousarray(np.broadcast_to(par, x.shape[:-1] + (self.npar,)).reshape(-1, self.npar))
        out = np.empty(X.shape, dt)
        k["f_batch_p"](X, P, out)
        return out.reshape(x.shape)

    def _jac(self, x, par):
        Jx = np.empty((self.n, self.n))
        Jp = np.empty((self.n, self.npar))
        self.kernels["jac_full"](np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(par, dtype=float), Jx, Jp)
        return Jx, Jp

    def dfdx(self, x, par) -> np.ndarray:
        return self._jac(x, par)[0]

    def dfdp(self, x, par) -> np.ndarray:
        return self._jac(x, par)[1]

    def dfdxp(self, x, par, cols) -> np.ndarray:
        cols = np.asarray(list(cols), dtype=np.int64)
        J = np.empty((self.n, self.n + cols.size))
        self.kernels["jac_xp"](np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(par, dtype=float), cols, J)
        return J

    def _jac_x_any(self, x, par) -> np.ndarray:
        """f_x at one state (n, n) or at each of a batch of states (M, n, n)."""
        x = np.asarray(x, dtype=float)
        if x.ndim == 2 and np.ndim(par) == 1:
            return self.jac_x_batch(x, par)
        if x.ndim == 1:
            return self.dfdx(x, par)
        P = np.broadcast_to(np.asarray(par, dtype=float), x.shape[:-1] + (self.npar,))
        return np.stack([self.dfdx(xi, pi) for xi, pi in zip(x.reshape(-1, self.n), P.reshape(-1, self.npar))]
                        ).reshape(x.shape + (self.n,))

    def _jac_p_any(self, x, par) -> np.ndarray:
        """f_par at one state (n, npar) or at each of a batch of states (M, n, npar)."""
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            return self.dfdp(x, par)
        P = np.broadcast_to(np.asarray(par, dtype=float), x.shape[:-1] + (self.npar,))
        return np.stack([self.dfdp(xi, pi) for xi, pi in zip(x.reshape(-1, self.n), P.reshape(-1, self.npar))]
                        ).reshape(x.shape[:-1] + (self.n, self.npar))

    def f_jac_batch(self, X, par, free: int):
        """f (M, n), f_x (M, n, n) and f_par[:, free] (M, n) at the states X (M, n), in one compiled call."""
        X = np.ascontiguousarray(X, dtype=float)
        M = X.shape[0]
        F, A, B = np.empty((M, self.n)), np.empty((M, self.n, self.n)), np.empty((M, self.n))
        self.kernels["f_jac_batch"](X, np.ascontiguousarray(par, dtype=float), int(free), F, A, B)
        return F, A, B

    def jac_x_batch(self, X, par) -> np.ndarray:
        X = np.ascontiguousarray(X, dtype=float)
        A = np.empty((X.shape[0], self.n, self.n))
        self.kernels["jac_x_batch"](X, np.ascontiguousarray(par, dtype=float), A)
        return A

    def dir_jacobians(self, x, par, v):
        """(d(f_x v)/dx, d(f_x v)/dpar) exactly, where the system knows its second derivatives; else None."""
        if self.second_derivative_kernels()[0] is None:
            return None
        Dx = np.empty((self.n, self.n))
        Dp = np.empty((self.n, self.npar))
        self.dir_kernel(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(par, dtype=float),
                        np.ascontiguousarray(v, dtype=float), Dx, Dp)
        return Dx, Dp

    def dir2_jacobian(self, x, par, v, w):
        """d^2(f_x)/dx^2 [v, w] (n, n) (the matrix of u -> f_xxx[u, v, w]) where the system has it: exact
        for SymPy's (`system_from_expressions`, a traced f), one central difference of the exact
        d(f_x v)/dx for a `compiled_system` with `jac`; else None."""
        if self.second_derivative_kernels()[1] is None:
            return None
        D = np.empty((self.n, self.n))
        self.dir2_kernel(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(par, dtype=float),
                         np.ascontiguousarray(v, dtype=float), np.ascontiguousarray(w, dtype=float), D)
        return D

    def point_functions(self, par0, ifree: int):
        """(G, jac, step) of y = (x, par[ifree]) for an equilibrium branch, each one compiled call
        (`step`: the corrector step, `curve.CompiledStep`, with `step.run`; left out when not
        `compiled_steps`)."""
        base = np.ascontiguousarray(par0, dtype=float).copy()
        n, k = self.n, self.kernels
        G_k, J_k = k["point_G"], k["point_jac"]
        ifree = int(ifree)

        def G(y):
            out = np.empty(n)
            G_k(np.ascontiguousarray(y, dtype=float), base, ifree, out)
            return out

        def jac(y):
            J = np.empty((n, n + 1))
            J_k(np.ascontiguousarray(y, dtype=float), base, ifree, J)
            return J
        if not self.compiled_steps:
            return G, jac
        step_k, run_k = k["step"], k["run"]

        def step(y, t, J, ds, tol, max_iter, chord, cos_max, c):
            y_out, t_out, J_out = np.empty(n + 1), np.empty(n + 1), np.empty((n, n + 1))
            code, it, res = step_k(y, t, J, ds, tol, max_iter, chord, curve.CHORD_RATE, cos_max,
                                   (float(c), base, ifree), y_out, t_out, J_out)
            return code, y_out, t_out, J_out, it, res

        def run(y, t, J, ds, ds_max, grow, easy_iter, k_max, tol, max_iter, chord, cos_max, box, pi, p_lo, p_hi,
                y_start, t_start, n_before, c):
            k_max, Y, T, JJ, NIT, lo, hi = curve.run_arrays(n, k_max, box)
            k = run_k(y, t, J, ds, ds_max, grow, easy_iter, k_max, tol, max_iter, chord, curve.CHORD_RATE, cos_max,
                      (float(c), base, ifree), lo, hi, pi, p_lo, p_hi, y_start, t_start, n_before, Y, T, JJ, NIT)
            return k, Y, T, JJ, NIT
        step.run = run
        return G, jac, step


def _finish(sysm: CompiledSystem) -> CompiledSystem:
    sysm.f = sysm._f
    sysm.jac_x = sysm._jac_x_any
    sysm.jac_p = sysm._jac_p_any
    return sysm


def _names(names, count: int, what: str, default: str) -> tuple:
    if not names:
        return tuple(f"{default}{i}" for i in range(count))
    names = tuple(names)
    if len(names) != count:
        raise ValueError(f"{what} has {len(names)} names for {count}")
    return names


def compiled_system(f: Callable, n: int, npar: int, *, jac: Callable | None = None, trace: bool = True,
                    state_names: Sequence[str] = (), par_names: Sequence[str] = (), **options) -> CompiledSystem:
    """A `CompiledSystem` from f(x, par, out) (x (n,), par (npar,), out (n,) written), a plain Python
    function of scalar code or a numba-compiled one.

    First derivatives: by the complex step of f in compiled code, or, given `jac(x, par, Jx, Jp)` (scalar
    code like f, writing f_x into Jx (n, n) and f_par into Jp (n, npar), both zeroed before each call),
    from jac; jac is checked against the complex step of f once, at sample points (ValueError if they
    disagree and jac disagrees with central differences of f too; where f or jac is finite at none of
    them, at the first start point, `check_jacobians`).
    Second derivatives d(f_x v)/d(x, par) (the Jacobians of the fold and Hopf defining systems): with
    `jac`, the complex step of jac along v (exact to rounding; central differences of jac where its
    complex step is not right at the sample points or numba cannot compile jac for complex numbers);
    else, with `trace` and SymPy installed, exact from SymPy expressions that f is traced into (f called
    on symbols, its `math`/numpy functions replaced by SymPy's; the expressions serve only the second and
    third derivatives, after they agree with f at sample points); where the trace fails (a branch on a
    value, a function SymPy has no stand-in for), central differences of the exact Jacobian.
    `system.second_derivatives` says which ('exact' or 'central differences'),
    `system.second_derivatives_note` how or why (the trace runs on first need).

    `options` are further `ODESystem` fields (symmetry, state_bounds, display, meta). The kernels are
    compiled on first use (about a second per kernel)."""
    from numba import njit  # deferred: numba
    n, npar = int(n), int(npar)
    fu = njit(_complex_safe(f))
    builder = pending = None
    if jac is not None:
        jac_py = _check_jac_signature(jac, n, npar)
        ju, dj, d2j = _user_jac_kernels(njit(jac_py), n, npar)
        checked, why = _validate_jac(fu, ju, dj, n, npar, _sample_points(n, npar))
        if not checked:
            # f or jac not finite at any sample point: checked at the first start point instead
            pending = functools.partial(_validate_jac, fu, ju, dj, n, npar)
        if why is None:
            kind, note = "exact", "d(f_x v)/d(x, par) by the complex step of the given jac"
            dir_kernel, dir2_kernel = dj, d2j
        else:
            kind, note = "central differences", f"d(f_x v)/d(x, par) by central differences of the given jac: {why}"
            dir_kernel = dir2_kernel = None
    else:
        ju = _complex_step_jac(fu, n, npar)
        dir_kernel = dir2_kernel = None
        kind, note = "central differences", "d(f_x v)/d(x, par) by central differences of the exact Jacobian " \
                                            "(trace=False)"
        if trace:
            builder = functools.partial(_traced_second_derivatives, f, fu, n, npar)
    ks = _kernels(fu, ju, n, npar)
    sysm = CompiledSystem(f=None, n=n, npar=npar, state_names=_names(state_names, n, "state_names", "x"),
                          par_names=_names(par_names, npar, "par_names", "p"), batched=True, kernels=ks,
                          dir_kernel=dir_kernel, dir2_kernel=dir2_kernel, second_builder=builder, second_kind=kind,
                          second_note=note, jac_pending=pending, **options)
    return _finish(sysm)


# ---- a given Jacobian ---------------------------------------------------------------------------------
JAC_RTOL = 1e-9    # a given jac against the complex step of f: |difference| <= JAC_RTOL * (1 + max |entry|)
JAC_FD_RTOL = 1e-6  # ... against central differences of f (where f's complex step disagrees)


def _check_jac_signature(jac, n: int, npar: int) -> Callable:
    """The Python function of `jac` (its `math` numpy's), after checking it can be called as jac(x, p, Jx, Jp)."""
    py = getattr(jac, "py_func", jac)
    if not isinstance(py, _pytypes.FunctionType):
        raise TypeError(f"jac must be a Python function or a numba-compiled one, jac(x, par, Jx, Jp), "
                        f"got {type(jac).__name__}")
    try:
        inspect.signature(py).bind(None, None, None, None)
    except TypeError:
        raise TypeError(f"jac must take four arguments (x, par, Jx, Jp) and write f_x into Jx ({n}, {n}) and "
                        f"f_par into Jp ({n}, {npar}); {py.__name__}{inspect.signature(py)} does not") from None
    py = _complex_safe(jac)
    x, p = np.full(n, 0.5), np.full(npar, 0.5)
    Jx, Jp = np.zeros((n, n)), np.zeros((n, npar))
    try:
        with np.errstate(all="ignore"):
            out = py(x, p, Jx, Jp)
    except IndexError as exc:
        raise ValueError(f"jac writes outside Jx ({n}, {n}) or Jp ({n}, {npar}): {exc}") from None
    except _TRACE_ERRORS:
        out = None                             # numba-only code: checked compiled, below
    if out is not None:
        raise TypeError(f"jac must write f_x into Jx ({n}, {n}) and f_par into Jp ({n}, {npar}) and return "
                        f"nothing; it returned {type(out).__name__}"
                        + (f" of shape {np.shape(out)}" if np.ndim(out) else ""))
    return py


def _user_jac_kernels(jc, n: int, npar: int):
    """ju(x, par, Jx, Jp) from the compiled user jac jc (Jx, Jp zeroed first); dj(x, par, v, Dx, Dp):
    d(f_x v)/d(x, par) as the complex step of jc along v (d/de f_x(x + e v) = d(f_x v)/dx and d/de
    f_par(x + e v) = d(f_x v)/dpar by symmetry of second derivatives), exact to rounding; d2j(x, par, v, w,
    D): d^2(f_x)/dx^2 [v, w] by one central difference of dj along w (step lyapunov.H_B over |w|)."""
    from numba import njit  # deferred: numba

    @njit
    def ju(x, p, Jx, Jp):
        Jx[:, :] = 0.0
        Jp[:, :] = 0.0
        jc(x, p, Jx, Jp)

    @njit
    def dj(x, p, v, Dx, Dp):
        xc = np.empty(n, np.complex128)
        pc = np.empty(npar, np.complex128)
        for k in range(n):
            xc[k] = x[k] + 1j * H * v[k]
        for k in range(npar):
            pc[k] = p[k]
        Jx = np.zeros((n, n), np.complex128)
        Jp = np.zeros((n, npar), np.complex128)
        jc(xc, pc, Jx, Jp)
        for i in range(n):
            for k in range(n):
                Dx[i, k] = Jx[i, k].imag / H
            for k in range(npar):
                Dp[i, k] = Jp[i, k].imag / H

    @njit
    def d2j(x, p, v, w, D):
        nw = 0.0
        for k in range(n):
            nw += w[k] * w[k]
        if nw == 0.0:
            D[:, :] = 0.0
            return
        h = H_B / math.sqrt(nw)
        Dxp, Dxm = np.empty((n, n)), np.empty((n, n))
        Dp = np.empty((n, npar))
        dj(x + h * w, p, v, Dxp, Dp)
        dj(x - h * w, p, v, Dxm, Dp)
        for i in range(n):
            for k in range(n):
                D[i, k] = (Dxp[i, k] - Dxm[i, k]) / (2 * h)
    return ju, dj, d2j


def _sample_points(n: int, npar: int):
    """Fixed sample points (x, par) for checks of a user's function: entries in (0.1, 0.9), in (-0.9, 0.9)
    and in (1, 10); a check uses those where everything it compares is finite."""
    rng = np.random.default_rng(20260)
    for lo, hi in ((0.1, 0.9), (-0.9, 0.9), (1.0, 10.0)):
        for _ in range(2):
            yield rng.uniform(lo, hi, n), rng.uniform(lo, hi, npar)


def _numba_error():
    from numba.core.errors import NumbaError  # deferred: numba
    return NumbaError


def _numba_reason(exc) -> str:
    """The line of a numba typing error that names what failed (e.g. 'No implementation of function ...
    >>> arctan2(complex128, complex128)')."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    keep = [ln for ln in lines if not ln.startswith(("Failed in", "During:", "File ", "There are", "- Of which"))]
    for k, ln in enumerate(keep):
        if ln.startswith(">>>"):
            return (keep[k - 1].rstrip(":") + " " if k else "") + ln
    return keep[0] if keep else type(exc).__name__


def _f_jacobian(fu, x, p, n: int, npar: int, how: str):
    """(f_x, f_par) of the compiled f at (x, p) by the complex step ('complex step') or central differences;
    None where f is not compiled for complex numbers."""
    Jx, Jp = np.empty((n, n)), np.empty((n, npar))
    for j in range(n + npar):
        z, k = (0, j) if j < n else (1, j - n)
        col = Jx[:, k] if z == 0 else Jp[:, k]
        if how == "complex step":
            xc, pc, fc = x.astype(complex), p.astype(complex), np.empty(n, complex)
            (xc, pc)[z][k] += 1j * H
            try:
                fu(xc, pc, fc)
            except _numba_error():
                return None
            col[:] = fc.imag / H
        else:
            h = 1e-6 * (1.0 + abs((x, p)[z][k]))
            xp, pp, xm, pm, fp, fm = x.copy(), p.copy(), x.copy(), p.copy(), np.empty(n), np.empty(n)
            (xp, pp)[z][k] += h
            (xm, pm)[z][k] -= h
            fu(xp, pp, fp)
            fu(xm, pm, fm)
            col[:] = (fp - fm) / (2 * h)
    return Jx, Jp


def _validate_jac(fu, ju, dj, n: int, npar: int, points) -> tuple:
    """The compiled jac against the complex step of the compiled f (where f is not complex-step safe, e.g.
    abs(), and jac agrees with central differences of f instead, jac is taken as right) at `points`
    ((x, par) pairs): ValueError where they disagree. Then jac's own complex step (the second derivatives)
    against central differences of jac. Returns (the number of points where everything was finite, None or
    why jac's complex step cannot serve as the second derivatives)."""
    checked, why = 0, None
    hows = ["complex step", "central differences"]
    for x, p in points:
        x, p = np.asarray(x, dtype=float), np.asarray(p, dtype=float)
        with np.errstate(all="ignore"):
            f0 = np.empty(n)
            fu(x, p, f0)
            Jx, Jp = np.empty((n, n)), np.empty((n, npar))
            ju(x, p, Jx, Jp)
            refs = [(how, _f_jacobian(fu, x, p, n, npar, how)) for how in hows]
        if refs[0][1] is None:
            hows.remove("complex step")          # f is not compiled for complex numbers: not tried again
        if not all(np.all(np.isfinite(a)) for a in (f0, Jx, Jp)):
            continue
        refs = [(how, r) for how, r in refs
                if r is not None and np.all(np.isfinite(r[0])) and np.all(np.isfinite(r[1]))]
        if not refs:
            continue
        checked += 1
        bad = None
        for how, (Cx, Cp) in refs:
            tol = (JAC_RTOL if how == "complex step" else JAC_FD_RTOL) * (
                1.0 + max(np.max(np.abs(Cx)), np.max(np.abs(Cp), initial=0.0)))
            worst = [(name, np.abs(mine - ref) > tol, mine, ref)
                     for name, mine, ref in (("Jx", Jx, Cx), ("Jp", Jp, Cp))]
            worst = [w for w in worst if np.any(w[1])]
            if not worst:
                bad = None
                break
            if bad is None:
                name, mask, mine, _ = worst[0]
                i, j = (int(k) for k in np.argwhere(mask)[0])
                vals = ", ".join(f"{float(r[0 if name == 'Jx' else 1][i, j])!r} ({h})" for h, r in refs)
                bad = (f"jac disagrees with the Jacobian of f ({' and '.join(h for h, _ in refs)}) at x = "
                       f"{x.tolist()}, par = {p.tolist()}: {name}[{i}, {j}] = {float(mine[i, j])!r} from jac, "
                       f"{vals} from f")
        if bad is not None:
            raise ValueError(bad)
        if why is not None:
            continue
        # the second derivatives: the complex step of jac along v against a central difference of jac
        v = np.linspace(1.0, -0.5, n)
        Dx, Dp = np.empty((n, n)), np.empty((n, npar))
        try:
            dj(x, p, v, Dx, Dp)
        except _numba_error() as exc:
            why = f"jac cannot be compiled for complex numbers ({_numba_reason(exc)})"
            continue
        h = 1e-6 * (1.0 + np.linalg.norm(x))
        Ax, Ap, Bx, Bp = np.empty((n, n)), np.empty((n, npar)), np.empty((n, n)), np.empty((n, npar))
        with np.errstate(all="ignore"):
            ju(x + h * v, p, Ax, Ap)
            ju(x - h * v, p, Bx, Bp)
        Ex, Ep = (Ax - Bx) / (2 * h), (Ap - Bp) / (2 * h)
        if not (np.all(np.isfinite(Ex)) and np.all(np.isfinite(Ep))):
            continue
        s2 = 1.0 + max(np.max(np.abs(Ex)), np.max(np.abs(Ep), initial=0.0))
        if np.max(np.abs(Dx - Ex)) > 1e-5 * s2 or np.max(np.abs(Dp - Ep), initial=0.0) > 1e-5 * s2:
            why = (f"jac is not complex-step safe: its complex step disagrees with differences of jac at x = "
                   f"{x.tolist()}, par = {p.tolist()} (abs(), real-valued casts?)")
    return checked, why


# ---- f traced into SymPy expressions ------------------------------------------------------------------
_TRACE_ERRORS = (TypeError, AttributeError, ValueError, NameError, IndexError, KeyError, ArithmeticError,
                 RecursionError, NotImplementedError)
TRACE_RTOL = 1e-10   # the traced expressions against f at the sample points, relative to 1 + |f|


def _sympy_stand_ins(sp) -> tuple:
    """(module for `math`, module for numpy, {math builtin: SymPy function}) used while f is traced."""
    un = {"exp": sp.exp, "sqrt": sp.sqrt, "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "sinh": sp.sinh,
          "cosh": sp.cosh, "tanh": sp.tanh, "asin": sp.asin, "acos": sp.acos, "atan": sp.atan, "asinh": sp.asinh,
          "acosh": sp.acosh, "atanh": sp.atanh, "atan2": sp.atan2,
          "log": lambda a, b=None: sp.log(a) if b is None else sp.log(a, b),
          "log1p": lambda a: sp.log(1 + a), "expm1": lambda a: sp.exp(a) - 1,
          "log10": lambda a: sp.log(a, 10), "log2": lambda a: sp.log(a, 2),
          "hypot": lambda a, b: sp.sqrt(a ** 2 + b ** 2), "pow": lambda a, b: a ** b}
    consts = {"pi": math.pi, "e": math.e, "tau": math.tau, "inf": math.inf, "nan": math.nan}
    mmath = _pytypes.ModuleType("f4bif_sympy_math")
    for k, v in {**un, **consts}.items():
        setattr(mmath, k, v)
    mnp = _pytypes.ModuleType("f4bif_sympy_numpy")
    for k, v in {**un, **consts}.items():
        setattr(mnp, _MATH_RENAMED.get(k, k), v)
    mnp.square = lambda a: a ** 2
    mnp.cbrt = lambda a: sp.cbrt(a)
    mnp.float64, mnp.complex128, mnp.int64 = np.float64, np.complex128, np.int64
    mnp.dot = lambda a, b: np.dot(np.asarray(a, dtype=object), np.asarray(b, dtype=object))
    mnp.sum = lambda a: sum(np.asarray(a, dtype=object).ravel())

    def filled(value):
        def make(shape, dtype=None):
            out = np.empty(shape, dtype=object)
            out.fill(value)
            return out
        return make
    mnp.zeros, mnp.ones, mnp.empty = filled(sp.S.Zero), filled(sp.S.One), filled(sp.S.Zero)
    mnp.zeros_like = mnp.empty_like = lambda a, dtype=None: filled(sp.S.Zero)(np.shape(a))
    mnp.ones_like = lambda a, dtype=None: filled(sp.S.One)(np.shape(a))
    builtins = {getattr(math, k): v for k, v in un.items() if hasattr(math, k)}       # `from math import exp`
    builtins.update({getattr(np, _MATH_RENAMED.get(k, k)): v for k, v in un.items()
                     if isinstance(getattr(np, _MATH_RENAMED.get(k, k), None), np.ufunc)})  # `from numpy import exp`
    return mmath, mnp, builtins


def _code_names(code) -> set:
    names = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, _pytypes.CodeType):
            names |= _code_names(c)
    return names


def _on_sympy(fun, stand_ins, depth: int = 0):
    """`fun` (a Python function or numba dispatcher) as a Python function whose `math`, numpy, math
    functions and the user functions it calls are SymPy's stand-ins (those called retargeted in turn)."""
    py = getattr(fun, "py_func", fun)
    if not isinstance(py, _pytypes.FunctionType) or depth > 20:
        raise TypeError(f"cannot trace {fun!r}")
    mmath, mnp, builtins = stand_ins
    glb = dict(py.__globals__)
    for k in _code_names(py.__code__):
        if k not in glb:
            continue
        v = glb[k]
        if v is math:
            glb[k] = mmath
        elif v is np:
            glb[k] = mnp
        elif isinstance(v, (_pytypes.BuiltinFunctionType, np.ufunc)) and v in builtins:
            glb[k] = builtins[v]
        elif isinstance(getattr(v, "py_func", v), _pytypes.FunctionType):
            glb[k] = _on_sympy(v, stand_ins, depth + 1)
    return _pytypes.FunctionType(py.__code__, glb, py.__name__, py.__defaults__, py.__closure__)


def _traced_second_derivatives(f, fu, n: int, npar: int) -> tuple:
    """(dir_kernel, dir2_kernel, kind, note) of a user's f(x, par, out): SymPy's exact d(f_x v)/d(x, par) and
    d^2(f_x)/dx^2 [v, w] of the expressions f is traced into, once they agree with the compiled f at the
    sample points; else (None, None, 'central differences', why)."""
    from numba import njit  # deferred: numba
    fallback = "d(f_x v)/d(x, par) by central differences of the exact Jacobian: "
    try:
        sp = _sympy()
    except ImportError:
        return None, None, "central differences", fallback + "SymPy is not installed (pip install 'f4bif[sympy]')"
    xs = [sp.Symbol(f"_x{i}") for i in range(n)]
    ps = [sp.Symbol(f"_p{i}") for i in range(npar)]
    try:
        g = _on_sympy(f, _sympy_stand_ins(sp))
        X, P = np.array(xs, dtype=object), np.array(ps, dtype=object)
        out = np.empty(n, dtype=object)
        out.fill(sp.S.Zero)
        g(X, P, out)
        F = [sp.sympify(e) for e in out]
        extra = sorted(str(s) for e in F for s in e.free_symbols if s not in xs and s not in ps)
        if extra:
            raise ValueError(f"symbols other than x and par: {extra}")
        Jx = [[sp.diff(F[i], xs[j]) for j in range(n)] for i in range(n)]
        src = _source(sp, "f", "x, p, out", [f"out[{i}]" for i in range(n)], F, xs, ps)
        src += _second_source(sp, F, Jx, xs, ps)
        glb = _generated_globals()
        exec(compile(src, "<f4bif traced system>", "exec"), glb)
    except (*_TRACE_ERRORS, SyntaxError, sp.SympifyError) as exc:
        msg = " ".join(str(exc).split())
        msg = msg if len(msg) <= 200 else msg[:200] + " ..."
        return None, None, "central differences", fallback + (
            f"f cannot be traced with SymPy ({type(exc).__name__}: {msg})")
    checked = 0
    for x, p in _sample_points(n, npar):
        a, b = np.empty(n), np.empty(n)
        with np.errstate(all="ignore"):
            fu(x, p, a)
            try:
                glb["f"](x, p, b)
            except _TRACE_ERRORS:
                continue
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            continue
        checked += 1
        if np.any(np.abs(a - b) > TRACE_RTOL * (1.0 + np.abs(a))):
            return None, None, "central differences", fallback + (
                f"the SymPy trace of f differs from f at x = {x.tolist()}, par = {p.tolist()} "
                f"(a branch on a value?)")
        if checked == 1:                       # the generated derivatives run (every name they use is known)
            try:
                with np.errstate(all="ignore"):
                    glb["dj"](x, p, np.ones(n), np.empty((n, n)), np.empty((n, npar)))
                    glb["d2j"](x, p, np.ones(n), np.ones(n), np.empty((n, n)))
            except _TRACE_ERRORS as exc:
                return None, None, "central differences", fallback + (
                    f"the derivatives of the SymPy trace of f cannot be evaluated ({type(exc).__name__}: {exc})")
    if not checked:
        return None, None, "central differences", fallback + (
            "the SymPy trace of f could not be checked (f not finite at any sample point)")
    return (njit(glb["dj"]), njit(glb["d2j"]), "exact",
            f"d(f_x v)/d(x, par) exact, from SymPy expressions f is traced into (agreeing with f to "
            f"{TRACE_RTOL:g} at {checked} sample points)")


def _sympy():
    try:
        import sympy  # deferred: sympy is optional (the extra `sympy`)
    except ImportError:
        raise ImportError("system_from_expressions needs SymPy: pip install 'f4bif[sympy]'") from None
    return sympy


def _source(sp, name: str, args: str, targets: list, exprs: list, syms_x, syms_p) -> str:
    """Python source of `def name(args): ...` assigning each expression (after common subexpressions) to
    its target (e.g. 'out[0]')."""
    from sympy.printing.numpy import NumPyPrinter  # deferred: sympy is optional
    printer = NumPyPrinter({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": False})
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_c"), optimizations="basic")
    lines = [f"def {name}({args}):"]
    lines += [f"    {s.name} = x[{i}]" for i, s in enumerate(syms_x)]
    lines += [f"    {s.name} = p[{i}]" for i, s in enumerate(syms_p)]
    lines += [f"    {s} = {printer.doprint(e)}" for s, e in reps]
    lines += [f"    {t} = {printer.doprint(e)}" for t, e in zip(targets, reduced)]
    if len(lines) == 1 + len(syms_x) + len(syms_p):
        lines.append("    pass")
    return "\n".join(lines) + "\n"


def _second_source(sp, F: list, Jx: list, xs: list, ps: list) -> str:
    """Python source of dj(x, p, v, Dx, Dp) (d(f_x v)/d(x, par)) and d2j(x, p, v, w, D) (d^2(f_x)/dx^2
    [v, w]) of the expressions F with Jacobian Jx in the states xs and parameters ps."""
    n, npar = len(xs), len(ps)
    vs = [sp.Symbol(f"_v{k}") for k in range(n)]
    Av = [sum(Jx[i][j] * vs[j] for j in range(n)) for i in range(n)]
    Dx = [sp.diff(Av[i], xs[k]) for i in range(n) for k in range(n)]
    Dp = [sp.diff(Av[i], ps[k]) for i in range(n) for k in range(npar)]
    body = _source(sp, "dj", "x, p, v, Dx, Dp", [f"Dx[{i}, {k}]" for i in range(n) for k in range(n)]
                   + [f"Dp[{i}, {k}]" for i in range(n) for k in range(npar)], Dx + Dp, xs, ps)
    head, rest = body.split("\n", 1)
    src = head + "\n" + "".join(f"    {v.name} = v[{k}]\n" for k, v in enumerate(vs)) + rest
    ws = [sp.Symbol(f"_w{k}") for k in range(n)]
    Avw = [sum(sp.diff(Av[i], xs[l]) * ws[l] for l in range(n)) for i in range(n)]
    D2 = [sp.diff(Avw[i], xs[k]) for i in range(n) for k in range(n)]
    body = _source(sp, "d2j", "x, p, v, w, D", [f"D[{i}, {k}]" for i in range(n) for k in range(n)], D2, xs, ps)
    head, rest = body.split("\n", 1)
    src += head + "\n" + "".join(f"    {v.name} = v[{k}]\n    {w.name} = w[{k}]\n"
                                 for k, (v, w) in enumerate(zip(vs, ws))) + rest
    return src


def _generated_globals() -> dict:
    """The names the generated source uses (numpy's functions, as SymPy's NumPy printer writes them)."""
    glb = {"numpy": np, "np": np}
    for name in ("exp", "log", "sin", "cos", "tan", "sqrt", "sinh", "cosh", "tanh", "arctan2", "arcsin", "arccos",
                 "arctan", "arcsinh", "arccosh", "arctanh", "power", "log1p", "expm1", "pi", "e", "hypot",
                 "abs", "sign", "heaviside", "cbrt"):
        if hasattr(np, name):
            glb[name] = getattr(np, name)
    return glb


def system_from_expressions(exprs: Sequence, states: Sequence[str], params: Sequence[str], *,
                            second_derivatives: bool = True, **options) -> CompiledSystem:
    """A `CompiledSystem` from x'_i = exprs[i] (strings or SymPy expressions) in the named states and
    parameters: f, the exact Jacobians (and, with `second_derivatives`, the exact d(f_x v)/d(x, par) of
    the two-parameter curves and d^2(f_x)/dx^2 [v, w] of the first Lyapunov coefficient) generated by
    SymPy and compiled. `options`: further `ODESystem` fields."""
    from numba import njit  # deferred: numba
    sp = _sympy()
    states, params = [str(s) for s in states], [str(s) for s in params]
    if len(exprs) != len(states):
        raise ValueError(f"{len(exprs)} expressions for {len(states)} states")
    dup = sorted({s for s in states + params if (states + params).count(s) > 1})
    if dup:
        raise ValueError(f"names used twice among states and parameters: {dup}")
    xs = [sp.Symbol(f"_x_{s}") for s in states]          # own symbol names: no clash with the code's names
    ps = [sp.Symbol(f"_p_{s}") for s in params]
    table = {s: v for s, v in zip(states + params, xs + ps)}
    F = []
    for i, e in enumerate(exprs):
        try:
            ex = sp.sympify(e, locals=table) if isinstance(e, str) else sp.sympify(e).subs(
                {sp.Symbol(k): v for k, v in table.items()})
        except (sp.SympifyError, SyntaxError, TypeError) as exc:
            raise ValueError(f"expression {i} ({e!r}) cannot be read: {exc}") from None
        unknown = sorted(str(s) for s in ex.free_symbols if s not in xs and s not in ps)
        if unknown:
            raise ValueError(f"expression {i} ({e!r}) uses names that are neither states nor parameters: {unknown}")
        F.append(ex)
    n, npar = len(xs), len(ps)
    Jx = [[sp.diff(F[i], xs[j]) for j in range(n)] for i in range(n)]
    Jp = [[sp.diff(F[i], ps[j]) for j in range(npar)] for i in range(n)]
    src = _source(sp, "f", "x, p, out", [f"out[{i}]" for i in range(n)], F, xs, ps)
    src += _source(sp, "ju", "x, p, Jx, Jp", [f"Jx[{i}, {j}]" for i in range(n) for j in range(n)]
                   + [f"Jp[{i}, {j}]" for i in range(n) for j in range(npar)],
                   [Jx[i][j] for i in range(n) for j in range(n)] + [Jp[i][j] for i in range(n) for j in range(npar)],
                   xs, ps)
    if second_derivatives:
        src += _second_source(sp, F, Jx, xs, ps)
    glb = _generated_globals()
    code = compile(src, "<f4bif generated system>", "exec")
    exec(code, glb)
    fu, ju = njit(glb["f"]), njit(glb["ju"])
    ks = _kernels(fu, ju, n, npar)
    meta = dict(options.pop("meta", {}) or {})
    meta["source"] = src
    sysm = CompiledSystem(f=None, n=n, npar=npar, state_names=tuple(states), par_names=tuple(params), batched=True,
                          kernels=ks, dir_kernel=njit(glb["dj"]) if second_derivatives else None,
                          dir2_kernel=njit(glb["d2j"]) if second_derivatives else None, meta=meta,
                          second_kind="exact" if second_derivatives else "central differences",
                          second_note="d(f_x v)/d(x, par) exact, from the SymPy expressions" if second_derivatives
                          else "d(f_x v)/d(x, par) by central differences of the exact Jacobian "
                               "(second_derivatives=False)", **options)
    return _finish(sysm)
