"""Compiled right-hand side of a declarative aircraft: the build-up of a `Definition` as generated
straight-line code, compiled by numba for float64 and complex128, with exact complex-step Jacobians.

`build(model)` writes, for the `FlightModel` it is given, the Python source of one function `point` that
evaluates the same operations as `FlightModel.rhs_python` in the same order (atmosphere, the extra lag
states' inputs and the controls they replace, derived variables, the force coefficients and their alpha-dot
terms in body, stability or wind axes, engine and nozzle, the equations of motion with alpha-dot solved
from the alpha equation, the moment coefficients at that alpha-dot, moment transfer, the lags). `point`
takes the 13 states and then the extra states, with `cfg` telling which of power and the extra states are
carried: the entries `f` and `jac` serve the 12 and 13 states, `fr` and `jr` a declared order (or the
continuation system of `as_system`), whose states they place into a vector of held values. The tables are a program
(`iv`) run by the compiled `_stage` ahead of each group of statements that needs them: one interval
search per variable and grid, one tensor-product evaluation (Horner along each axis, the last axis
innermost) per table and arguments, over the packed piecewise-polynomial coefficients of `Table.c`. The
table data and the physical constants (mass, inertia, geometry, c.g. reference, rounded constants) are
read from one float array `fv` at run time, so the source depends only on the structure of the
definition (and its build-up's constants): it is deterministic, written once to a cache directory under
the SHA-256 of its text, and numba's cache (`cache=True`, `NUMBA_CACHE_DIR` when set) serves later
processes without a new compilation.

The Jacobian (`jac`) makes one real pass, which keeps its table values, sines and cosines and atmosphere,
and then one complex pass per direction that recomputes only what depends on that direction's input
(the dependencies are tracked while the source is written).

The kernel raises nothing: a lookup outside a table that does not extrapolate there, an altitude outside
the atmosphere, a non-positive airspeed or a non-finite result set a status, and the caller then takes
the Python path, which raises (or computes) exactly as it does without the kernel. A definition that uses
anything this compiler does not know gets no kernel (`build` returns None and a note): the Python path
serves it unchanged. Each kernel is checked against the Python path (value and complex step) at a few
states when it is first loaded in a process; a disagreement also means no kernel.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.util
import inspect
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

from f4bif.aircraft import atmosphere as _atm
from f4bif.aircraft.definition import (
    ALPHADOT,
    FORCES,
    STATES,
    DerivedSpec,
    EngineSpec,
    Multiplier,
    OrderSpec,
    StateSpec,
    Term,
)
from f4bif.continuation.system import complex_step_jacobian
from f4bif.errors import DataError

H = 1e-30                       # complex-step size, as the Python path's complex_step_jacobian
GENERATOR = "f4bif-aircraft-compiled/1"
KNOWN_STATES = ("V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "north", "east", "h", "power")
ENV_DERIVED = ("mach", "qbar", "ps", "phat", "qhat", "rhat")
MAX_AXES = 3
CHECK_RTOL = 1e-12
# Inputs are bits of a mask: X[i] bit i (13 + NE entries: the 13 states, then the NE extra states), U[k] bit
# 13 + NE + k, P[k] bit 13 + NE + (number of controls) + k, any
# beyond bit OVERFLOW sharing it; ALWAYS is in every gate, so that the real pass (dm = -1) computes all.
OVERFLOW = 61
ALWAYS = 1 << 62
_ASSIGN = re.compile(r"^\s*([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*)\s*=(?!=)\s*(.+)$")
_IDENT = re.compile(r"[A-Za-z_]\w*(?:\[\d+\])?")

# the fields this compiler knows, per dataclass of the definition; any other field that is set (not None,
# empty or zero) is a feature it does not know, and the definition keeps the Python path
_KNOWN_FIELDS = {
    "Definition": {"name", "title", "path", "provenance", "mass", "inertia", "S", "b", "cbar", "g", "atmosphere",
                   "cg_reference", "cg_parameter", "parameters", "controls", "engine", "force_axes",
                   "coefficients", "table_specs", "tables", "condition", "rounded", "notes", "derived",
                   "switches", "states", "orders"},
    "EngineSpec": {"model", "control", "tables", "gearing", "lag", "angular_momentum", "nozzle_x", "nozzle_z",
                   "deflection"},
    "StateSpec": {"name", "unit", "to_si", "dim", "input", "tau", "tau_param", "replaces", "mirror", "initial"},
    "OrderSpec": {"order", "states", "held"},
    "Term": {"table", "constant", "times", "at", "key", "when"},
    "Multiplier": {"text", "var", "scale", "func", "den"},
    "DerivedSpec": {"name", "unit", "to_si", "dim", "terms", "limit"},
    "Control": {"name", "unit", "to_si", "dim", "travel", "rate", "default", "role"},
}
# SHA-256 (first 16 hex digits) of the source of each atmosphere the generated code writes out: a changed
# atmosphere function is not compiled (its formula here would be the old one)
_ATMOSPHERE_SOURCES = {"stevens-lewis-f16": "69b8098985c64809", "isa": "8a95393b65c67c28"}
_EXPECTED_TYPES = {"EngineSpec": EngineSpec, "Term": Term, "Multiplier": Multiplier, "DerivedSpec": DerivedSpec,
                   "StateSpec": StateSpec, "OrderSpec": OrderSpec}

# ---------------------------------------------------------------------------------------------- helpers
# Compiled evaluators shared by every generated module (they are part of its text, so that numba caches them
# with it). _loc: the interval of v in the breakpoints fv[off:off + n] (largest i with a[i] <= v, limited to
# 0 ... n - 2, as numpy's searchsorted(side="right") - 1 clipped); _tpN: the tensor-product polynomial of
# one cell, Horner along the last axis innermost.
_HELPERS = '''
def _sin(z):
    return np.sin(z)


def _cos(z):
    return np.cos(z)


def _sqrt(z):
    return np.sqrt(z)


def _exp(z):
    return np.exp(z)


def _pow(z, r):
    return z ** r


def _div(a, b):
    return a / b


# sin, cos, sqrt, exp and the real power of a complex number by their formulas in real functions (smaller
# code than the general complex functions, and exact for the complex step); math.* for real numbers
@overload(_sin, jit_options={"cache": True})
def _sin_impl(z):
    if isinstance(z, types.Complex):
        return lambda z: complex(math.sin(z.real) * math.cosh(z.imag), math.cos(z.real) * math.sinh(z.imag))
    return lambda z: math.sin(z)


@overload(_cos, jit_options={"cache": True})
def _cos_impl(z):
    if isinstance(z, types.Complex):
        return lambda z: complex(math.cos(z.real) * math.cosh(z.imag), -(math.sin(z.real) * math.sinh(z.imag)))
    return lambda z: math.cos(z)


@overload(_exp, jit_options={"cache": True})
def _exp_impl(z):
    if isinstance(z, types.Complex):
        def impl(z):
            e = math.exp(z.real)
            return complex(e * math.cos(z.imag), e * math.sin(z.imag))
        return impl
    return lambda z: math.exp(z)


@overload(_sqrt, jit_options={"cache": True})
def _sqrt_impl(z):
    if isinstance(z, types.Complex):
        def impl(z):
            a, b = z.real, z.imag
            r = math.hypot(a, b)
            if a >= 0.0:
                t = math.sqrt((r + a) * 0.5)
                return complex(t, b / (2.0 * t))
            t = math.sqrt((r - a) * 0.5)
            return complex(abs(b) / (2.0 * t), math.copysign(t, b))
        return impl
    return lambda z: math.sqrt(z) if z >= 0.0 else math.nan


@overload(_div, jit_options={"cache": True})
def _div_impl(a, b):
    if isinstance(a, types.Complex) or isinstance(b, types.Complex):
        def impl(a, b):
            # a conj(b) / |b|^2: no scaling (the values here are far from overflow), few instructions
            br, bi = b.real, b.imag
            d = br * br + bi * bi
            return complex((a.real * br + a.imag * bi) / d, (a.imag * br - a.real * bi) / d)
        return impl
    return lambda a, b: a / b


@overload(_pow, jit_options={"cache": True})
def _pow_impl(z, r):
    if isinstance(z, types.Complex):
        def impl(z, r):
            m = math.pow(math.hypot(z.real, z.imag), r)
            th = r * math.atan2(z.imag, z.real)
            return complex(m * math.cos(th), m * math.sin(th))
        return impl
    return lambda z, r: math.pow(z, r) if z >= 0.0 else math.nan


@njit(cache=True)
def _loc(fv, off, n, v):
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if fv[off + mid] <= v:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True)
def _tp1(fv, off, k0, i0, d0):
    base = off + i0 * k0
    acc = 0.0 * d0
    for j0 in range(k0):
        acc = acc * d0 + fv[base + j0]
    return acc


@njit(cache=True)
def _tp2(fv, off, n1, k0, k1, i0, d0, i1, d1):
    base = off + (i0 * n1 + i1) * (k0 * k1)
    acc0 = 0.0 * d0 + 0.0 * d1
    for j0 in range(k0):
        b = base + j0 * k1
        acc1 = 0.0 * d1
        for j1 in range(k1):
            acc1 = acc1 * d1 + fv[b + j1]
        acc0 = acc0 * d0 + acc1
    return acc0


@njit(cache=True)
def _tp3(fv, off, n1, n2, k0, k1, k2, i0, d0, i1, d1, i2, d2):
    base = off + ((i0 * n1 + i1) * n2 + i2) * (k0 * k1 * k2)
    acc0 = 0.0 * d0 + 0.0 * d1 + 0.0 * d2
    for j0 in range(k0):
        acc1 = 0.0 * d1 + 0.0 * d2
        for j1 in range(k1):
            b = base + (j0 * k1 + j1) * k2
            acc2 = 0.0 * d2
            for j2 in range(k2):
                acc2 = acc2 * d2 + fv[b + j2]
            acc1 = acc1 * d1 + acc2
        acc0 = acc0 * d0 + acc1
    return acc0


@njit(cache=True)
def _finite(out, n):
    for k in range(n):
        v = out[k]
        if not (v.real - v.real == 0.0 and v.imag - v.imag == 0.0):
            return False
    return True


@njit([types.int64(_F, _I, D, _I, D, D, _F, _I, types.int64, types.boolean, types.int64, types.int64,
                   types.int64, types.int64) for D in (_F, _C)], cache=True)
def _stage(fv, iv, A, LI, LD, T, W, Wi, dm, store, la, lb, ka, kb):
    """Interval searches la ... lb - 1 and lookups ka ... kb - 1 of the table program iv: in the real pass
    (dm = -1) all of them, with the range checks (returns 1 when an argument is outside a table that does
    not extrapolate there) and, with store, their values kept in W, Wi; in a complex pass only those whose
    arguments depend on the input dm, the others read from W, Wi."""
    st = 0
    for l in range(la, lb):
        r = LOC0 + 6 * l
        if dm & iv[r + 5]:
            a = A[iv[r]]
            off = TB + iv[r + 1]
            n = iv[r + 2]
            v = a.real
            if dm < 0:
                if (iv[r + 3] != 0 and v < fv[off]) or (iv[r + 4] != 0 and v > fv[off + n - 1]):
                    st = 1
            i = _loc(fv, off, n, v)
            LI[l] = i
            LD[l] = a - fv[off + i]
            if store:
                Wi[OWI + l] = i
                W[OWL + l] = LD[l].real
        else:
            LI[l] = Wi[OWI + l]
            LD[l] = W[OWL + l]
    for k in range(ka, kb):
        r = TAB0 + 11 * k
        if dm & iv[r + 10]:
            nd = iv[r]
            off = TB + iv[r + 1]
            l0 = iv[r + 7]
            if nd == 1:
                val = _tp1(fv, off, iv[r + 4], LI[l0], LD[l0])
            elif nd == 2:
                l1 = iv[r + 8]
                val = _tp2(fv, off, iv[r + 2], iv[r + 4], iv[r + 5], LI[l0], LD[l0], LI[l1], LD[l1])
            else:
                l1 = iv[r + 8]
                l2 = iv[r + 9]
                val = _tp3(fv, off, iv[r + 2], iv[r + 3], iv[r + 4], iv[r + 5], iv[r + 6], LI[l0], LD[l0],
                           LI[l1], LD[l1], LI[l2], LD[l2])
            T[k] = val
            if store:
                W[OWT + k] = val.real
        else:
            T[k] = W[OWT + k]
    return st


@njit(cache=True)
def _bit(j):
    """The input bit of a direction code: d < 100 the state X[d], 100 + k the control U[k], 200 + k the
    parameter P[k]."""
    if j < 100:
        b = j
    elif j < 200:
        b = NX + j - 100
    else:
        b = NX + NU + j - 200
    return min(b, OVERFLOW)


'''

# the entry points (compiled for their signatures when the module is imported, after `point`). cfg: bit 0
# the power state carried (X[12]), bit 1 + k the extra state k (X[13 + k]); f and jac take the 12 or 13
# rigid-body states, fr and jr a declared order's states (xmap: their places in X) with the others from X0
_ENTRIES = """
_SIG_F = [types.int64(D, D, D, D, _F, _I) for D in (_F, _C)]
_SIG_JAC = [types.int64(_F, _F, _F, _I, _I, types.float64[:, ::1], _F, _I)]
_SIG_FR = [types.int64(D, D, D, D, D, _I, D, _F, _I) for D in (_F, _C)]
_SIG_JR = [types.int64(_F, _F, _F, _F, _F, _I, _I, types.float64[:, ::1], _F, _I)]


