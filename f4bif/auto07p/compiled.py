"""The exported C model compiled as a shared library in complex arithmetic: a fast, complex-step-exact `ODESystem`."""

from __future__ import annotations

import ctypes
import hashlib
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from f4bif.auto07p.csource import COMPLEX_MACROS, rhs_source
from f4bif.continuation.system import ODESystem
from f4bif.model import CONTROL_NAMES

_H = 1e-30            # complex step
_CACHE = Path(tempfile.gettempdir()) / "f4bif-compiled"
_LOADED: dict[str, ctypes.CDLL] = {}


def _library(source: str) -> ctypes.CDLL:
    """Compile (once per source text, cached by its hash) and load the shared library."""
    key = hashlib.sha256(source.encode()).hexdigest()[:20]
    if key in _LOADED:
        return _LOADED[key]
    _CACHE.mkdir(parents=True, exist_ok=True)
    so = _CACHE / f"f4_{key}.so"
    if not so.exists():
        src = _CACHE / f"f4_{key}.c"
        src.write_text(source)
        tmp = so.with_suffix(f".{np.random.default_rng().integers(1 << 30)}.so")
        proc = subprocess.run(["gcc", "-O2", "-fPIC", "-shared", str(src), "-o", str(tmp), "-lm"],
                              capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the model failed:\n{proc.stderr[-3000:]}")
        tmp.replace(so)            # atomic: concurrent builders never load a half-written file
    lib = ctypes.CDLL(str(so))
    lib.f4_rhs_batch.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    lib.f4_rhs_batch.restype = None
    _LOADED[key] = lib
    return lib


def compiled_system(aircraft, free: str = "delta_stab", controls: dict | None = None, scale: float = 1.0,
                    schedules=()) -> ODESystem:
    """The same `ODESystem` as `aircraft.as_system(free, controls, scale)` (with `schedules` applied as
    `scheduled_system` does), its f evaluated by the C code of `export-auto` compiled with gcc.

    f accepts complex states and parameters and batches (..., n) x (..., 5); the Jacobians are exact
    (complex step, all columns in one call). Unlike the Python model the compiled tables do not raise
    outside their range (the end polynomials continue): the engines stop at `state_bounds` instead."""
    ref = aircraft.as_system(free=free, controls=controls, scale=scale)
    jf = ref.meta["free_index"]
    n = aircraft.n
    body = rhs_source(aircraft, jf, scale, schedules)
    source = COMPLEX_MACROS + "#include <math.h>\n" + body + f"""
void f4_rhs_batch(int m, const F4R *x, const F4R *par, F4R *f)
{{
  int i;
  for (i = 0; i < m; i++) f4_rhs(x + (long)i * {n}, par + (long)i * 5, f + (long)i * {n});
}}
"""
    lib = _library(source)

    def f(x, par):
        x = np.asarray(x)
        par = np.asarray(par)
        shape = np.broadcast_shapes(x.shape[:-1], par.shape[:-1])
        X = np.ascontiguousarray(np.broadcast_to(x, shape + (n,)), dtype=np.complex128).reshape(-1, n)
        P = np.ascontiguousarray(np.broadcast_to(par, shape + (5,)), dtype=np.complex128).reshape(-1, 5)
        F = np.empty_like(X)
        lib.f4_rhs_batch(X.shape[0], X.ctypes.data, P.ctypes.data, F.ctypes.data)
        F = F.reshape(shape + (n,))
        if not (np.iscomplexobj(x) or np.iscomplexobj(par)):
            F = F.real.copy()
        return F

    def jac_x(x, par):
        x = np.asarray(x, float)
        xx = x[..., None, :] + 1j * _H * np.eye(n)
        return np.swapaxes(np.imag(f(xx, np.asarray(par, float)[..., None, :])) / _H, -1, -2)

    def jac_p(x, par):
        par = np.asarray(par, float)
        pp = par[..., None, :] + 1j * _H * np.eye(5)
        return np.swapaxes(np.imag(f(np.asarray(x, float)[..., None, :], pp)) / _H, -1, -2)

    meta = dict(ref.meta, compiled=True)
    if schedules:
        meta["schedules"] = [f"{s.control}({s.state})" for s in schedules]
    return ODESystem(f, n, len(CONTROL_NAMES), jac_x=jac_x, jac_p=jac_p, state_names=ref.state_names,
                     par_names=ref.par_names, symmetry=ref.symmetry, state_bounds=ref.state_bounds, meta=meta)
