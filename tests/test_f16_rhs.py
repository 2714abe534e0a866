"""F-16 low-fidelity model: the Stevens & Lewis state-derivative check case (3rd ed., Table 3.5-2, p. 185).

Published derivatives (book units: ft/s^2, rad/s, rad/s^2, ft/s, percent/s), as quoted in
  * jgoppert/casadi_f16 `test_f16.py` (test_table_3_5_2: all 13 values),
  * AlexS12/FlightMechanicsSimulator.jl `test/` (the sixdof check comment table "page 185 table 3.5-2"),
  * PineTreeLabs/archimedes `examples/f16/test_f16.py` (test_352: the attitude, rate and position values).
The check case uses xcg = 0.4 and the weight 20,490.446 lbf (m = 636.94 slug), not 25,000 lbf.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.aircraft import STATES, FlightModel, load
from f4bif.cli import main

FT = 0.3048
BOOK = {"V": -75.23724, "alpha": -0.8813491, "beta": -0.4759990, "phi": 2.505734, "theta": 0.3250820,
        "psi": 2.145926, "p": 12.62679, "q": 0.9649671, "r": 0.5809759, "north": 342.4439, "east": -266.7707,
        "h": 248.1241, "power": -58.68999}
X = {"V": 500 * FT, "alpha": 0.5, "beta": -0.2, "phi": -1.0, "theta": 1.0, "psi": -1.0, "p": 0.7, "q": -0.8,
     "r": 0.9, "north": 1000 * FT, "east": 900 * FT, "h": 10000 * FT, "power": 90.0}
TO_BOOK = {"V": 1 / FT, "north": 1 / FT, "east": 1 / FT, "h": 1 / FT}


@pytest.fixture(scope="module")
def definition():
    return load("f16-lofi")


def _rel(xd) -> dict:
    return {k: abs(xd[k] * TO_BOOK.get(k, 1.0) - BOOK[k]) / abs(BOOK[k]) for k in BOOK}


@pytest.mark.parametrize("constants, tol", [("exact", 1e-3), ("rounded", 1e-6)])
def test_table_3_5_2_api(definition, constants, tol):
    # measured: exact inertia max rel 2.0e-4 (pdot); the book's rounded c1..c9, 1/m: max rel 3.8e-7
    m = FlightModel(definition, constants=constants)
    c = m.controls({"throttle": 0.9, "delta_e": np.radians(20), "delta_a": np.radians(-15),
                    "delta_r": np.radians(-20)})
    xd = dict(zip(STATES, m.rhs([X[k] for k in STATES], c, m.params({"xcg": 0.4}))))
    rel = _rel(xd)
    assert max(rel.values()) < tol, rel


def test_table_3_5_2_cli():
    args = ["rhs", "--aircraft", "f16-lofi", "--json", "--param", "xcg=0.4", "--altitude", "10000ft",
            "--control", "throttle=0.9", "--control", "delta_e=20", "--control", "delta_a=-15",
            "--control", "delta_r=-20", "--state", "V=500ft/s", "--state", "power=90"]
    for k in ("alpha", "beta", "phi", "theta", "psi"):
        args += ["--state", f"{k}={X[k]}rad"]
    for k in ("p", "q", "r"):
        args += ["--state", f"{k}={X[k]}rad/s"]
    args += ["--state", "north=1000ft", "--state", "east=900ft"]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    rel = _rel(out["derivative_si"])
    assert max(rel.values()) < 1e-3, rel
    assert out["derivative_units"]["alpha"] == "deg/s"
    assert out["derivative"]["alpha"] == pytest.approx(np.degrees(out["derivative_si"]["alpha"]))


def test_jacobian_is_exact_by_complex_step(definition):
    """The reduced system's complex-step Jacobian agrees with central differences (smooth point)."""
    m = FlightModel(definition)
    sys_ = m.as_system("delta_e", controls={"throttle": 0.3}, h=3000.0)
    x = np.array([150.0, 0.1, 0.02, 0.1, 0.08, 0.05, 0.02, -0.03, 40.0])
    par = np.array([np.radians(-2.0)])
    J = sys_.dfdx(x, par)
    Jp = sys_.dfdp(x, par)
    for j in range(x.size):
        h = 1e-6 * max(1.0, abs(x[j]))
        e = np.zeros_like(x)
        e[j] = h
        fd = (sys_.rhs(x + e, par) - sys_.rhs(x - e, par)) / (2 * h)
        assert np.allclose(J[:, j], fd, rtol=1e-5, atol=1e-6)
    fd = (sys_.rhs(x, par + 1e-7) - sys_.rhs(x, par - 1e-7)) / 2e-7
    assert np.allclose(Jp[:, 0], fd, rtol=1e-5, atol=1e-6)
    assert sys_.state_names == ("V", "alpha", "beta", "phi", "theta", "p", "q", "r", "power")