@njit(_SIG_F, cache=True)
def f(X, U, P, out, fv, iv):
    \"\"\"out[:len(X)] = x-dot; returns 0, or a status (1 outside a table, 2 altitude or airspeed, 3 not finite,
    9 arrays of the wrong sizes).\"\"\"
    if (X.shape[0] != 12 and X.shape[0] != 13) or U.shape[0] != NU or P.shape[0] != NP or out.shape[0] < X.shape[0]:
        return 9
    W = np.empty(NW)
    Wi = np.empty(NWI, np.int64)
    A = np.empty(NA, X.dtype)
    LI = np.empty(NL, np.int64)
    LD = np.empty(NL, X.dtype)
    T = np.empty(NT, X.dtype)
    st = point(X, U, P, 1 if X.shape[0] == 13 else 0, out, fv, iv, A, LI, LD, T, W, Wi, -1, False)
    if st == 0 and not _finite(out, X.shape[0]):
        st = 3
    return st


@njit(cache=True)
def _expand(x, par, X0, U0, P0, imap, X, U, P):
    \"\"\"X, U, P of a declared order's states x: X0 with x at xmap = imap[3:], U0, P0 with par[0] at the free
    direction imap[1] (-1: none).\"\"\"
    for k in range(X0.shape[0]):
        X[k] = X0[k]
    for k in range(U0.shape[0]):
        U[k] = U0[k]
    for k in range(P0.shape[0]):
        P[k] = P0[k]
    for i in range(imap[2]):
        X[imap[3 + i]] = x[i]
    fr_ = imap[1]
    if fr_ >= 200:
        P[fr_ - 200] = par[0]
    elif fr_ >= 100:
        U[fr_ - 100] = par[0]


@njit(_SIG_FR, cache=True)
def fr(x, par, X0, U0, P0, imap, out, fv, iv):
    \"\"\"out[i] = the derivative of x[i], the states of a declared order (imap: cfg, the free direction, the
    number of states, their places in X); the status as f's.\"\"\"
    nx = imap[2]
    n = X0.shape[0]
    if n != NX or U0.shape[0] != NU or P0.shape[0] != NP or x.shape[0] != nx or out.shape[0] < nx \\
            or imap.shape[0] < 3 + nx or (imap[1] >= 0 and par.shape[0] < 1):
        return 9
    X = np.empty(n, x.dtype)
    U = np.empty(NU, x.dtype)
    P = np.empty(NP, x.dtype)
    _expand(x, par, X0, U0, P0, imap, X, U, P)
    W = np.empty(NW)
    Wi = np.empty(NWI, np.int64)
    A = np.empty(NA, x.dtype)
    LI = np.empty(NL, np.int64)
    LD = np.empty(NL, x.dtype)
    T = np.empty(NT, x.dtype)
    full = np.zeros(n, x.dtype)
    st = point(X, U, P, imap[0], full, fv, iv, A, LI, LD, T, W, Wi, -1, False)
    for i in range(nx):
        out[i] = full[imap[3 + i]]
    if st == 0 and not _finite(out, nx):
        st = 3
    return st


@njit(cache=True)
def _jac(X, U, P, cfg, dirs, rows, out, fv, iv):
    \"\"\"out[r, c] = d xdot[rows[r]] / d (direction dirs[c]) by the complex step at real X, U, P: one real
    pass, then per direction a complex pass that recomputes only what depends on its input.\"\"\"
    n = X.shape[0]
    W = np.empty(NW)
    Wi = np.empty(NWI, np.int64)
    LI = np.empty(NL, np.int64)
    fr_ = np.zeros(n)
    st = point(X, U, P, cfg, fr_, fv, iv, np.empty(NA), LI, np.empty(NL), np.empty(NT), W, Wi, -1, True)
    if st != 0:
        return st
    if not _finite(fr_, n):
        return 3
    A = np.empty(NA, np.complex128)
    LD = np.empty(NL, np.complex128)
    T = np.empty(NT, np.complex128)
    xc = np.empty(n, np.complex128)
    uc = np.empty(U.shape[0], np.complex128)
    pc = np.empty(P.shape[0], np.complex128)
    fc = np.zeros(n, np.complex128)
    for k in range(n):
        xc[k] = X[k]
    for k in range(U.shape[0]):
        uc[k] = U[k]
    for k in range(P.shape[0]):
        pc[k] = P[k]
    for c in range(dirs.shape[0]):
        j = dirs[c]
        b = _bit(j)
        if ((USED >> b) & 1) == 0:
            for r in range(rows.shape[0]):
                out[r, c] = 0.0
            continue
        if j < 100:
            xc[j] = complex(X[j], H)
        elif j < 200:
            uc[j - 100] = complex(U[j - 100], H)
        else:
            pc[j - 200] = complex(P[j - 200], H)
        point(xc, uc, pc, cfg, fc, fv, iv, A, LI, LD, T, W, Wi, 1 << b, False)
        if j < 100:
            xc[j] = X[j]
        elif j < 200:
            uc[j - 100] = U[j - 100]
        else:
            pc[j - 200] = P[j - 200]
        if not _finite(fc, n):
            return 3
        for r in range(rows.shape[0]):
            out[r, c] = fc[rows[r]].imag / H
    return 0


@njit(_SIG_JAC, cache=True)
def jac(X, U, P, dirs, rows, out, fv, iv):
    \"\"\"out[r, c] = d xdot[rows[r]] / d (direction dirs[c]) at the 12 or 13 states X. A direction d < 100 is
    the state X[d], 100 + k the control U[k], 200 + k the parameter P[k].\"\"\"
    n = X.shape[0]
    if (n != 12 and n != 13) or U.shape[0] != NU or P.shape[0] != NP or out.shape[1] < dirs.shape[0] \\
            or out.shape[0] < rows.shape[0]:
        return 9
    for c in range(dirs.shape[0]):
        if dirs[c] < 100 and dirs[c] >= n:
            return 9
    return _jac(X, U, P, 1 if n == 13 else 0, dirs, rows, out, fv, iv)


@njit(_SIG_JR, cache=True)
def jr(x, par, X0, U0, P0, imap, dirs, out, fv, iv):
    \"\"\"out[r, c] = d (derivative of x[r]) / d (direction dirs[c]) for the states x of a declared order (imap
    as fr's; a direction d < 100 the entry X[d] of the expanded state).\"\"\"
    nx = imap[2]
    n = X0.shape[0]
    if n != NX or U0.shape[0] != NU or P0.shape[0] != NP or x.shape[0] != nx or out.shape[0] < nx \\
            or out.shape[1] < dirs.shape[0] or imap.shape[0] < 3 + nx or (imap[1] >= 0 and par.shape[0] < 1):
        return 9
    X = np.empty(n)
    U = np.empty(NU)
    P = np.empty(NP)
    _expand(x, par, X0, U0, P0, imap, X, U, P)
    return _jac(X, U, P, imap[0], dirs, imap[3:3 + nx], out, fv, iv)


