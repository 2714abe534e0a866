"""The Python side of the compiled aircraft model: `CompiledModel` packs an `Aircraft` into the arrays the
kernels read and calls them.

The kernels come from one of two places (`kernels()`):

- the ahead-of-time compiled module of `f4bif.model.aot` (the equilibrium kernels `f_batch`, `jac_batch`,
  `corrector_step`, `corrector_run`, `damped_newton` and the simulation kernels `closed_loop_rhs`,
  `dopri5_batch`, `dop853_batch`, built by `python -m f4bif.model.aot`, found only while its fingerprint
  matches the kernels' source and the processor): no numba is imported then, which is most of the start-up of
  a process that continues an equilibrium branch, and nothing is compiled before a first simulation;
- else numba's just-in-time kernels of `f4bif.model.fast` (compiled on first use, cached on disk).

Both are compiled from the same source and give the same numbers to the last bit (tests/test_aot.py).
"""

from __future__ import annotations

import ctypes
import math
import importlib
import importlib.util

import numpy as np

from f4bif.continuation import curve
from f4bif.facts import STATE_NAMES

from . import aot
from .layout import (
    D2_LXS,
    D2_LXT,
    I_OLOC,
    LOC_MAX_BUCKETS,
    LOC_SIZE,
    D2_ADD,
    D2_COEF,
    D2_KS,
    D2_KT,
    D2_NXS,
    D2_NXT,
    D2_OCC,
    D2_OXS,
    D2_OXT,
    D2_SIZE,
    D2_VAR,
    F_TABLES,
    I_NBP,
    I_O2D,
    N_PRM,
    N_U,
    N_VAR,
    P_B,
    P_C,
    P_G,
    P_IXX,
    P_IXZ,
    P_IYY,
    P_IZZ,
    P_KR,
    P_MASS,
    P_NX,
    P_NZ,
    P_RHO,
    P_S,
    P_SAS,
    P_TAUA,
    P_TAUW,
)
from .tables import COEFFICIENTS, VARIABLE_INDEX

_CACHE: dict = {}           # "kernels", "lapack": found on first use

# the kernels a `CompiledModel` calls, then those of a simulation (`f4bif.simulate.compiled`)
KERNEL_NAMES = ("f_batch", "jac_batch", "corrector_step", "corrector_run", "damped_newton", "closed_loop_rhs",
                "dopri5_batch", "dop853_batch")


def _capsule_address(module: str, name: str) -> int:
    """The address of the C function `name` exported by the Cython module `module` (its `__pyx_capi__`)."""
    capsule = importlib.import_module(module).__pyx_capi__[name]
    api = ctypes.pythonapi
    api.PyCapsule_GetName.restype = ctypes.c_char_p
    api.PyCapsule_GetName.argtypes = [ctypes.py_object]
    api.PyCapsule_GetPointer.restype = ctypes.c_void_p
    api.PyCapsule_GetPointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
    return int(api.PyCapsule_GetPointer(capsule, api.PyCapsule_GetName(capsule)))


def lapack_addresses() -> np.ndarray:
    """The addresses of SciPy's LAPACK dgesv, dgetrf, dgetrs and BLAS ddot (the `fast.LA_*` order), which the
    corrector kernels call (an argument, so that compiled code holds no address of this process)."""
    la = _CACHE.get("lapack")
    if la is None:
        lapack = "scipy.linalg.cython_lapack"
        la = _CACHE["lapack"] = np.array(
            [_capsule_address(lapack, "dgesv"), _capsule_address(lapack, "dgetrf"),
             _capsule_address(lapack, "dgetrs"), _capsule_address("scipy.linalg.cython_blas", "ddot")],
            dtype=np.int64)
    return la


class _Kernels:
    """The kernels of the ahead-of-time module under the names of `fast`'s (f_batch chooses by dtype)."""

    def __init__(self, mod):
        self.module = mod
        f8, c16 = mod.f_batch_f8, mod.f_batch_c16

        def f_batch(x, u, out, iv, fv):
            return (c16 if out.dtype == np.complex128 else f8)(x, u, out, iv, fv)

        self.f_batch = f_batch
        for name in KERNEL_NAMES[1:]:
            setattr(self, name, getattr(mod, name))

    def __reduce__(self):
        # compiled functions do not pickle: another process (a Dask worker) finds its own kernels
        return kernels, ()


