"""Checks shared by the model tests: the exact Jacobians against central differences (the oracle), the mirror
symmetry of f, and the AUTO-07p C source of a model compiled as a harness and compared with f4bif's f."""

from __future__ import annotations

import subprocess

import numpy as np


def assert_jacobians_match_fd(ac, X, U, rtol: float = 1e-5) -> None:
    """jac_x and jac_u of `ac` at each (x, u) against central differences of its f (step 1e-6 relative)."""
    for x, u in zip(X, U):
        J, Ju = ac.jac_x(x, u), ac.jac_u(x, u)
        for j in range(ac.n):
            h = 1e-6 * max(1.0, abs(x[j]))
            e = np.zeros(ac.n)
            e[j] = h
            fd = (ac.f(x + e, u) - ac.f(x - e, u)) / (2 * h)
            np.testing.assert_allclose(J[:, j], fd, rtol=rtol, atol=1e-6 * np.abs(J).max())
        for k in range(u.size):
            h = 1e-6 * max(1.0, abs(u[k]))
            e = np.zeros(u.size)
            e[k] = h
            fd = (ac.f(x, u + e) - ac.f(x, u - e)) / (2 * h)
            np.testing.assert_allclose(Ju[:, k], fd, rtol=rtol, atol=1e-6 * np.abs(Ju[:, k]).max() + 1e-12)


def mirror_error(ac, X, U) -> float:
    """Largest |f(mirror x, mirror u) - mirror f(x, u)|, relative to the largest |f|."""
    f = ac.f(X, U)
    fm = ac.f(ac.mirror_state(X), ac.mirror_controls(U))
    return float(np.abs(fm - ac.mirror_state(f)).max() / np.abs(f).max())


def c_harness_error(src: str, sysm, X, P, tmp_path) -> float:
    """Compile the exported C source `src` with -DF4BIF_HARNESS (it reads x and par per line, prints f) and
    return its largest relative difference from `sysm.rhs` over the rows of X, P."""
    (tmp_path / "m.c").write_text(src)
    subprocess.run(["gcc", "-O2", "-DF4BIF_HARNESS", "m.c", "-o", "m", "-lm"], cwd=tmp_path, check=True)
    text = "\n".join(" ".join(repr(float(v)) for v in np.concatenate([x, p])) for x, p in zip(X, P)) + "\n"
    out = subprocess.run([str(tmp_path / "m")], input=text, capture_output=True, text=True, check=True).stdout
    Fc = np.array([[float(v) for v in ln.split()] for ln in out.strip().splitlines()])
    Fp = np.array([sysm.rhs(x, p) for x, p in zip(X, P)])
    err = np.abs(Fc - Fp) / np.maximum(np.abs(Fp), 1e-6 * np.abs(Fp).max(axis=0))
    return float(err.max())
