"""The packaged F-4J-class reconstruction loads, and its f is smooth, symmetric and exactly differentiated."""

import math

import numpy as np
import pytest

from f4bif.model import Aircraft
from f4bif.model.aircraft import DATA_DIR
from f4bif.model.interp import KINDS, horner, locate

DEG = math.pi / 180
pytestmark = pytest.mark.skipif(not (DATA_DIR / "CL_0.csv").is_file(), reason="packaged tables not present")


@pytest.fixture(scope="module")
def ac():
    return Aircraft.from_config(order=8)


def test_loads_with_paper_conditions(ac):
    P = ac.params
    assert P.rho == pytest.approx(0.7711, abs=5e-5)
    assert ac.default_thrust == 60000.0 and P.nozzle_x == -6.0
    lo, hi = ac.aero.alpha_range
    assert lo <= -90 * DEG + 1e-12 and hi >= 110 * DEG - 1e-12
    assert "reconstruction" in ac.summary()


@pytest.mark.parametrize("kind", KINDS)
def test_jacobian_against_finite_differences(kind):
    a = Aircraft.from_config(order=8, interpolation=kind)
    rng = np.random.default_rng(11)
    for _ in range(3):
        x = np.array([rng.uniform(-1, 1), rng.uniform(-.5, .5), rng.uniform(-.8, .8), rng.uniform(-70, 85) * DEG,
                      rng.uniform(-25, 25) * DEG, rng.uniform(60, 250), rng.uniform(-1, 1), rng.uniform(-1, 1)])
        u = np.array([rng.uniform(-21, 9) * DEG, 0.1, -0.1, 60000.0, rng.uniform(-22, 22) * DEG])
        h = 1e-5 * np.maximum(1, np.abs(x))
        fd = np.stack([(-a.f(x + 2 * h[j] * e, u) + 8 * a.f(x + h[j] * e, u) - 8 * a.f(x - h[j] * e, u)
                        + a.f(x - 2 * h[j] * e, u)) / (12 * h[j]) for j, e in enumerate(np.eye(8))], axis=-1)
        J = a.jac_x(x, u)
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-7 * np.max(np.abs(fd)))


def test_mirror_symmetry(ac):
    rng = np.random.default_rng(12)
    X = np.column_stack([rng.uniform(-1, 1, 20), rng.uniform(-.5, .5, 20), rng.uniform(-1, 1, 20),
                         rng.uniform(-80, 100, 20) * DEG, rng.uniform(-28, 28, 20) * DEG, rng.uniform(50, 250, 20),
                         rng.uniform(-1, 1, 20), rng.uniform(-1, 1, 20)])
    U = np.column_stack([rng.uniform(-.4, .2, 20), rng.uniform(-.3, .3, 20), rng.uniform(-.3, .3, 20),
                         np.full(20, 6e4), rng.uniform(-.3, .3, 20)])
    rhs = ac.mirror_state(ac.f(X, U))
    np.testing.assert_allclose(ac.f(ac.mirror_state(X), ac.mirror_controls(U)), rhs, rtol=1e-12,
                               atol=1e-12 * np.max(np.abs(rhs)))


def test_piecewise_export_reproduces_the_tables(ac):
    x, c = ac.aero.piecewise("Cm_0")
    a = np.linspace(-90, 110, 37) * DEG
    i, d = locate(x, a, "alpha")
    np.testing.assert_array_equal(horner(c, i, d), ac.aero.coefficients(a)["Cm_0"])
    t = ac.aero.tables["Cm_0"]
    np.testing.assert_allclose(ac.aero.coefficients(t.alpha)["Cm_0"], t.values, rtol=1e-12, atol=1e-14)


def test_low_alpha_symmetric_trim(ac):
    x, u = ac.trim_symmetric(8 * DEG, ac.controls())
    assert np.max(np.abs(ac.f(x, u))) < 1e-9 and x[5] > 0
    assert -21 * DEG < u[0] < 9 * DEG
