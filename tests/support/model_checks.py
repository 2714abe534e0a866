"""Checks shared by the model tests: a compiled/numpy pair of one data set, random states, a relative comparison,
the exact Jacobians against central differences (the oracle), the mirror symmetry of f, and the AUTO-07p C
source of a model compiled as a harness and compared with f4bif's f."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from f4bif.model import Aircraft
from f4bif.units import DEG


def pair(tables, order=8, kind="cubic"):
    """The aircraft of the table directory `tables` on the compiled backend and on the numpy reference path."""
    kw = dict(order=order, interpolation=kind, aero_tables=str(tables),
              fixed_states={"V": 131.0, "phi": 0.0, "theta": 0.05} if order in (5, 7) else None,
              sas={"yaw_rate_gain": 0.8} if order == 10 else None)
    return Aircraft.from_config(**kw, backend="compiled"), Aircraft.from_config(**kw, backend="numpy")


def states(ac, rng, n, alpha=(-80 * DEG, 100 * DEG)):
    """n random states of `ac` and controls over their travel (|phat| <= 0.6 at V >= 60 m/s, |p| <= 1.5 rad/s)."""
    pick = {"p": (-1.5, 1.5), "q": (-0.8, 0.8), "r": (-1.5, 1.5), "alpha": alpha,
            "beta": (-28 * DEG, 28 * DEG), "V": (60.0, 250.0), "phi": (-1.2, 1.2), "theta": (-1.0, 1.0),
            "r_washout": (-0.5, 0.5), "delta_r_act": (-0.2, 0.2)}
    X = np.stack([rng.uniform(*pick[s], n) for s in ac.state_names], axis=-1)
    U = rng.uniform([-21 * DEG, -0.3, -0.3, 2e4, -22 * DEG], [9 * DEG, 0.3, 0.3, 8e4, 22 * DEG], (n, 5))
    return X, U


def close(got, ref, rtol):
    """got == ref to rtol, relative to each value (floored at 1e-3 of the largest in its row)."""
    got, ref = np.asarray(got), np.asarray(ref)
    assert got.shape == ref.shape
    floor = 1e-3 * np.max(np.abs(ref), axis=-1, keepdims=True)
    err = np.abs(got - ref) / np.maximum(np.maximum(np.abs(ref), floor), 1e-300)
    assert err.max() <= rtol, f"largest relative difference {err.max():.3e}"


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


F4_DEFINITION = Path(__file__).resolve().parents[2] / "f4bif" / "data" / "aircraft" / "f4" / "aircraft.yaml"


def f4_definition(tables) -> dict:
    """The shipped F-4 definition as a dict, every table read from the directory `tables` instead."""
    import yaml  # deferred: only the tests that edit a definition read it

    d = yaml.safe_load(F4_DEFINITION.read_text())
    for name, spec in d["tables"].items():
        spec["file"] = str(Path(tables) / f"{name}.csv")
    return d


def declarative_error(definition: dict, tables, tmp_path, X_of) -> float:
    """Largest relative difference between f of the definition `definition` (written under tmp_path) and f4bif's
    order-8 aircraft on the table directory `tables`, at the states X, U = X_of(aircraft)."""
    import yaml  # deferred: as above

    from f4bif.aircraft import FlightModel, load
    from f4bif.facts import CONTROL_NAMES

    (tmp_path / "f4x").mkdir()
    (tmp_path / "f4x" / "aircraft.yaml").write_text(yaml.safe_dump(definition, sort_keys=False))
    model = FlightModel(load(str(tmp_path / "f4x")))
    ac = Aircraft.from_config(order=8, aero_tables=str(tables))
    X, U = X_of(ac)
    err = []
    for x, u in zip(X, U):
        f0 = ac.f(x, u)
        f1 = model.rhs(x, model.controls(dict(zip(CONTROL_NAMES, u))), None, order=8)
        err.append(np.max(np.abs(f1 - f0) / np.maximum(np.abs(f0), 1e-3 * np.abs(f0).max())))
    return float(max(err))


def assert_compiled_equals_reference(fa, ra, X, U, rtol: float = 1e-12) -> None:
    """f, jac_x, jac_u and complex f of the compiled aircraft `fa` equal the numpy reference `ra` to rtol."""
    close(fa.f(X, U), ra.f(X, U), rtol)
    close(fa.jac_x(X, U), ra.jac_x(X, U), rtol)
    close(fa.jac_u(X, U), ra.jac_u(X, U), rtol)
    close(fa.f(X.astype(complex), U), ra.f(X, U), rtol)
