"""Interpolants: agreement with scipy, exact complex-step derivatives, 2-D tensor product, range errors."""

import numpy as np
import pytest
from scipy.interpolate import Akima1DInterpolator, CubicSpline, PchipInterpolator

from f4bif.model import OutOfTableRange, make_interpolant
from f4bif.model.interp import KINDS, make_interpolant_2d

RNG = np.random.default_rng(7)
X = np.sort(np.concatenate([[-1.5, 2.0], RNG.uniform(-1.5, 2.0, 15)]))
Y = np.sin(2 * X) + 0.3 * X ** 2
REF = {"cubic": lambda: CubicSpline(X, Y, bc_type="natural"), "pchip": lambda: PchipInterpolator(X, Y),
       "akima": lambda: Akima1DInterpolator(X, Y), "linear": lambda: (lambda t: np.interp(t, X, Y))}


@pytest.mark.parametrize("kind", KINDS)
def test_values_match_scipy(kind):
    f = make_interpolant(X, Y, kind)
    t = RNG.uniform(-1.5, 2.0, 50)
    np.testing.assert_allclose(f(t), REF[kind]()(t), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(f(X), Y, rtol=1e-13, atol=1e-14)   # interpolates, endpoints included


@pytest.mark.parametrize("kind", KINDS)
def test_complex_step_is_exact_derivative(kind):
    f = make_interpolant(X, Y, kind)
    t = RNG.uniform(-1.4, 1.9, 40)
    cs = np.imag(f(t + 1e-30j)) / 1e-30
    np.testing.assert_allclose(cs, f.derivative()(t), rtol=1e-12, atol=1e-13)
    h = 1e-5
    fd = (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h)
    np.testing.assert_allclose(cs, fd, rtol=1e-6, atol=1e-7)


def test_natural_spline_has_zero_end_curvature():
    f2 = make_interpolant(X, Y, "cubic").derivative(2)
    np.testing.assert_allclose(f2(np.array([X[0], X[-1]])), 0.0, atol=1e-12)


def test_shapes_and_scalars():
    f = make_interpolant(X, Y)
    assert np.shape(f(0.3)) == ()
    assert f(np.zeros((3, 4))).shape == (3, 4)
    g = make_interpolant(X, np.stack([Y, 2 * Y], axis=-1))
    v = g(np.array([0.1, 0.2]))
    assert v.shape == (2, 2)
    np.testing.assert_allclose(v[:, 1], 2 * v[:, 0], rtol=1e-15)


@pytest.mark.parametrize("t", [-1.5000001, 2.0 + 1e-9, 5.0, np.nan])
def test_out_of_range_raises(t):
    f = make_interpolant(X, Y, name="alpha")
    with pytest.raises(OutOfTableRange) as e:
        f(np.array([0.0, t]))
    assert e.value.variable == "alpha"
    assert e.value.lo == X[0] and e.value.hi == X[-1]
    assert "alpha" in str(e.value) and "deg" in str(e.value)


def test_bad_input_raises():
    with pytest.raises(ValueError, match="kind"):
        make_interpolant(X, Y, "quintic")
    with pytest.raises(ValueError, match="increase strictly"):
        make_interpolant(np.array([0.0, 1.0, 1.0, 2.0]), np.zeros(4))
    with pytest.raises(ValueError, match="finite"):
        make_interpolant(np.array([0.0, 1.0, 2.0]), np.array([0.0, np.nan, 1.0]))


XB = np.linspace(-0.5, 0.5, 7)
Z = np.cos(X)[:, None] * np.sin(XB)[None, :] + 0.1 * X[:, None] * XB[None, :] ** 2


def test_2d_cubic_is_tensor_product_natural_spline():
    g = make_interpolant_2d(X, XB, Z, "cubic", ("alpha", "beta"))
    s = RNG.uniform(-1.5, 2.0, 20)
    t = RNG.uniform(-0.5, 0.5, 20)
    cols = CubicSpline(X, Z, bc_type="natural")
    ref = [CubicSpline(XB, cols(si), bc_type="natural")(ti) for si, ti in zip(s, t)]
    np.testing.assert_allclose(g(s, t), ref, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("kind", KINDS)
def test_2d_interpolates_and_complex_step(kind):
    g = make_interpolant_2d(X, XB, Z, kind, ("alpha", "beta"))
    i, j = np.meshgrid(np.arange(X.size), np.arange(XB.size), indexing="ij")
    np.testing.assert_allclose(g(X[i], XB[j]), Z, rtol=1e-12, atol=1e-14)
    s = RNG.uniform(-1.4, 1.9, 10)
    t = RNG.uniform(-0.45, 0.45, 10)
    h = 1e-6
    for ds, dt in ((1, 0), (0, 1)):
        cs = np.imag(g(s + 1e-30j * ds, t + 1e-30j * dt)) / 1e-30
        fd = (g(s + h * ds, t + h * dt) - g(s - h * ds, t - h * dt)) / (2 * h)
        np.testing.assert_allclose(cs, fd, rtol=1e-5, atol=1e-7)
    with pytest.raises(OutOfTableRange) as e:
        g(0.0, 0.6)
    assert e.value.variable == "beta"


@pytest.mark.parametrize("kind", ["cubic", "pchip"])
def test_coefficients_match_scipy_on_random_grids(kind):
    """The numpy natural spline and PCHIP give scipy's pieces on uneven grids, with trailing dimensions and
    with flat stretches and sign changes (the PCHIP slope limiter's cases)."""
    from f4bif.model.interp import pp_coefficients

    rng = np.random.default_rng(7)
    worst = 0.0
    for trial in range(120):
        x = np.unique(np.round(np.sort(rng.uniform(-2.0, 5.0, rng.integers(3, 30))), 3))
        if x.size < 3:
            continue
        y = rng.normal(size=(x.size,) + tuple(rng.integers(1, 4, rng.integers(0, 3))))
        if trial % 3 == 0:
            y = np.round(y, 1)
            y[rng.integers(0, x.size, 3)] = 0.0
        ref = (CubicSpline(x, y, axis=0, bc_type="natural") if kind == "cubic"
               else PchipInterpolator(x, y, axis=0)).c
        got = pp_coefficients(x, y, kind)
        assert got.shape == ref.shape
        worst = max(worst, float(np.max(np.abs(got - ref)) / max(1.0, float(np.max(np.abs(ref))))))
    assert worst < 1e-11, worst


def test_model_start_does_not_import_scipy_interpolate():
    """Building the F-4's coefficient pieces and evaluating f leaves scipy.interpolate (and the scipy.optimize
    it imports) unloaded: they cost about half a second of every `f4bif continue`."""
    import subprocess
    import sys

    code = ("import sys, numpy as np\n"
            "from f4bif.model import Aircraft\n"
            "ac = Aircraft.from_config(order=8)\n"
            "ac.f(ac.trim(np.array([-0.035, 0.0, 0.0, 60000.0, 0.0])), np.array([-0.035, 0.0, 0.0, 60000.0, 0.0]))\n"
            "print(sorted(m for m in ('scipy.interpolate', 'scipy.optimize') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout + out.stderr