"""


class Unsupported(Exception):
    """A feature of the definition this compiler does not generate code for (the Python path serves it)."""


def _num(x) -> float:
    """A finite real constant of the definition (complex or non-finite ones are not compiled)."""
    if isinstance(x, bool) or not isinstance(x, (int, float, np.floating, np.integer)):
        raise Unsupported(f"a constant that is not a real number ({x!r})")
    v = float(x)
    if not np.isfinite(v):
        raise Unsupported(f"a constant that is not finite ({x!r})")
    return v


def _check_fields(obj, kind: str) -> None:
    """Unsupported when `obj` is not the dataclass this compiler knows or sets a field it does not know."""
    want = _EXPECTED_TYPES.get(kind)
    if want is not None and not isinstance(obj, want):
        raise Unsupported(f"{kind} of another type ({type(obj).__name__})")
    if not dataclasses.is_dataclass(obj):
        raise Unsupported(f"{kind} is not a dataclass")
    for fl in dataclasses.fields(obj):
        if fl.name in _KNOWN_FIELDS[kind]:
            continue
        v = getattr(obj, fl.name)
        if v is None or v is False or (isinstance(v, (int, float)) and v == 0) or \
                (hasattr(v, "__len__") and len(v) == 0):
            continue
        raise Unsupported(f"{kind}.{fl.name} (a feature the compiled path does not know)")


class _Gen:
    """Writes the source of `point` for one definition and packs the float data `fv` it reads."""

    def __init__(self, model):
        self.m = model
        self.d = model.d
        self.lines: list[str] = []
        self.indent = 1
        self.scalars: list[float] = []     # fv[0 : len(scalars)], then the tables
        self.blocks: list[np.ndarray] = []
        self.block_keys: dict = {}         # breakpoints bytes / table name -> offset (relative to the tables)
        self.scopes: list[dict] = [{}]     # expression -> local name, innermost last
        self.at_slots: dict = {}
        self.n_local = 0
        self.env: dict[str, str] = {}      # variable -> expression in the generated code
        self.table_info: dict = {}
        self.dep: dict[str, int] = {}      # local -> bit mask of the inputs it depends on
        self.nw = 0                        # float and int slots of the real pass's cache W, Wi
        self.nwi = 0
        self.used = 0                      # inputs read anywhere
        self.groups: list = []
        self.phys_slots: dict = {}
        self.pending_args: list = []
        self.locrec: list = []             # interval searches: [A slot, bp offset, n, low, high, mask]
        self.loc_deps: list = []
        self.tabrec: list = []             # lookups: [ndim, coef offset, n1, n2, k0, k1, k2, l0, l1, l2, mask]
        self.n_args = 0
        self.arg_deps: dict = {}

    # -------------------------------------------------------------- emission
    def emit(self, line: str) -> None:
        """One line of `point`; an assignment `a, b = ...` adds the inputs its right side depends on to the
        dependencies of a and b (a union over every assignment: conservative across branches)."""
        self.lines.append("    " * self.indent + line)
        m = _ASSIGN.match(line)
        if m:
            dep = self.deps(m.group(2))
            for target in m.group(1).split(","):
                target = target.strip()
                self.dep[target] = self.dep.get(target, 0) | dep

    def deps(self, expr: str) -> int:
        """Bit mask of the inputs (X, U, P entries) an expression of the generated code depends on."""
        out = 0
        for tok in _IDENT.findall(expr):
            out |= self.dep.get(tok, 0)
        return out

    def mask(self, expr: str) -> str:
        """The literal mask that gates a cached computation depending on `expr` (always in the real pass)."""
        return str(self.deps(expr) | ALWAYS)

    def cached(self, expr_deps: str, compute, names: list[tuple[str, str]]) -> None:
        """Emit `compute()` (assigning `names`, each (local, 'f' or 'i')) in the real pass and in the
        complex passes whose direction it depends on; the other passes read the real pass's values."""
        slots = []
        for _, kind in names:
            if kind == "i":
                slots.append(f"Wi[{self.nwi}]")
                self.nwi += 1
            else:
                slots.append(f"W[{self.nw}]")
                self.nw += 1
        self.emit(f"if dm & {self.mask(expr_deps)}:")
        self.push(scope=False)
        compute()
        self.emit("if store:")
        for (n, kind), slot in zip(names, slots):
            self.emit(f"    {slot} = {n}" + ("" if kind == "i" else ".real"))
        self.pop(scope=False)
        self.emit("else:")
        for (n, _), slot in zip(names, slots):
            self.emit(f"    {n} = {slot}")

    def const(self, value) -> str:
        """A constant of the build-up, written into the source (a float literal: exact by repr)."""
        v = _num(value)
        return f"({v!r})" if v < 0 or repr(v).startswith("-") else repr(v)

    def phys(self, name: str, value) -> str:
        """The fv slot of a physical constant (mass, inertia, geometry, c.g. reference, rounded constants):
        read at run time, so that a change of these (an override of mass or inertia, say) reuses the
        compiled kernel."""
        if name not in self.phys_slots:
            self.scalars.append(_num(value))
            self.phys_slots[name] = f"fv[{len(self.scalars) - 1}]"
        return self.phys_slots[name]

    def local(self, expr: str, prefix: str = "l") -> str:
        for sc in reversed(self.scopes):
            if expr in sc:
                return sc[expr]
        self.n_local += 1
        name = f"{prefix}{self.n_local}"
        self.emit(f"{name} = {expr}")
        self.scopes[-1][expr] = name
        return name

    def push(self, scope: bool = True) -> None:
        if scope:
            self.scopes.append({})
        self.indent += 1

    def pop(self, scope: bool = True) -> None:
        if scope:
            self.scopes.pop()
        self.indent -= 1

    def block(self, key, arr: np.ndarray) -> int:
        """Offset (from TB) of a packed float block (breakpoints or coefficients), each distinct one once."""
        if key not in self.block_keys:
            self.block_keys[key] = sum(b.size for b in self.blocks)
            self.blocks.append(np.ascontiguousarray(arr, dtype=float).ravel())
        return self.block_keys[key]

    # -------------------------------------------------------------- tables
    # A lookup is a record of the table program `iv` (evaluated by `_stage`, not written out as code): the
    # statements of a group (a derived variable, the coefficients, a branch of the engine) are written
    # first, the lookups they name collected; then the group's table arguments are stored in A and one
    # `_stage` call evaluates its new interval searches and lookups, ahead of the statements.
    def begin_group(self) -> None:
        self.groups.append((self.lines, len(self.locrec), len(self.tabrec)))
        self.lines = []
        self.scopes.append({})
        self.pending_args.append([])

    def end_group(self) -> None:
        body = self.lines
        self.lines, l0, k0 = self.groups.pop()
        for j, expr in self.pending_args.pop():
            self.emit(f"A[{j}] = {expr}")
        l1, k1 = len(self.locrec), len(self.tabrec)
        if k1 > k0 or l1 > l0:
            self.emit(f"st = st | _stage(fv, iv, A, LI, LD, T, W, Wi, dm, store, {l0}, {l1}, {k0}, {k1})")
        self.lines.extend(body)
        # the group's lookups stay visible to later groups of the enclosing scope
        inner = self.scopes.pop()
        self.scopes[-1].update(inner)

    def table(self, name: str):
        info = self.table_info.get(name)
        if info is not None:
            return info
        t = self.d.tables.get(name)
        if t is None:
            raise Unsupported(f"table {name!r} is not defined")
        if t.ndim < 1 or t.ndim > MAX_AXES:
            raise Unsupported(f"table {name!r} has {t.ndim} axes (compiled: 1 to {MAX_AXES})")
        c = np.asarray(t.c, dtype=float)
        if c.ndim != 2 * t.ndim or not np.all(np.isfinite(c)):
            raise Unsupported(f"table {name!r}: coefficients of an unexpected shape")
        nd = t.ndim
        ks = [c.shape[2 * k] for k in range(nd)]
        ms = [c.shape[2 * k + 1] for k in range(nd)]
        for k in range(nd):
            if ms[k] != t.axes[k].size - 1 or t.axes[k].size < 2:
                raise Unsupported(f"table {name!r}: {ms[k]} intervals on {t.axes[k].size} breakpoints")
            if t.extrapolate[k] not in ("none", "linear", "above", "below"):
                raise Unsupported(f"table {name!r}: extrapolation {t.extrapolate[k]!r}")
        # (K0, m0, K1, m1, ...) -> (m0, m1, ..., K0, K1, ...): the coefficients of one cell contiguous
        perm = [2 * k + 1 for k in range(nd)] + [2 * k for k in range(nd)]
        coef = self.block(("coef", name), np.transpose(c, perm))
        bps = [self.block(("bp", t.axes[k].tobytes()), t.axes[k]) for k in range(nd)]
        info = (t, ks, ms, coef, bps)
        self.table_info[name] = info
        return info

    def find(self, key):
        for sc in reversed(self.scopes):
            if key in sc:
                return sc[key]
        return None

    def arg_slot(self, expr: str) -> int:
        """The slot of A holding a table argument (stored ahead of the group's `_stage` call)."""
        key = ("arg", expr)
        j = self.find(key)
        if j is None:
            j = self.n_args
            self.n_args += 1
            self.pending_args[-1].append((j, expr))
            self.scopes[-1][key] = j
            self.arg_deps[j] = self.deps(expr)
        return j

    def locate(self, arg: str, name: str, k: int) -> int:
        """The record of the interval search of `arg` on axis k of table `name` (with its range check)."""
        t, _, _, _, bps = self.table(name)
        n = t.axes[k].size
        ext = t.extrapolate[k]
        low, high = int(ext not in ("linear", "below")), int(ext not in ("linear", "above"))
        key = ("loc", arg, bps[k], low, high)
        rec = self.find(key)
        if rec is None:
            j = self.arg_slot(arg)
            rec = len(self.locrec)
            self.locrec.append([j, bps[k], n, low, high, self.arg_deps[j] | ALWAYS])
            self.loc_deps.append(self.arg_deps[j])
            self.scopes[-1][key] = rec
        return rec

    def lookup(self, name: str, args: list[str]) -> str:
        """`T[k]`: table `name` at the argument expressions `args` (each distinct lookup once per scope)."""
        t, ks, ms, coef, _ = self.table(name)
        if len(args) != t.ndim:
            raise Unsupported(f"table {name!r} takes {t.ndim} arguments, given {len(args)}")
        key = ("lookup", name, tuple(args))
        got = self.find(key)
        if got is not None:
            return got
        locs = [self.locate(a, name, k) for k, a in enumerate(args)]
        dep = 0
        for lr in locs:
            dep |= self.loc_deps[lr]
        kk = len(self.tabrec)
        pad = lambda v: (v + [0, 0, 0])[:3]
        self.tabrec.append([t.ndim, coef] + pad(ms[1:])[:2] + pad(ks) + pad(locs) + [dep | ALWAYS])
        ref = f"T[{kk}]"
        self.dep[ref] = dep
        self.scopes[-1][key] = ref
        return ref

    def var(self, name: str) -> str:
        if name not in self.env:
            raise Unsupported(f"variable {name!r} is not one the compiled path knows")
        self.used |= self.deps(self.env[name])
        return self.env[name]

    def absolute(self, expr: str) -> str:
        return self.local(f"({expr} if {expr}.real >= 0 else -{expr})", "a")

    def term_lookup(self, name: str, at: dict) -> str:
        """`FlightModel._lookup`: each axis variable from `at` when given there (a constant), abs() applied."""
        t = self.d.tables.get(name)
        if t is None:
            raise Unsupported(f"table {name!r} is not defined")
        args = []
        for v in t.variables:
            absolute = v.startswith("abs(")
            var = v[4:-1] if absolute else v
            if var in at:
                key = ("at", _num(at[var]))
                if key not in self.at_slots:
                    self.at_slots[key] = self.const(at[var])
                e = self.at_slots[key]
            else:
                e = self.var(var)
            args.append(f"({e} if {e}.real >= 0 else -{e})" if absolute else e)
        return self.lookup(name, args)

    def term(self, t) -> str:
        """The expression of one term (`FlightModel._term`): constant x table x multipliers, left to right."""
        _check_fields(t, "Term")
        e = self.const(t.constant)
        if t.table is not None:
            e = f"({e} * {self.term_lookup(t.table, t.at)})"
        for m in t.times:
            _check_fields(m, "Multiplier")
            if m.func is None:
                e = f"({e} * ({self.var(m.var)} * {self.const(m.scale)}))"
            elif m.func == "ratio":
                e = f"({e} * _div({self.var(m.var)}, {self.var(m.den)}))"
            elif m.func == "sign":
                x = self.var(m.var)
                e = f"({e} * {self.local(f'(1.0 if {x}.real >= 0 else -1.0)', 's')})"
            elif m.func == "abs":
                e = f"({e} * {self.absolute(self.var(m.var))})"
            elif m.func == "table":
                e = f"({e} * {self.term_lookup(m.var, t.at)})"
            else:
                raise Unsupported(f"multiplier function {m.func!r}")
        return e

    def add_terms(self, v: str, terms) -> None:
        """v = v + term, for each term, inside an open group. A term switched by a parameter (`when`) counts
        only where that is non-zero: it is a group of its own under that condition, so that its tables are
        looked up only then; a switched-on term whose table is missing sets a status (the Python path then
        names the missing file)."""
        for t in terms:
            when = getattr(t, "when", None)
            if when is None:
                self.emit(f"{v} = {v} + {self.term(t)}")
                continue
            w = self.var(when)
            names = [t.table] + [m.var for m in t.times if m.func == "table"]
            if any(n is not None and n not in self.d.tables for n in names):
                self.emit(f"if {w}.real != 0:")
                self.emit("    st = st | 4")
                continue
            self.end_group()
            self.emit(f"if {w}.real != 0:")
            self.push()
            self.begin_group()
            self.emit(f"{v} = {v} + {self.term(t)}")
            self.end_group()
            self.pop()
            self.begin_group()

    # -------------------------------------------------------------- the whole right-hand side
    def generate(self) -> str:
        d, m = self.d, self.m
        _check_fields(d, "Definition")
        _check_fields(d.engine, "EngineSpec")
        for ct in d.controls.values():
            _check_fields(ct, "Control")
        if tuple(STATES) != KNOWN_STATES:
            raise Unsupported(f"states {STATES} (compiled: {KNOWN_STATES})")
        if d.force_axes not in ("body", "stability", "wind"):
            raise Unsupported(f"force axes {d.force_axes!r}")
        if d.engine.model not in ("thrust", "stevens-lewis"):
            raise Unsupported(f"engine model {d.engine.model!r}")
        if d.atmosphere not in ("stevens-lewis-f16", "isa"):
            raise Unsupported(f"atmosphere {d.atmosphere!r}")
        if m.rounded is not None and set(m.rounded) - {"inverse_mass"} - {f"c{i}" for i in range(1, 10)}:
            raise Unsupported("rounded constants beyond c1 ... c9 and inverse_mass")
        cnames, pnames = list(m.control_names), list(d.parameters)
        nu = len(cnames)
        extras = list(d.states)
        self.nx = nx = 13 + len(extras)
        if nx + nu + len(pnames) > OVERFLOW:
            raise Unsupported("more states, controls and parameters than the dependency masks hold")
        for i, s in enumerate(KNOWN_STATES[:12]):
            self.env[s] = f"v_{s}"
            self.emit(f"v_{s} = X[{i}]")
            self.dep[f"v_{s}"] = 1 << i
        for i, c in enumerate(cnames):
            self.env[c] = f"u_{c}"
            self.emit(f"u_{c} = U[{i}]")
            self.dep[f"u_{c}"] = 1 << min(nx + i, OVERFLOW)
        for i, p in enumerate(pnames):
            self.env[p] = f"p_{p}"
            self.emit(f"p_{p} = P[{i}]")
            self.dep[f"p_{p}"] = 1 << min(nx + nu + i, OVERFLOW)
        self.pilot = dict(self.env)        # the controls as the pilot sets them (before `replaces`)
        # the extra states: X[13 + k] where carried (cfg bit 1 + k), else absent (0)
        for k, s in enumerate(extras):
            _check_fields(d.states[s], "StateSpec")
            self.emit(f"if cfg & {2 << k}:")
            self.emit(f"    x_{s} = X[{13 + k}]")
            self.emit("else:")
            self.emit(f"    x_{s} = 0.0 * v_V")
            self.dep[f"x_{s}"] = 1 << (13 + k)
            self.env[s] = f"x_{s}"
        self.emit("st = 0")
        lag = d.engine.model == "stevens-lewis"
        if lag and d.engine.control not in self.env:
            raise Unsupported("the engine control is not a control")
        # power: the state, or (order 12) its commanded value
        self.emit("if cfg & 1:")
        self.emit("    v_power = X[12]")
        self.dep["v_power"] = 1 << 12
        self.emit("else:")
        self.indent += 1
        if lag:
            self.commanded_power("v_power", self.env[d.engine.control])
        else:
            self.emit("v_power = 0.0")
        self.indent -= 1
        self.env["power"] = "v_power"
        # the environment: atmosphere range, airspeed, atmosphere, derived quantities
        lo, hi = m.h_range
        if lo is not None:
            self.emit(f"if v_h.real < {self.const(lo)}:")
            self.emit("    st = 2")
        if hi is not None:
            self.emit(f"if v_h.real > {self.const(hi)}:")
            self.emit("    st = 2")
        self.emit("if v_V.real <= 0:")
        self.emit("    st = 2")
        self.cached("v_h", lambda: self.atmosphere(d.atmosphere), [("rho", "f"), ("a_sound", "f"), ("ps", "f")])
        self.emit("e_mach = _div(v_V, a_sound)")
        self.emit("e_qbar = 0.5 * rho * v_V * v_V")
        self.emit("e_ps = ps")
        self.emit(f"e_phat = _div(v_p * {self.phys('b', d.b)}, 2 * v_V)")
        self.emit(f"e_qhat = _div(v_q * {self.phys('cbar', d.cbar)}, 2 * v_V)")
        self.emit(f"e_rhat = _div(v_r * {self.phys('b', d.b)}, 2 * v_V)")
        for k in ENV_DERIVED:
            self.env[k] = f"e_{k}"
        # the extra states' inputs (they see the pilot's controls), then the states replace the controls
        for k, s in enumerate(extras):
            st = d.states[s]
            self.emit(f"if cfg & {2 << k}:")
            self.push()
            self.begin_group()
            self.emit(f"i_{s} = 0")
            self.add_terms(f"i_{s}", st.input)
            self.end_group()
            self.emit(f"i_{s} = i_{s} * {self.const(st.to_si)}")
            self.pop()
            self.emit("else:")
            self.emit(f"    i_{s} = 0.0 * v_V")
        for k, s in enumerate(extras):
            c = d.states[s].replaces
            if c is None:
                continue
            if c not in cnames:
                raise Unsupported(f"extra state {s!r} replaces {c!r}, not a control")
            self.emit(f"r_{c} = {self.env[c]}")
            self.emit(f"if cfg & {2 << k}:")
            self.emit(f"    r_{c} = x_{s}")
            self.env[c] = f"r_{c}"
        for dv in d.derived.values():
            _check_fields(dv, "DerivedSpec")
            tot = f"g_{dv.name}"
            self.begin_group()
            self.emit(f"{tot} = 0")
            self.add_terms(tot, dv.terms)
            self.end_group()
            self.emit(f"{tot} = {tot} * {self.const(dv.to_si)}")
            dlo, dhi = dv.limit
            first = True
            if dlo is not None:
                c = self.const(dlo)
                self.emit(f"if {tot}.real < {c}:")
                self.emit(f"    {tot} = {c} + 0.0 * {tot}")
                first = False
            if dhi is not None:
                c = self.const(dhi)
                self.emit(f"{'if' if first else 'elif'} {tot}.real > {c}:")
                self.emit(f"    {tot} = {c} + 0.0 * {tot}")
            self.env[dv.name] = tot
        # the coefficients (`FlightModel.coefficients`)
        # the force coefficients (`FlightModel.force_coefficients`): the terms free of alpha-dot, then those
        # linear in it per rad/s of alpha-dot; the moment coefficients follow the alpha equation (`equations`)
        need = {"body": ("CX", "CY", "CZ"), "stability": ("CD", "CY", "CL"), "wind": ("CD", "CY", "CL")}
        for k in need[d.force_axes] + ("Cl", "Cm", "Cn"):
            if k not in d.coefficients:
                raise Unsupported(f"coefficient {k} missing")
        for cname in d.coefficients:
            if cname not in FORCES and cname not in ("Cl", "Cm", "Cn"):
                raise Unsupported(f"coefficient {cname!r}")
        has_ad = lambda t: any(mu.var in ALPHADOT for mu in t.times)
        forces = [c for c in d.coefficients if c in FORCES]
        if set(forces) != set(need[d.force_axes]):
            raise Unsupported(f"force coefficients {forces} with axes {d.force_axes!r}")
        self.alphadot_forces = any(has_ad(t) for c in forces for t in d.coefficients[c])
        self.begin_group()
        for cname in forces:
            self.emit(f"c_{cname} = 0.0")
            self.add_terms(f"c_{cname}", [t for t in d.coefficients[cname] if not has_ad(t)])
        if self.alphadot_forces:
            self.emit(f"adh_one = _div({self.phys('cbar', d.cbar)}, 2 * v_V)")
            self.env["alphadot"], self.env["alphadot_hat"] = "1.0", "adh_one"
            for cname in forces:
                self.emit(f"a_{cname} = 0.0")
                self.add_terms(f"a_{cname}", [t for t in d.coefficients[cname] if has_ad(t)])
            del self.env["alphadot"], self.env["alphadot_hat"]
        self.end_group()
        if d.force_axes != "body":
            self.emit("sca, ssa = _cos(v_alpha), _sin(v_alpha)")
            if d.force_axes == "wind":
                self.emit("scb, ssb = _cos(v_beta), _sin(v_beta)")
            for pre in ("c", "a") if self.alphadot_forces else ("c",):
                CD, CL, CY = f"{pre}_CD", f"{pre}_CL", f"{pre}_CY"
                if d.force_axes == "stability":
                    self.emit(f"{pre}_CX = -{CD} * sca + {CL} * ssa")
                    self.emit(f"{pre}_CZ = -{CD} * ssa - {CL} * sca")
                else:
                    self.emit(f"{pre}_CX = -{CD} * sca * scb + {CL} * ssa")
                    self.emit(f"{pre}_CY = {CY} - {CD} * ssb")
                    self.emit(f"{pre}_CZ = -{CD} * ssa * scb - {CL} * sca")
        if d.cg_parameter not in pnames:
            raise Unsupported("the c.g. parameter is not a parameter")
        self.engine_thrust()
        self.equations()
        for s in ("V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "h", "power"):
            self.used |= self.deps(f"v_{s}")
        for s in extras:
            self.used |= self.deps(f"x_{s}")
        for k in (d.engine.control, d.cg_parameter):
            self.used |= self.deps(self.env[k])
        body = "\n".join(self.lines)
        sig = "def point(X, U, P, cfg, out, fv, iv, A, LI, LD, T, W, Wi, dm, store):"
        doc = ('    """x-dot of the states X (the power X[12] carried where cfg & 1, the extra state k X[13 + k] '
               'where cfg & 2 << k)\n    at controls U and parameters P into out; returns a status '
               '(0: computed).\n\n    dm = -1: the real pass (store: keep its cached values in W, Wi); else the '
               'complex pass of\n    the input bit dm, which recomputes only what depends on that input."""')
        return (f"# generated by f4bif.aircraft.compiled ({GENERATOR}) for the structure of aircraft "
                f"{d.name!r}; do not edit\n"
                "import math\n\nimport numpy as np\nfrom numba import njit, types\n"
                "from numba.extending import overload\n\nH = 1e-30\n"
                "_F, _C, _I = types.float64[::1], types.complex128[::1], types.int64[::1]\n"
                f"TB = {len(self.scalars)}\nNA = {max(self.n_args, 1)}\nNL = {max(len(self.locrec), 1)}\n"
                f"NT = {max(len(self.tabrec), 1)}\nOWL = {self.nw}\nOWT = {self.nw + len(self.locrec)}\n"
                f"NW = {max(self.nw + len(self.locrec) + len(self.tabrec), 1)}\n"
                f"OWI = {self.nwi}\nNWI = {max(self.nwi + len(self.locrec), 1)}\nNU = {nu}\nNP = {len(pnames)}\n"
                f"NX = {nx}\n"
                f"LOC0 = 0\nTAB0 = {6 * len(self.locrec)}\n"
                f"OVERFLOW = {OVERFLOW}\nUSED = {self.used}\n\n"
                f"{_HELPERS}\n\n@njit([types.int64(D, D, D, types.int64, D, _F, _I, D, _I, D, D, _F, _I, types.int64, types.boolean)\n"
                f"       for D in (_F, _C)], cache=True, error_model='numpy')\n{sig}\n{doc}\n{body}\n    return st\n\n{_ENTRIES}")

    def commanded_power(self, target: str, throttle: str) -> None:
        """`Engine.commanded_power`."""
        g = self.d.engine.gearing
        self.emit(f"if {throttle}.real <= {self.const(g['break'])}:")
        self.emit(f"    {target} = {self.const(g['slope_low'])} * {throttle}")
        self.emit("else:")
        self.emit(f"    {target} = {self.const(g['slope_high'])} * {throttle} + {self.const(g['offset_high'])}")

    def atmosphere(self, name: str) -> None:
        """rho, a_sound, ps of `aircraft.atmosphere` at v_h (the same operations)."""
        fn, _ = _atm.ATMOSPHERES[name]
        try:
            src = inspect.getsource(fn)
        except (OSError, TypeError):
            raise Unsupported(f"atmosphere {name!r} (its source cannot be read)") from None
        if hashlib.sha256(src.encode("utf-8")).hexdigest()[:16] != _ATMOSPHERE_SOURCES.get(name):
            raise Unsupported(f"atmosphere {name!r} (changed since the compiled formula was written)")
        if name == "stevens-lewis-f16" and fn is _atm.stevens_lewis_f16:
            ft, sl, lb = repr(_atm.FT), repr(_atm.SLUG_FT3), repr(_atm.LBF_FT2)
            self.emit(f"hf = v_h / {ft}")
            self.emit("tfac = 1.0 - 0.703e-5 * hf")
            self.emit("if hf.real >= 35000.0:")
            self.emit("    temp = 390.0 + 0.0 * hf")
            self.emit("else:")
            self.emit("    temp = 519.0 * tfac")
            self.emit(f"rho = 2.377e-3 * _pow(tfac, 4.14) * {sl}")
            self.emit(f"a_sound = _sqrt(1.4 * 1716.3 * temp) * {ft}")
            self.emit(f"ps = 1715.0 * 2.377e-3 * _pow(tfac, 4.14) * temp * {lb}")
        elif name == "isa" and fn is _atm.isa:
            r0, tp = repr(float(_atm.R_EARTH)), repr(float(_atm.TROPOPAUSE))
            self.emit(f"g0, R, T0, p0, L = {float(_atm.G0)!r}, {float(_atm.R_AIR)!r}, {float(_atm.T0)!r}, "
                      f"{float(_atm.P0)!r}, {float(_atm.LAPSE)!r}")
            self.emit(f"Hg = _div({r0} * v_h, {r0} + v_h)")
            self.emit(f"if Hg.real <= {tp}:")
            self.emit("    Tk = T0 - L * Hg")
            self.emit("    ps = p0 * _pow(Tk / T0, g0 / (R * L))")
            self.emit("else:")
            self.emit(f"    T11 = T0 - L * {tp}")
            self.emit("    p11 = p0 * _pow(T11 / T0, g0 / (R * L))")
            self.emit("    Tk = T11 + 0.0 * Hg")
            self.emit(f"    ps = p11 * _exp(-g0 * (Hg - {tp}) / (R * T11))")
            self.emit("rho = _div(ps, R * Tk)")
            self.emit("a_sound = _sqrt(1.4 * R * Tk)")
        else:
            raise Unsupported(f"atmosphere {name!r}")

    def engine_thrust(self) -> None:
        """thrust (`Engine.thrust`) into `thrust`."""
        e = self.d.engine
        if e.model == "thrust":
            self.emit(f"thrust = {self.var(e.control)}")
            return
        for k in ("idle", "military", "maximum"):
            if self.d.tables[e.tables[k]].ndim != 2:
                raise Unsupported(f"engine table {e.tables[k]!r} is not a table of (h, mach)")
        mil = self.const(e.lag["military"])
        self.begin_group()
        idle = self.lookup(e.tables["idle"], ["v_h", "e_mach"])
        tmil = self.lookup(e.tables["military"], ["v_h", "e_mach"])
        self.emit(f"thrust_idle = {idle}")
        self.emit(f"thrust_mil = {tmil}")
        self.end_group()
        self.emit(f"if v_power.real < {mil}:")
        self.emit(f"    thrust = thrust_idle + (thrust_mil - thrust_idle) * v_power / {mil}")
        self.emit("else:")
        self.push()
        self.begin_group()
        tmax = self.lookup(e.tables["maximum"], ["v_h", "e_mach"])
        self.emit(f"thrust = thrust_mil + ({tmax} - thrust_mil) * (v_power - {mil}) / (100.0 - {mil})")
        self.end_group()
        self.pop()

    def power_rate(self) -> None:
        """`Engine.power_rate` into `pdot_power`."""
        lag = self.d.engine.lag
        mil = self.const(lag["military"])
        pilot = self.pilot[self.d.engine.control]        # the power lag sees the pilot's throttle
        self.used |= self.deps(pilot)
        self.commanded_power("pcmd", pilot)

        def rtau(dp: str, target: str):
            self.emit(f"if ({dp}).real <= {self.const(lag['rtau_dp1'])}:")
            self.emit(f"    {target} = {self.const(lag['rtau_near'])} + 0.0 * ({dp})")
            self.emit(f"elif ({dp}).real >= {self.const(lag['rtau_dp2'])}:")
            self.emit(f"    {target} = {self.const(lag['rtau_far'])} + 0.0 * ({dp})")
            self.emit("else:")
            self.emit(f"    {target} = {self.const(lag['rtau_intercept'])} + {self.const(lag['rtau_slope'])} * ({dp})")

        self.emit(f"if pcmd.real >= {mil}:")
        self.indent += 1
        self.emit(f"if v_power.real >= {mil}:")
        self.emit(f"    p2, kr = pcmd, {self.const(lag['rate'])}")
        self.emit("else:")
        self.indent += 1
        self.emit(f"p2 = {self.const(lag['target_above'])}")
        rtau("p2 - v_power", "kr")
        self.indent -= 2
        self.emit("else:")
        self.indent += 1
        self.emit(f"if v_power.real >= {mil}:")
        self.emit(f"    p2, kr = {self.const(lag['target_below'])}, {self.const(lag['rate'])}")
        self.emit("else:")
        self.indent += 1
        self.emit("p2 = pcmd")
        rtau("pcmd - v_power", "kr")
        self.indent -= 2
        self.emit("pdot_power = kr * (p2 - v_power)")

    def equations(self) -> None:
        """The equations of motion of `FlightModel.rhs_python`, operation for operation."""
        d, m = self.d, self.m
        c = self.const
        rnd = m.rounded or {}
        c = self.phys
        mass, g = c("mass", d.mass), c("g", d.g)
        S, b, cbar = c("S", d.S), c("b", d.b), c("cbar", d.cbar)
        Ix, Iy, Iz, Ixz, G = c("Ixx", m.Ixx), c("Iyy", m.Iyy), c("Izz", m.Izz), c("Ixz", m.Ixz), c("gam", m.gam)
        he = c("he", d.engine.angular_momentum)
        inv_m = c("inverse_mass", rnd.get("inverse_mass", 0.0))
        cc = {k: c(k, rnd.get(k, 0.0)) for k in ("c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8", "c9")}
        E = self.emit
        rounded = c("rounded", 1.0 if m.rounded is not None else 0.0)
        E(f"qS = e_qbar * {S}")
        for cn, sn, v in (("ca", "sa", "v_alpha"), ("cb", "sb", "v_beta"), ("cph", "sph", "v_phi"),
                          ("cth", "sth", "v_theta"), ("cps", "sps", "v_psi")):
            def trig(cn=cn, sn=sn, v=v):
                E(f"{cn} = _cos({v})")
                E(f"{sn} = _sin({v})")
            self.cached(v, trig, [(cn, "f"), (sn, "f")])
        E("uu = v_V * ca * cb")
        E("vv = v_V * sb")
        E("ww = v_V * sa * cb")
        E(f"rounded = {rounded} != 0.0")
        E(f"rm = {inv_m} if rounded else 1.0 / {mass}")
        e = d.engine
        if m.vectored:
            dtv = self.var(e.deflection)
            E(f"Tx = thrust * _cos({dtv})")
            E(f"Tz = thrust * _sin({dtv})")
            E(f"udot = v_r * vv - v_q * ww - {g} * sth + (qS * c_CX + Tx) * rm")
            E(f"wdot = v_q * uu - v_p * vv + {g} * cth * cph + (qS * c_CZ + Tz) * rm")
        else:
            E("Tx, Tz = thrust, 0.0")
            E(f"udot = v_r * vv - v_q * ww - {g} * sth + (qS * c_CX + thrust) * rm")
            E(f"wdot = v_q * uu - v_p * vv + {g} * cth * cph + qS * c_CZ * rm")
        E(f"vdot = v_p * ww - v_r * uu + {g} * cth * sph + qS * c_CY * rm")
        E("uw2 = uu * uu + ww * ww")
        E("alphadot = _div(uu * wdot - ww * udot, uw2)")
        if self.alphadot_forces:
            # the alpha equation with the alpha-dot force terms: alphadot = alphadot0 + k alphadot, solved
            E("adu, adv, adw = qS * a_CX * rm, qS * a_CY * rm, qS * a_CZ * rm")
            E("alphadot = _div(alphadot, 1.0 - _div(uu * adw - ww * adu, uw2))")
            E("udot, vdot, wdot = udot + adu * alphadot, vdot + adv * alphadot, wdot + adw * alphadot")
            for k in ("CX", "CY", "CZ"):
                E(f"c_{k} = c_{k} + a_{k} * alphadot")
        E("Vdot = _div(uu * udot + vv * vdot + ww * wdot, v_V)")
        E("betadot = _div((v_V * vdot - vv * Vdot) * cb, uw2)")
        E("phidot = v_p + _div(sth, cth) * (v_q * sph + v_r * cph)")
        E("thetadot = v_q * cph - v_r * sph")
        E("psidot = _div(v_q * sph + v_r * cph, cth)")
        # the moment coefficients at that alpha-dot (`FlightModel.moment_coefficients`)
        E(f"adhat = _div(alphadot * {cbar}, 2 * v_V)")
        self.env["alphadot"], self.env["alphadot_hat"] = "alphadot", "adhat"
        self.begin_group()
        for cname, terms in d.coefficients.items():
            if cname in FORCES:
                continue
            E(f"c_{cname} = 0.0")
            self.add_terms(f"c_{cname}", terms)
        self.end_group()
        del self.env["alphadot"], self.env["alphadot_hat"]
        E(f"dxcg = {self.phys('cg_reference', d.cg_reference)} - {self.env[d.cg_parameter]}")
        E("c_Cm = c_Cm + c_CZ * dxcg")
        E(f"c_Cn = c_Cn - c_CY * dxcg * {cbar} / {b}")
        E(f"Lm = qS * {b} * c_Cl")
        E(f"Mm = qS * {cbar} * c_Cm")
        E(f"Nm = qS * {b} * c_Cn")
        if m.thrust_moment:
            # thrust (Tx, 0, Tz) acting at (x, 0, z) from the c.g.: pitching moment z Tx - x Tz
            E(f"Mm = Mm + {c('nozzle_z', e.nozzle_z)} * Tx - {c('nozzle_x', e.nozzle_x)} * Tz")
        for k, v in (("Ix", Ix), ("Iy", Iy), ("Iz", Iz), ("Ixz", Ixz), ("G", G), ("he", he)):
            E(f"{k} = {v}")
        E("Lp = Lm - (v_q * (Iz * v_r - Ixz * v_p) - v_r * Iy * v_q)")
        E("Mp = Mm - (v_r * (Ix * v_p - Ixz * v_r + he) - v_p * (Iz * v_r - Ixz * v_p))")
        E("Np = Nm - (v_p * Iy * v_q - v_q * (Ix * v_p - Ixz * v_r + he))")
        E("if rounded:")
        E(f"    pdot = ({cc['c1']} * v_r + {cc['c2']} * v_p + {cc['c4']} * he) * v_q + {cc['c3']} * Lm + {cc['c4']} * Nm")
        E(f"    qdot = ({cc['c5']} * v_p - {cc['c7']} * he) * v_r + {cc['c6']} * (v_r * v_r - v_p * v_p) + {cc['c7']} * Mm")
        E(f"    rdot = ({cc['c8']} * v_p - {cc['c2']} * v_r + {cc['c9']} * he) * v_q + {cc['c4']} * Lm + {cc['c9']} * Nm")
        E("else:")
        E("    pdot = (Iz * Lp + Ixz * Np) / G")
        E("    qdot = Mp / Iy")
        E("    rdot = (Ixz * Lp + Ix * Np) / G")
        E("ndot = uu * cth * cps + vv * (sph * sth * cps - cph * sps) + ww * (cph * sth * cps + sph * sps)")
        E("edot = uu * cth * sps + vv * (sph * sth * sps + cph * cps) + ww * (cph * sth * sps - sph * cps)")
        E("hdot = uu * sth - vv * sph * cth - ww * cph * cth")
        for i, v in enumerate(("Vdot", "alphadot", "betadot", "phidot", "thetadot", "psidot", "pdot", "qdot",
                               "rdot", "ndot", "edot", "hdot")):
            E(f"out[{i}] = {v}")
        E("if cfg & 1:")
        self.indent += 1
        if self.d.engine.model == "stevens-lewis":
            self.power_rate()
            E("out[12] = pdot_power")
        else:
            E("out[12] = 0.0 * v_V")
        self.indent -= 1
        # the extra states' lags x' = (input - x)/tau
        for k, s in enumerate(d.states):
            st = d.states[s]
            if st.tau_param is not None:
                if st.tau_param not in d.parameters:
                    raise Unsupported(f"extra state {s!r}: tau {st.tau_param!r} is not a parameter")
                tau = self.var(st.tau_param)
            else:
                tau = self.const(st.tau)
            E(f"if cfg & {2 << k}:")
            E(f"    out[{13 + k}] = _div(i_{s} - x_{s}, {tau})")


# ---------------------------------------------------------------------------------------------- loading
_MODULES: dict[str, object] = {}


def cache_dir() -> Path:
    """Where generated modules are written: $F4BIF_CACHE_DIR, else $NUMBA_CACHE_DIR/f4bif_aircraft, else
    $XDG_CACHE_HOME (or ~/.cache)/f4bif/aircraft."""
    if os.environ.get("F4BIF_CACHE_DIR"):
        return Path(os.environ["F4BIF_CACHE_DIR"])
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"]) / "f4bif_aircraft"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "f4bif" / "aircraft"


def _write_once(path: Path, text: str) -> bool:
    """Write `text` to `path` unless it is there already (never rewritten: numba's cache keys on the file's
    time stamp); False when the directory cannot be written."""
    if path.is_file():
        return True
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".gen-", suffix=".py")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        if path.is_file():
            os.unlink(tmp)
        else:
            os.replace(tmp, path)
        return True
    except OSError:
        return False