def kernels():
    """The kernels `CompiledModel` calls: the ahead-of-time module's when it is built and current (and
    F4BIF_AOT is not 0), else `f4bif.model.fast` (numba, imported here)."""
    k = _CACHE.get("kernels")
    if k is None:
        mod = aot.load()
        if mod is not None:
            k = _Kernels(mod)
        else:
            from . import fast  # deferred: numba, only without the ahead-of-time module
            k = fast
        _CACHE["kernels"] = k
    return k


def backend() -> str:
    """'ahead-of-time' or 'numba': where `kernels()` finds the kernels."""
    return "ahead-of-time" if isinstance(kernels(), _Kernels) else "numba"


def available() -> bool:
    """True when the compiled kernels can be had: the ahead-of-time module is there, or numba is installed."""
    v = _CACHE.get("available")
    if v is None:
        v = _CACHE["available"] = aot.load() is not None or importlib.util.find_spec("numba") is not None
    return v


def _buckets(a: np.ndarray) -> tuple[float, np.ndarray]:
    """(nb / (a[-1] - a[0]), bucket table) of a locator record (`LOC_*`) of the strictly increasing grid a:
    nb equal buckets no wider than a's narrowest interval (at most LOC_MAX_BUCKETS), bucket k starting
    from the interval that holds a[0] + k / (nb / (a[-1] - a[0]))."""
    span = float(a[-1] - a[0])
    if a.size < 2 or not span > 0:
        return 0.0, np.zeros(1, np.int64)
    nb = int(min(max(math.ceil(span / float(np.min(np.diff(a)))), 1), LOC_MAX_BUCKETS))
    inv = nb / span
    starts = a[0] + np.arange(nb) / inv
    table = np.clip(np.searchsorted(a, starts, side="right") - 1, 0, a.size - 2)
    return inv, table.astype(np.int64)