def _module_path(source: str) -> tuple[str, Path]:
    digest = hashlib.sha256(source.encode("utf-8")).hexdigest()[:24]
    name = f"f4bif_aircraft_{digest}"
    return name, cache_dir() / f"{name}.py"


def _in_process(source: str) -> bool:
    """Whether this process has loaded the kernel of `source`."""
    return _module_path(source)[0] in _MODULES


def compiled_before(source: str) -> bool:
    """Whether a process compiled and checked the kernel of `source` before (its numba cache serves it)."""
    return _module_path(source)[1].with_suffix(".ok").is_file()


def load_source(source: str):
    """The module of a generated source (imported once per process; its functions compiled at import, or
    loaded from numba's cache)."""
    name, path = _module_path(source)
    mod = _MODULES.get(name)
    if mod is not None:
        return mod
    if not _write_once(path, source):
        path = Path(tempfile.mkdtemp(prefix="f4bif-aircraft-")) / f"{name}.py"
        path.write_text(source, encoding="utf-8")
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _MODULES[name] = mod
    return mod


def _mark_checked(source: str) -> None:
    _, path = _module_path(source)
    try:
        if path.is_file() and not path.with_suffix(".ok").is_file():
            path.with_suffix(".ok").write_text(GENERATOR + "\n", encoding="utf-8")
    except OSError:
        pass


def generate(model) -> tuple[str, np.ndarray, np.ndarray]:
    """(source, fv, iv) of a `FlightModel`'s definition: the source of its kernel, its float data and its
    table program; raises `Unsupported`."""
    g = _Gen(model)
    src = g.generate()
    fv = np.concatenate([np.asarray(g.scalars, dtype=float)] + g.blocks)
    iv = np.array([v for rec in g.locrec + g.tabrec for v in rec] or [0], dtype=np.int64)
    return src, np.ascontiguousarray(fv), iv


# Python evaluations before a kernel compiled by an earlier process is loaded (importing numba and loading
# the kernel from numba's cache take about half a second: a single evaluation is quicker in Python)
LOAD_AFTER = 20


def compile_after() -> int:
    """Python evaluations of a model before its kernel is compiled, where no process compiled it before
    ($F4BIF_COMPILE_AFTER, default 400; 0: at once): a definition evaluated a few times (a check, a test
    of a variant) never pays the compilation."""
    try:
        return max(0, int(os.environ.get("F4BIF_COMPILE_AFTER", "400")))
    except ValueError:
        return 400


def build(model):
    """(CompiledAircraft, note) for a `FlightModel`, or (None, why not): numba missing, a feature of the
    definition the compiler does not know, or a kernel that disagrees with the Python path. A kernel
    compiled and checked before (by this process, or by an earlier one whose numba cache serves it) is
    loaded once the model has been evaluated `LOAD_AFTER` times (at once when this process has it), a new
    one once it has been evaluated `compile_after()` times; until then, and if it fails its check, the
    Python path serves."""
    if importlib.util.find_spec("numba") is None:      # (numba itself is imported with a kernel's module)
        return None, "numba is not installed"
    try:
        src, fv, iv = generate(model)
    except Unsupported as err:
        return None, f"not compiled: {err}"
    ca = CompiledAircraft(model, fv, iv, src)
    if _in_process(src):
        ca.threshold = 0
    elif compiled_before(src):
        ca.threshold = min(LOAD_AFTER, compile_after())
        ca.note = "compiled before, loaded on use"
    else:
        ca.threshold = compile_after()
    if ca.threshold == 0 and not ca.ensure():
        return None, ca.note
    return ca, ca.note