class CompiledModel:
    """The compiled f and Jacobians of one `Aircraft` (its params, order, held states and SAS), frozen."""

    def __init__(self, aircraft):
        P = aircraft.params
        aero = P.aero
        prm = np.zeros(N_PRM)
        prm[[P_MASS, P_IXX, P_IYY, P_IZZ, P_IXZ, P_S, P_B, P_C, P_RHO, P_G, P_NX, P_NZ]] = (
            P.mass, P.Ixx, P.Iyy, P.Izz, P.Ixz, P.S, P.b, P.c, P.rho, P.g, P.nozzle_x, P.nozzle_z)
        if aircraft.order == 10:
            sas = aircraft.sas
            prm[[P_KR, P_TAUW, P_TAUA, P_SAS]] = sas.yaw_rate_gain, sas.washout_tau, sas.actuator_tau, 1.0
        names = aircraft.state_names
        imap = [names.index(s) if s in names else -1 for s in STATE_NAMES]
        held = [float(aircraft._fixed_all.get(s, 0.0)) if imap[k] < 0 else 0.0 for k, s in enumerate(STATE_NAMES)]
        # 1-D tables: breakpoints per distinct alpha grid (padded), coefficients per table (padded)
        one_d = [nm for nm in COEFFICIENTS if aero.variable(nm) is None]
        # 2-D records: the base tables, then the increment tables (added to their coefficient's slot)
        two_d = [nm for nm in COEFFICIENTS if aero.variable(nm) is not None] + list(aero.increments)
        grids, tg, pieces = [], [], []
        for name in one_d:
            a, c = aero.piecewise(name)
            a = np.asarray(a, float)
            for gi, ga in enumerate(grids):
                if ga.shape == a.shape and np.array_equal(ga, a):
                    break
            else:
                grids.append(a)
                gi = len(grids) - 1
            tg.append(gi)
            pieces.append(np.asarray(c, float))
        n1 = len(one_d)
        m1 = max((g.size for g in grids), default=2)
        bp = np.zeros((len(grids), m1))
        for gi, g in enumerate(grids):
            bp[gi, :g.size] = g
            bp[gi, g.size:] = g[-1]
        kmax = max((c.shape[0] for c in pieces), default=1)
        coef = np.zeros((m1 - 1, n1, kmax))            # [interval, table, power]: one cell contiguous
        for t, c in enumerate(pieces):
            coef[:c.shape[1], t, :c.shape[0]] = c.T
        # 2-D tables: alpha grid, second grid and cells [i, j, l, k] of each, one after the other
        pieces_2d = [tuple(np.asarray(v, float) for v in aero.piecewise(nm)) for nm in two_d]
        var_rng = [[-np.inf, np.inf] for _ in range(N_VAR)]
        for nm, (xs, xt, _cc) in zip(two_d, pieces_2d):
            r = var_rng[VARIABLE_INDEX[aero.variable(nm)]]
            r[0], r[1] = max(r[0], xt[0]), min(r[1], xt[-1])
        alpha_lo = max([g[0] for g in grids] + [p2[0][0] for p2 in pieces_2d])
        alpha_hi = min([g[-1] for g in grids] + [p2[0][-1] for p2 in pieces_2d])
        head = np.concatenate([prm, held, [alpha_lo, alpha_hi], np.ravel(var_rng)])
        assert head.size == F_TABLES
        # at offsets I_OBP, I_OCOEF: breakpoints, 1-D coefficients; then each 2-D table's grids and cells
        parts = [bp.ravel(), coef.ravel()]
        for xs, xt, cc in pieces_2d:
            parts += [xs, xt, np.transpose(cc, (1, 3, 2, 0)).ravel()]
        offs = np.cumsum([F_TABLES] + [q.size for q in parts])
        # the grids with a locator record: the 1-D grids, then each 2-D table's alpha and second grid
        located = [(int(offs[0]) + gi * m1, g) for gi, g in enumerate(grids)]
        for t, (xs, xt, _cc) in enumerate(pieces_2d):
            located += [(int(offs[2 + 3 * t]), xs), (int(offs[3 + 3 * t]), xt)]
        buckets = [_buckets(g) for _o, g in located]
        o_inv = int(offs[-1])                # nb / (a[-1] - a[0]) of each located grid, after the tables
        self.fv = np.ascontiguousarray(np.concatenate([head] + parts + [np.array([b[0] for b in buckets], float)]))
        xvars = int(any(aero.variable(nm) != "beta" for nm in two_d))
        one_grid = int(all(g == 0 for g in tg) and all(c.shape[0] == kmax for c in pieces))
        iv = [names.index("alpha"), names.index("beta")] + imap + imap + [
            len(grids), m1, kmax, n1, len(two_d), xvars, int(offs[0]), int(offs[1]), 0, 0, one_grid]
        assert len(iv) == I_NBP
        iv += [g.size for g in grids] + tg + [c.shape[0] for c in pieces] + [COEFFICIENTS.index(nm) for nm in one_d]
        iv[I_O2D] = len(iv)
        for t, (nm, (xs, xt, cc)) in enumerate(zip(two_d, pieces_2d)):
            rec = [0] * D2_SIZE
            inc = aero.increments.get(nm)
            rec[D2_COEF] = COEFFICIENTS.index(nm if inc is None else inc[0])
            rec[D2_VAR], rec[D2_ADD] = VARIABLE_INDEX[aero.variable(nm)], int(inc is not None)
            rec[D2_NXS], rec[D2_NXT], rec[D2_KS], rec[D2_KT] = xs.size, xt.size, cc.shape[0], cc.shape[2]
            rec[D2_OXS], rec[D2_OXT], rec[D2_OCC] = (int(o) for o in offs[2 + 3 * t:5 + 3 * t])
            iv += rec
        # the locator records (1-D grids first, at I_OLOC), then their bucket tables
        o_loc = len(iv)
        iv[I_OLOC] = o_loc
        for t in range(len(two_d)):
            h = iv[I_O2D] + t * D2_SIZE
            iv[h + D2_LXS] = o_loc + (len(grids) + 2 * t) * LOC_SIZE
            iv[h + D2_LXT] = o_loc + (len(grids) + 2 * t + 1) * LOC_SIZE
        o_bt = o_loc + len(located) * LOC_SIZE
        for j, ((o, g), (_inv, table)) in enumerate(zip(located, buckets)):
            iv += [o, g.size, table.size, o_bt, o_inv + j]
            o_bt += table.size
        for _inv, table in buckets:
            iv += [int(v) for v in table]
        self.iv = np.array(iv, dtype=np.int64)
        self.n = aircraft.n
        self._cols_x = np.arange(self.n, dtype=np.int64)
        self._cols_u = self.n + np.arange(N_U, dtype=np.int64)
        self._ones = np.ones(self.n + N_U)
        self._xp_cache = {}
        self._nof = np.empty((0, self.n))
        self._k = kernels()

    # ----------------------------------------------------------------- input handling
    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_k", None)                # the kernels: found again where the model is unpickled
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._k = kernels()

    def _rows(self, x, u, real: bool = False):
        """(shape, X (k, n), U (k, N_U)) C-contiguous float64 or complex128, broadcast over the leading
        dimensions; None when the input is not for the kernels (wrong sizes or dtypes): the numpy path
        then raises its own error."""
        x = np.asarray(x)
        u = np.asarray(u)
        if x.ndim == 0 or u.ndim == 0 or x.shape[-1] != self.n or u.shape[-1] != N_U:
            return None
        kx, ku = x.dtype.kind, u.dtype.kind
        if kx not in "fciub" or ku not in "fciub":
            return None
        if real:
            if kx == "c" or ku == "c":
                x, u = np.real(x), np.real(u)
            dt = np.float64
        else:
            dt = np.complex128 if (kx == "c" or ku == "c") else np.float64
        if x.ndim == 1 and u.ndim == 1:
            return (), np.ascontiguousarray(x, dt).reshape(1, self.n), np.ascontiguousarray(u, dt).reshape(1, N_U)
        shape = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
        X = np.ascontiguousarray(np.broadcast_to(x, shape + (self.n,)), dt).reshape(-1, self.n)
        U = np.ascontiguousarray(np.broadcast_to(u, shape + (N_U,)), dt).reshape(-1, N_U)
        return shape, X, U

    def f(self, x, u):
        """f (..., n) (complex if x or u is); None when some alpha, beta or second variable of a 2-D table is
        outside the tables or the input is not for the kernels."""
        rows = self._rows(x, u)
        if rows is None:
            return None
        shape, X, U = rows
        out = np.empty(X.shape, X.dtype)
        K = self._k
        if K.f_batch(X, U, out, self.iv, self.fv):
            return None
        return out.reshape(shape + (self.n,)) if shape != () else out[0]

    def jac(self, x, u, cols, uscale=None):
        """Columns (..., n, len(cols)): d f/d x[j] for j = cols[c] < n, uscale[c] d f/d u[j - n] otherwise
        (real parts of x and u used); None when out of range or the input is not for the kernels."""
        rows = self._rows(x, u, real=True)
        if rows is None:
            return None
        shape, X, U = rows
        cols = np.ascontiguousarray(cols, dtype=np.int64)
        uscale = self._ones[:cols.size] if uscale is None else np.ascontiguousarray(uscale, float)
        out = np.empty((X.shape[0], self.n, cols.size))
        K = self._k
        if K.jac_batch(X, U, cols, uscale, out, self._nof, self.iv, self.fv):
            return None
        return out.reshape(shape + out.shape[1:]) if shape != () else out[0]

    def point_functions(self, u0, ifree: int, mult):
        """(G, jac, step) of y = (x, p) for one state: G(y) = f(x, u), jac(y) = [f_x, mult[ifree] d f/d u_ifree]
        with u = par * mult, par = u0 except par[ifree] = p: one compiled call each, no broadcasting. G and
        jac return None when alpha, beta or a 2-D table's second variable is outside the tables (the caller
        then takes the general path, which raises). `step` is the whole corrector step of
        `curve.CurveTracer` as one compiled call (see `curve.CompiledStep`)."""
        n = self.n
        mult = np.asarray(mult, float)
        base = np.asarray(u0, float) * mult
        mf = float(mult[ifree])
        cols = self.cols_xp([ifree])
        scale = self.scale_xp(mult, [ifree])
        iv, fv, nof, K = self.iv, self.fv, self._nof, self._k

        X = np.empty((1, n))                 # inputs only: copied in at each call, read by the kernel
        U = base.reshape(1, N_U).copy()

        def G(y):
            X[0] = y[:n]
            U[0, ifree] = y[n] * mf
            out = np.empty((1, n))
            return None if K.f_batch(X, U, out, iv, fv) else out[0]

        def jac(y):
            X[0] = y[:n]
            U[0, ifree] = y[n] * mf
            out = np.empty((1, n, n + 1))
            return None if K.jac_batch(X, U, cols, scale, out, nof, iv, fv) else out[0]

        return G, jac, self._corrector(base, ifree, mf)

    def _corrector(self, base, ifree: int, mf: float):
        """The compiled corrector step of `point_functions` (see `corrector_step`):
        step(prev_y, prev_t, prev_J, ds, tol, max_iter, chord, cos_max, c) -> (code, y, t, J, it, res),
        c the step scale of the parameter (y[n] = p / c); and `step.run(...)`, several such steps in one
        call (`corrector_run`; `curve.CompiledStep`)."""
        la = lapack_addresses()
        iv, fv, K = self.iv, self.fv, self._k
        ub = np.ascontiguousarray(base, dtype=float)
        n = self.n

        def step(y, t, J, ds, tol, max_iter, chord, cos_max, c):
            y_out, t_out = np.empty(n + 1), np.empty(n + 1)
            J_out = np.empty((n, n + 1))
            code, it, res = K.corrector_step(y, t, J, ds, tol, max_iter, chord, curve.CHORD_RATE, cos_max, c, ub,
                                             ifree, mf, iv, fv, la, y_out, t_out, J_out)
            return code, y_out, t_out, J_out, it, res

        inf = np.full(n + 1, np.inf)

        def run(y, t, J, ds, ds_max, grow, easy_iter, k_max, tol, max_iter, chord, cos_max, box, pi, p_lo, p_hi,
                y_start, t_start, n_before, c):
            k_max, Y, T, JJ, NIT, lo, hi = curve.run_arrays(n, k_max, box)
            k = K.corrector_run(y, t, J, ds, ds_max, grow, easy_iter, k_max, tol, max_iter, chord, curve.CHORD_RATE,
                                cos_max, c, ub, ifree, mf, iv, fv, la, lo, hi, pi, p_lo, p_hi, y_start, t_start,
                                n_before, Y, T, JJ, NIT)
            return k, Y, T, JJ, NIT

        def newton(x0, tol, max_iter, lo, hi, p):
            u = ub.copy()
            u[ifree] = (p * 1.0) * mf
            x_out = np.empty(n)
            bounded = lo is not None
            lo_a = np.ascontiguousarray(lo, float) if bounded else inf
            hi_a = np.ascontiguousarray(hi, float) if bounded else inf
            code = K.damped_newton(np.ascontiguousarray(x0, float), u, tol, max_iter, lo_a, hi_a, bounded, iv, fv,
                                   la, x_out)
            return code, x_out

        step.run = run
        step.newton = newton
        return step

    def f_jac(self, x, u, cols, uscale=None):
        """(f (k, n), columns (k, n, len(cols)) as `jac`) at the states x (k, n) in one compiled call (f in real
        arithmetic, the same numbers as `f`); None as `jac`."""
        rows = self._rows(x, u, real=True)
        if rows is None or rows[0] == ():
            return None
        _, X, U = rows
        cols = np.ascontiguousarray(cols, dtype=np.int64)
        uscale = self._ones[:cols.size] if uscale is None else np.ascontiguousarray(uscale, float)
        out = np.empty((X.shape[0], self.n, cols.size))
        fout = np.empty((X.shape[0], self.n))
        K = self._k
        if K.jac_batch(X, U, cols, uscale, out, fout, self.iv, self.fv):
            return None
        return fout, out

    def cols_xp(self, cols) -> np.ndarray:
        """Column indices for [f_x, f_u[:, cols]] (cached per cols)."""
        key = tuple(cols)
        c = self._xp_cache.get(key)
        if c is None:
            c = self._xp_cache[key] = np.concatenate([self._cols_x, self.n + np.asarray(key, dtype=np.int64)])
        return c

    def scale_xp(self, mult, cols) -> np.ndarray:
        """Column scales for [f_x, mult[cols] * f_u[:, cols]]."""
        s = np.ones(self.n + len(cols))
        s[self.n:] = np.asarray(mult, float)[list(cols)]
        return s

    def jac_x(self, x, u):
        return self.jac(x, u, self._cols_x)

    def jac_u(self, x, u):
        return self.jac(x, u, self._cols_u)