def _as_vector(values, dtype) -> np.ndarray | None:
    """A 1-D C-contiguous array of float64 or complex128, or None for input the kernels do not take."""
    a = np.asarray(values)
    if a.ndim != 1 or a.dtype.kind not in "fciub":
        return None
    return np.ascontiguousarray(a, dtype=dtype)


_F8 = np.dtype(np.float64)
_C16 = np.dtype(np.complex128)


class CompiledAircraft:
    """The compiled f and Jacobians of one `FlightModel` (definition, constants) with vectors: x (12 or 13
    states, `STATES` order), u (the controls, `FlightModel.control_names` order), p (the parameters,
    `Definition.parameters` order), SI. Outside the tables (and wherever the kernel sets a status) each
    call takes the Python path, which raises exactly as `FlightModel.rhs_python` does."""

    def __init__(self, model, fv: np.ndarray, iv: np.ndarray, source: str):
        self.model = model
        self.mod = None              # the generated module, once compiled (or loaded from numba's cache)
        self.failed = None           # why the kernel is not used, when it failed its check
        self.calls = 0               # Python evaluations before the kernel is compiled
        self.threshold = 0           # ... and how many of them before it is (set by `build`)
        self.note = "compiled on first use"
        self.fv = fv
        self.iv = iv
        self.source = source
        self.digest = hashlib.sha256(source.encode("utf-8")).hexdigest()[:24]
        self.control_names = tuple(model.control_names)
        self.param_names = tuple(model.d.parameters)
        self.nu, self.np = len(self.control_names), len(self.param_names)
        self._dirs = {n: np.arange(n, dtype=np.int64) for n in (12, 13)}
        self._udirs = 100 + np.arange(self.nu, dtype=np.int64)
        self._pdirs = 200 + np.arange(self.np, dtype=np.int64)
        self._f = self._jac = self._fr = self._jr = None
        self.nx = 13 + len(model.d.states)
        self._orders = {}            # declared order -> (names, xmap, cfg, X0) or None (the Python path)
        self._fast_orders = {}       # declared order -> (n, imap, X0, complex X0) of `f_order`

    # -------------------------------------------------------------- declared orders
    def order_map(self, order: int):
        """(names, xmap, cfg, X0) of a declared order: its states, their places in the kernel's state vector
        (the 13 states, then the extra states), the kernel's cfg, and that vector with the held values of
        `FlightModel.held_values(order)`; None where the kernel does not serve the order (an extra state's
        input naming an extra state the order does not carry)."""
        if order in self._orders:
            return self._orders[order]
        m, d = self.model, self.model.d
        extras = list(d.states)
        names = m.state_names(order)
        xmap, cfg, ok = [], 0, True
        for n in names:
            if n in STATES:
                xmap.append(STATES.index(n))
                cfg |= 1 if n == "power" else 0
            elif n in extras:
                xmap.append(13 + extras.index(n))
                cfg |= 2 << extras.index(n)
            else:
                ok = False
        carried = {n for n in names if n in extras}
        for s in carried:
            if any(_term_names(t, d.tables) & (set(extras) - carried) for t in d.states[s].input):
                ok = False
        out = None
        if ok:
            out = (tuple(names), np.array(xmap, dtype=np.int64), cfg, self.template(m.held_values(order)))
        self._orders[order] = out
        return out

    def template(self, vals: dict) -> np.ndarray:
        """The kernel's state vector (13 + extra states) with the values `vals` (state name -> SI), 0 elsewhere."""
        X0 = np.zeros(self.nx)
        for k, v in vals.items():
            if k in STATES:
                X0[STATES.index(k)] = v
        return X0

    def _imap(self, xmap, free: int = -1) -> np.ndarray:
        return np.array([0, free, xmap.size, *xmap], dtype=np.int64)

    def rhs_order(self, order: int, x, controls: dict, params: dict | None):
        """`FlightModel.rhs(x, controls, params, order)` at a declared order through the kernel; None where it
        does not serve (the caller then takes the Python path)."""
        om = self.order_map(order)
        if om is None:
            return None
        if self.mod is None and not self._tick():
            return None
        names, xmap, cfg, X0 = om
        pn = self.param_names
        if params is None or len(params) != len(pn) or not all(k in params for k in pn):
            params = self.model.params(params)
        try:
            vals = [*x, *[controls[c] for c in self.control_names], *[params[k] for k in pn]]
        except (KeyError, TypeError):
            return None
        a = np.array(vals)
        kind = a.dtype.kind
        n = len(names)
        if a.ndim != 1 or kind not in "fciub" or a.size != n + self.nu + self.np:
            return None
        if a.dtype != _F8 and a.dtype != _C16:
            a = a.astype(_C16 if kind == "c" else _F8)
        imap = self._imap(xmap)
        imap[0] = cfg
        out = np.empty(n, a.dtype)
        if self._fr(a[:n], a[:1], X0.astype(a.dtype), a[n:n + self.nu], a[n + self.nu:], imap, out, self.fv,
                    self.iv):
            return None
        return out

    def f_order(self, order: int, x, u, p) -> np.ndarray:
        """x-dot of a declared order's states x (vectors as `f`'s; Python path where the kernel defers)."""
        om = self._fast_orders.get(order)
        if om is None:
            om = self.order_map(order)
            if om is not None:
                names, xmap, cfg, X0 = om
                imap = self._imap(xmap)
                imap[0] = cfg
                om = self._fast_orders[order] = (len(names), imap, X0, X0.astype(complex))
        if om is not None and self.ensure():
            n, imap, X0, X0c = om
            try:                                  # 1-D contiguous float64 or complex128 arrays
                out = np.empty(n, x.dtype)
                if not self._fr(x, x, X0 if x.dtype == _F8 else X0c, u, p, imap, out, self.fv, self.iv):
                    return out
            except (TypeError, AttributeError):
                x, u, p = np.asarray(x), np.asarray(u), np.asarray(p)
                dt = _C16 if (x.dtype.kind == "c" or u.dtype.kind == "c" or p.dtype.kind == "c") else _F8
                xv, uv, pv = (np.ascontiguousarray(v, dtype=dt) for v in (x, u, p))
                out = np.empty(n, dt)
                if xv.ndim == 1 and not self._fr(xv, xv, X0 if dt == _F8 else X0c, uv, pv, imap, out, self.fv,
                                                 self.iv):
                    return out
        return np.asarray(self.model.rhs_python(list(x), dict(zip(self.control_names, u)),
                                                dict(zip(self.param_names, p)), order))

    def _order_columns(self, order: int, x, u, p, dirs) -> np.ndarray:
        om = self.order_map(order)
        names = self.model.state_names(order)
        if om is not None and self.ensure():
            self.f_order(order, x, u, p) if order not in self._fast_orders else None
            n, imap, X0, _ = self._fast_orders[order]
            d = om[1] if dirs is None else dirs
            out = np.empty((n, d.size))
            try:
                if not self._jr(x, x, X0, u, p, imap, d, out, self.fv, self.iv):
                    return out
            except TypeError:
                x, u, p = (np.ascontiguousarray(np.real(v), dtype=float) for v in (x, u, p))
                if not self._jr(x, x, X0, u, p, imap, d, out, self.fv, self.iv):
                    return out
        x, u, p = (np.ascontiguousarray(np.real(v), dtype=float) for v in (x, u, p))
        cols = []
        for j in (range(len(names)) if dirs is None else dirs):
            xc, uc, pc = x.astype(complex), u.astype(complex), p.astype(complex)
            if dirs is None:
                xc[j] += 1j * H
            else:
                (uc if j < 200 else pc)[j % 100] += 1j * H
            cols.append(np.imag(np.asarray(self.model.rhs_python(
                list(xc), dict(zip(self.control_names, uc)), dict(zip(self.param_names, pc)), order))) / H)
        return np.array(cols).T.reshape(len(names), -1)

    def jac_x_order(self, order: int, x, u, p) -> np.ndarray:
        """d f / d x of a declared order (n, n), exact."""
        return self._order_columns(order, x, u, p, None)

    def jac_u_order(self, order: int, x, u, p) -> np.ndarray:
        """d f / d u of a declared order (n, number of controls), exact."""
        return self._order_columns(order, x, u, p, self._udirs)

    def jac_p_order(self, order: int, x, u, p) -> np.ndarray:
        """d f / d p of a declared order (n, number of parameters), exact."""
        return self._order_columns(order, x, u, p, self._pdirs)

    def declared_system(self, order: int, free: str, controls: dict, params: dict, vals: dict, fallback):
        """(f, jac_x, jac_p) of `FlightModel.as_system` at a declared order: its states free, the others at
        `vals`, `free` a control or a parameter; `fallback` is the Python f the kernel defers to. None where
        the kernel does not serve the order."""
        om = self.order_map(order)
        if om is None:
            return None
        _, xmap, cfg, _ = om
        return self._reduced(xmap, cfg, self.template(vals), free, controls, params, fallback)

    def _reduced(self, xmap, cfg: int, X0, free: str, controls: dict, params: dict, fallback):
        """(f, jac_x, jac_p) over the entries xmap of the kernel's state vector, the others at X0."""
        try:
            U0 = np.array([controls[c] for c in self.control_names], dtype=float)
            P0 = np.array([params[k] for k in self.param_names], dtype=float)
        except (KeyError, TypeError, ValueError):
            return None
        free_dir = 100 + self.control_names.index(free) if free in self.control_names else \
            200 + self.param_names.index(free)
        imap = self._imap(xmap, free_dir)
        imap[0] = cfg
        nx = xmap.size
        fv, iv = self.fv, self.iv
        dirs_x, dirs_p = xmap.copy(), np.array([free_dir], dtype=np.int64)
        C0 = (X0.astype(complex), U0.astype(complex), P0.astype(complex))

        def f(x, par):
            if self.mod is None and not self._tick():
                return fallback(x, par)
            try:
                out = np.empty(nx, x.dtype)
                if x.dtype == _F8:
                    st = self._fr(x, par, X0, U0, P0, imap, out, fv, iv)
                else:
                    st = self._fr(x, par, *C0, imap, out, fv, iv)
            except (TypeError, AttributeError):
                x, par = np.asarray(x), np.asarray(par)
                if x.dtype.kind not in "fciub" or par.dtype.kind not in "fciub":
                    return fallback(x, par)
                cplx = x.dtype.kind == "c" or par.dtype.kind == "c"
                dt = _C16 if cplx else _F8
                x, par = np.ascontiguousarray(x, dtype=dt), np.ascontiguousarray(par, dtype=dt)
                if x.ndim != 1 or par.ndim != 1:
                    return fallback(x, par)
                out = np.empty(nx, dt)
                st = self._fr(x, par, *(C0 if cplx else (X0, U0, P0)), imap, out, fv, iv)
            if st:
                return fallback(x, par)
            return out

        def jac(x, par, dirs):
            if self.mod is None and not self._tick():
                x, par = np.asarray(x, dtype=float), np.asarray(par, dtype=float)
                if dirs is dirs_p:
                    return complex_step_jacobian(lambda z: fallback(x.astype(complex), z), par)[:, :1]
                return complex_step_jacobian(lambda z: fallback(z, par.astype(complex)), x)
            xr = np.ascontiguousarray(np.real(x), dtype=float)
            pr = np.ascontiguousarray(np.real(par), dtype=float)
            if xr.shape != (nx,) or pr.ndim != 1 or pr.size < 1:
                raise ValueError(f"x must have {nx} entries and par at least one")
            out = np.empty((nx, dirs.size))
            if self._jr(xr, pr, X0, U0, P0, imap, dirs, out, fv, iv):
                fallback(xr, pr)        # raises where the Python path does
                raise DataError("the compiled Jacobian could not be evaluated here (a non-finite value)")
            return out

        return f, (lambda x, par: jac(x, par, dirs_x)), (lambda x, par: jac(x, par, dirs_p))

    # -------------------------------------------------------------- compilation
    def ensure(self) -> bool:
        """Compile (or load) the kernel and check it against the Python path; False when it is not used."""
        if self.mod is not None:
            return True
        if self.failed is not None:
            return False
        mod = load_source(self.source)
        self.mod, self._f, self._jac, self._fr, self._jr = mod, mod.f, mod.jac, mod.fr, mod.jr
        why = self.self_check()
        if why:
            self.failed = why
            self.mod = self._f = self._jac = self._fr = self._jr = None
            self.note = f"not compiled: {why}"
            return False
        self.note = "compiled"
        _mark_checked(self.source)
        return True

    def _tick(self) -> bool:
        """One Python evaluation more; True when the kernel is (now) there."""
        if self.mod is not None:
            return True
        if self.failed is not None:
            return False
        self.calls += 1
        return self.calls >= self.threshold and self.ensure()

    # -------------------------------------------------------------- the Python path
    def python_rhs(self, x, u, p):
        return self.model.rhs_python(list(x), dict(zip(self.control_names, u)), dict(zip(self.param_names, p)))

    def _vectors(self, x, u, p, real: bool = False):
        x, u, p = np.asarray(x), np.asarray(u), np.asarray(p)
        if real or not (x.dtype.kind == "c" or u.dtype.kind == "c" or p.dtype.kind == "c"):
            dt = np.float64
            if real:
                x, u, p = np.real(x), np.real(u), np.real(p)
        else:
            dt = np.complex128
        X, U, P = _as_vector(x, dt), _as_vector(u, dt), _as_vector(p, dt)
        if X is None or U is None or P is None or X.size not in (12, 13) or U.size != self.nu or P.size != self.np:
            raise ValueError(f"x must have 12 or 13 entries, u {self.nu}, p {self.np}")
        return X, U, P

    # -------------------------------------------------------------- vectors
    def f(self, x, u, p) -> np.ndarray:
        """x-dot (len(x)), complex when x, u or p is."""
        if not self.ensure():
            return np.asarray(self.python_rhs(x, u, p))
        try:
            out = np.empty(len(x), x.dtype)
            st = self._f(x, u, p, out, self.fv, self.iv)
        except (TypeError, AttributeError):      # not 1-D arrays of one dtype
            x, u, p = self._vectors(x, u, p)
            out = np.empty(x.size, x.dtype)
            st = self._f(x, u, p, out, self.fv, self.iv)
        if st:
            return np.asarray(self.python_rhs(x, u, p))
        return out

    def _columns(self, x, u, p, dirs) -> np.ndarray:
        if not self.ensure():
            return self._python_columns(x, u, p, dirs)
        try:
            out = np.empty((len(x), dirs.size))
            st = self._jac(x, u, p, dirs, self._dirs[len(x)], out, self.fv, self.iv)
        except (TypeError, KeyError):
            x, u, p = self._vectors(x, u, p, real=True)
            out = np.empty((x.size, dirs.size))
            st = self._jac(x, u, p, dirs, self._dirs[x.size], out, self.fv, self.iv)
        if st:
            self.python_rhs(x, u, p)          # raises where the Python path does
            raise DataError("the compiled Jacobian could not be evaluated here (a non-finite value)")
        return out

    def _python_columns(self, x, u, p, dirs) -> np.ndarray:
        """The columns of `_columns` by the complex step through the Python path."""
        x, u, p = self._vectors(x, u, p, real=True)
        out = np.empty((x.size, dirs.size))
        for c, j in enumerate(dirs):
            xc, uc, pc = x.astype(complex), u.astype(complex), p.astype(complex)
            (xc if j < 100 else uc if j < 200 else pc)[j % 100] += 1j * H
            out[:, c] = np.imag(np.asarray(self.python_rhs(xc, uc, pc))) / H
        return out

    def jac_x(self, x, u, p) -> np.ndarray:
        """d f / d x (n, n), exact (complex step in the kernel)."""
        dirs = self._dirs.get(len(x))
        if dirs is None:
            raise ValueError("x must have 12 or 13 entries")
        return self._columns(x, u, p, dirs)

    def jac_u(self, x, u, p) -> np.ndarray:
        """d f / d u (n, number of controls)."""
        return self._columns(x, u, p, self._udirs)

    def jac_p(self, x, u, p) -> np.ndarray:
        """d f / d p (n, number of parameters)."""
        return self._columns(x, u, p, self._pdirs)

    # -------------------------------------------------------------- FlightModel.rhs
    def rhs(self, x, controls: dict, params: dict | None):
        """`FlightModel.rhs` through the kernel; None when the input is not for it (the caller then takes the
        Python path, which raises or computes as without the kernel)."""
        if self.mod is None and not self._tick():
            return None
        pn = self.param_names
        if params is None or len(params) != len(pn) or not all(k in params for k in pn):
            params = self.model.params(params)       # as the Python path: defaults filled in, names checked
        try:
            vals = [*x, *[controls[c] for c in self.control_names], *[params[k] for k in pn]]
        except (KeyError, TypeError):
            return None
        a = np.array(vals)
        kind = a.dtype.kind
        if a.ndim != 1 or kind not in "fciub":
            return None
        n = a.size - self.nu - self.np
        if n != 12 and n != 13:
            return None
        if a.dtype != _F8 and a.dtype != _C16:
            a = a.astype(_C16 if kind == "c" else _F8)
        X, U, P = a[:n], a[n:n + self.nu], a[n + self.nu:]
        out = np.empty(n, a.dtype)
        if self._f(X, U, P, out, self.fv, self.iv):
            return None
        return out

    # -------------------------------------------------------------- reduced systems (as_system)
    def system(self, idx, order: int, free: str, controls: dict, params: dict, h: float, fallback):
        """(f, jac_x, jac_p) of `FlightModel.as_system`: the states `idx` of `STATES` free, the altitude held
        at h, `free` a control or a parameter; `fallback` is the Python f the kernel defers to."""
        return self._reduced(np.array(idx, dtype=np.int64), 1 if order == 13 else 0, self.template({"h": h}),
                             free, controls, params, fallback)

    # -------------------------------------------------------------- the check against the Python path
    def sample_states(self) -> list[np.ndarray]:
        """A few states inside the tables: the definition's default speed, its altitude and 3 and 9 km above,
        small angles and rates."""
        d = self.model.d
        V, h = d.condition["V"], d.condition["h"]
        out = []
        for alpha, beta, power, dh in ((0.07, 0.03, 30.0, 0.0), (0.2, -0.05, 70.0, 3000.0), (0.0, 0.0, 50.0, 9000.0)):
            out.append(np.array([V, alpha, beta, 0.1, 0.05, 0.3, 0.04, -0.03, 0.02, 10.0, -5.0, h + dh, power]))
        return out

    def self_check(self) -> str | None:
        """None when the kernel agrees with the Python path at the sample states where that evaluates (the
        value at both orders; at the first state also the complex step in V, alpha, beta, p, h and every
        control); else why not. Remembered per process for the same kernel, data and model class."""
        m = self.model
        key = (type(m), self.digest, hashlib.sha256(self.fv.tobytes() + self.iv.tobytes()).hexdigest())
        if key in _CHECKED:
            return _CHECKED[key]
        # every control away from its default (a fifth of its travel towards the far end), so that a
        # control the kernel ignored would show
        u = []
        for c in self.control_names:
            ct = m.d.controls[c]
            lo, hi = ct.travel
            far = hi if hi - ct.default >= ct.default - lo else lo
            u.append(ct.default + 0.2 * (far - ct.default))
        u = np.array(u, dtype=float)
        p = np.array([m.params()[k] for k in self.param_names], dtype=float)
        why = None
        first = True
        sample = self.sample_states()[0]
        for x13 in self.sample_states():
            for n in (13, 12):
                x = x13[:n]
                try:
                    ref = np.asarray(self.python_rhs(x, u, p))
                except (DataError, ArithmeticError, ValueError):
                    continue
                out = np.empty(n)
                if self._f(x, u, p, out, self.fv, self.iv):
                    why = f"the kernel flags a state the Python path evaluates (order {n})"
                elif not _close(out, ref):
                    why = f"the kernel disagrees with the Python path (order {n})"
                if why or not first:
                    continue
                first = False
                Jx, Ju = self.jac_x(x, u, p), self.jac_u(x, u, p)
                for j in [STATES.index(s) for s in ("V", "alpha", "beta", "p", "h")] + \
                        [n + k for k in range(self.nu)]:
                    xc, uc = x.astype(complex), u.astype(complex)
                    if j < n:
                        xc[j] += 1j * H
                    else:
                        uc[j - n] += 1j * H
                    try:
                        col = np.imag(np.asarray(self.python_rhs(xc, uc, p.astype(complex)))) / H
                    except (DataError, ArithmeticError, ValueError):
                        why = "the Python path fails on a complex step the kernel takes"
                        break
                    if not _close(Jx[:, j] if j < n else Ju[:, j - n], col):
                        why = f"the kernel's complex step disagrees with the Python path (order {n}, column {j})"
                        break
            if why:
                break
        if why is None:
            why = self._check_orders(sample, u, p)
        _CHECKED[key] = why
        return why

    def _check_orders(self, x13, u, p) -> str | None:
        """The declared orders the kernel serves, at the state x13 (extra states at small values): the value and
        the complex step in every state and control, against the Python path."""
        m = self.model
        for order in sorted(m.d.orders):
            om = self.order_map(order)
            if om is None:
                continue
            names, xmap, cfg, X0 = om
            held = m.held_values(order)
            x = np.array([held[n] if n in held else x13[STATES.index(n)] if n in STATES else
                          0.01 * (1 + list(m.d.states).index(n)) for n in names])
            c, pr = dict(zip(self.control_names, u)), dict(zip(self.param_names, p))
            try:
                ref = np.asarray(m.rhs_python(list(x), c, pr, order))
            except (DataError, ArithmeticError, ValueError):
                continue
            imap = self._imap(xmap)
            imap[0] = cfg
            out = np.empty(len(names))
            if self._fr(x, x[:1], X0, u, p, imap, out, self.fv, self.iv):
                return f"the kernel flags a state the Python path evaluates (order {order})"
            if not _close(out, ref):
                return f"the kernel disagrees with the Python path (order {order})"
            J = np.hstack([self.jac_x_order(order, x, u, p), self.jac_u_order(order, x, u, p)])
            for j in range(len(names) + self.nu):
                xc, uc = x.astype(complex), u.astype(complex)
                if j < len(names):
                    xc[j] += 1j * H
                else:
                    uc[j - len(names)] += 1j * H
                try:
                    col = np.imag(np.asarray(m.rhs_python(list(xc), dict(zip(self.control_names, uc)),
                                                          dict(zip(self.param_names, p.astype(complex))),
                                                          order))) / H
                except (DataError, ArithmeticError, ValueError):
                    return "the Python path fails on a complex step the kernel takes"
                if not _close(J[:, j], col):
                    return f"the kernel's complex step disagrees with the Python path (order {order}, column {j})"
        return None


_CHECKED: dict = {}


def _term_names(t, tables: dict) -> set:
    """The variables a term names (its tables' axes, its multipliers, its switch)."""
    out = {m.var for m in t.times} | {m.den for m in t.times if m.den} | ({t.when} if t.when else set())
    for name in [t.table] + [m.var for m in t.times if m.func == "table"]:
        if name in tables:
            out |= {v[4:-1] if v.startswith("abs(") else v for v in tables[name].variables}
    return out


def _close(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = np.maximum(np.abs(b), 1e-300)
    return bool(np.all(np.abs(a - b) <= CHECK_RTOL * scale + 1e-14 * np.max(np.abs(b), initial=0.0)))
