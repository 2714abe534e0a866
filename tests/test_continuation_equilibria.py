"""Equilibrium branches on normal forms with known answers: LP, HB (frequency, sign of l1), BP, neutral saddle."""

import math

import numpy as np
import pytest

from f4bif.continuation.equilibria import StartPointError, continue_equilibrium
from f4bif.continuation.lyapunov import first_lyapunov
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.results import PointStatus, PointType

OPT = ContinuationOptions(ds=0.05, ds_max=0.2, p_min=-1.0, p_max=1.0, max_steps=200)


def hopf_system(omega, sigma, quad=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)):
    a, b, c, d, e, f = quad

    def rhs(x, p):
        X, Y = x[0], x[1]
        r2 = X * X + Y * Y
        return np.array([p[0] * X - omega * Y + sigma * X * r2 + a * X * X + b * X * Y + c * Y * Y,
                         omega * X + p[0] * Y + sigma * Y * r2 + d * X * X + e * X * Y + f * Y * Y])
    return ODESystem(rhs, 2, 1, par_names=("mu",))


def test_fold_of_p_minus_x_squared():
    s = ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2]), 1, 1, par_names=("p",))
    b = continue_equilibrium(s, [0.9], [0.8], "p", OPT.replace(p_max=2.0))
    assert b.stop_reason == "-1: p_max (2) reached; +1: p_max (2) reached"
    assert [sp.type for sp in b.special_points] == [PointType.LP]
    lp = b.special_points[0]
    assert lp.status is PointStatus.LOCATED
    assert abs(lp.parameter["p"]) < 1e-12 and abs(lp.state[0]) < 1e-8
    assert lp.tolerance <= OPT.locate_tol
    # ordered by arclength, through the fold: x from -sqrt(2) to +sqrt(2), stable iff x > 0
    assert np.all(np.diff(b.arclength) > 0)
    assert b.states[0, 0] == pytest.approx(-math.sqrt(2), abs=1e-9)
    assert b.states[-1, 0] == pytest.approx(math.sqrt(2), abs=1e-9)
    assert np.array_equal(b.stable, b.states[:, 0] > 0)
    assert np.max(np.abs(b.parameter - b.states[:, 0] ** 2)) < 1e-10
    assert np.allclose(b.eigenvalues[:, 0].real, -2 * b.states[:, 0], atol=1e-9)


@pytest.mark.parametrize("sigma, omega", [(-1.0, 2.0), (0.5, 3.0)])
def test_hopf_normal_form_frequency_and_lyapunov(sigma, omega):
    b = continue_equilibrium(hopf_system(omega, sigma), [0.0, 0.0], [-0.5], 0, OPT)
    assert [sp.type for sp in b.special_points] == [PointType.HB]
    hb = b.special_points[0]
    assert hb.status is PointStatus.LOCATED
    assert abs(hb.parameter["mu"]) < 1e-8
    assert hb.data["frequency"] == pytest.approx(omega, rel=1e-10)
    # unit critical eigenvector: A q = i omega q
    q = hb.data["eigenvector"]
    A = np.array([[0.0, -omega], [omega, 0.0]])
    assert np.linalg.norm(A @ q - 1j * omega * q) < 1e-7 and np.linalg.norm(q) == pytest.approx(1.0)
    # |q| = 1 normalisation: l1 = 2 sigma / omega; sign tells super (<0) from subcritical (>0)
    assert hb.data["lyapunov"] == pytest.approx(2 * sigma / omega, rel=1e-6)
    assert np.array_equal(b.n_unstable, np.where(b.parameter > 0, 2, 0))


def test_lyapunov_with_quadratic_terms_matches_planar_formula():
    om, quad, sigma = 1.7, (0.3, -0.4, 0.2, 0.5, -0.1, 0.25), -0.3
    a, bq, c, d, e, f = quad
    fxx, fxy, fyy, gxx, gxy, gyy = 2 * a, bq, 2 * c, 2 * d, e, 2 * f
    cubic = (6 * sigma + 2 * sigma + 2 * sigma + 6 * sigma) / 16
    gh = cubic + (fxy * (fxx + fyy) - gxy * (gxx + gyy) - fxx * gxx + fyy * gyy) / (16 * om)
    s = hopf_system(om, sigma, quad)
    l1 = first_lyapunov(s, np.zeros(2), np.zeros(1), om)
    assert l1 == pytest.approx(2 * gh / om, rel=1e-6)
    b = continue_equilibrium(s, [0.0, 0.0], [0.3], 0, OPT)
    hb = [sp for sp in b.special_points if sp.type == PointType.HB]
    assert len(hb) == 1 and hb[0].data["lyapunov"] == pytest.approx(l1, rel=1e-5)


def test_pitchfork_branch_point():
    s = ODESystem(lambda x, p: np.array([p[0] * x[0] - x[0] ** 3]), 1, 1)
    b = continue_equilibrium(s, [0.0], [-0.5], 0, OPT)
    assert [sp.type for sp in b.special_points] == [PointType.BP]
    bp = b.special_points[0]
    assert bp.status is PointStatus.LOCATED and abs(bp.parameter["p0"]) < 1e-8
    assert np.array_equal(b.stable, b.parameter < 0)


def test_neutral_saddle_is_not_hopf():
    # eigenvalues 1 + mu and -1 (real: mu = 0 is a neutral saddle) and a complex pair mu - 0.5 +- 2i
    def rhs(x, p):
        m = p[0]
        return np.array([(1 + m) * x[0], -x[1], (m - 0.5) * x[2] - 2 * x[3], 2 * x[2] + (m - 0.5) * x[3]])
    b = continue_equilibrium(ODESystem(rhs, 4, 1), np.zeros(4), [-0.8], 0, OPT)
    types = [sp.type for sp in b.special_points]
    assert types == [PointType.HB]            # only the complex pair crossing at mu = 0.5
    assert b.special_points[0].parameter["p0"] == pytest.approx(0.5, abs=1e-8)
    assert b.special_points[0].data["frequency"] == pytest.approx(2.0, rel=1e-10)


def test_bracketed_only_with_estimate_and_detection_off():
    s = ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2]), 1, 1)
    b = continue_equilibrium(s, [0.9], [0.8], 0, OPT.replace(detection="estimate"))
    assert [sp.status for sp in b.special_points] == [PointStatus.BRACKETED]
    lo, hi = b.special_points[0].bracket
    k = b.special_points[0].index
    assert lo == pytest.approx(b.arclength[k]) and hi == pytest.approx(b.arclength[k + 1])
    assert continue_equilibrium(s, [0.9], [0.8], 0, OPT.replace(detection="off")).special_points == []


def test_bad_input_and_failed_start():
    s = ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2]), 1, 1)
    with pytest.raises(ValueError, match="x0"):
        continue_equilibrium(s, [0.0, 1.0], [0.0], 0, OPT)
    with pytest.raises(ValueError, match="unknown parameter 'zz'"):
        continue_equilibrium(s, [1.0], [1.0], "zz", OPT)
    s2 = ODESystem(lambda x, p: np.array([x[0] ** 2 + 1.0 + 0 * p[0]]), 1, 1)
    with pytest.raises(StartPointError, match="no equilibrium near the start guess"):
        continue_equilibrium(s2, [0.5], [0.0], 0, OPT)


def test_state_bounds_stop_names_the_state():
    def f(x, p):
        if not -0.3 <= np.real(x[0]) <= 0.4:          # like a table: refuses to extrapolate
            raise ValueError(f"alpha = {np.real(x[0])} outside the table")
        return np.array([p[0] - x[0] - 0.1 * x[0] ** 3])
    s = ODESystem(f, 1, 1, state_names=("alpha",), state_bounds=(np.array([-0.3]), np.array([0.4])))
    b = continue_equilibrium(s, [0.0], [0.0], 0, OPT)
    assert b.stop_reason == "-1: state bound: alpha = -0.3 reached; +1: state bound: alpha = 0.4 reached"
    assert b.states[0, 0] == pytest.approx(-0.3, abs=1e-14) and b.states[-1, 0] == pytest.approx(0.4, abs=1e-14)
    assert abs(f(b.states[-1], [b.parameter[-1]])[0]) < 1e-12


@pytest.mark.parametrize("c", [0.5, -0.5])
def test_lyapunov_through_a_slaved_stable_mode(c):
    # z is slaved to z = c r^2 on the centre manifold, so the reduced cubic coefficient is c: l1 = 2 c / omega
    om = 1.3

    def rhs(x, p):
        X, Y, Z = x
        return np.array([p[0] * X - om * Y + X * Z, om * X + p[0] * Y + Y * Z, -Z + c * (X * X + Y * Y)])
    b = continue_equilibrium(ODESystem(rhs, 3, 1), np.zeros(3), [-0.4], 0, OPT)
    hb = [sp for sp in b.special_points if sp.type == PointType.HB]
    assert len(hb) == 1
    assert hb[0].data["lyapunov"] == pytest.approx(2 * c / om, rel=1e-6)


def test_vertical_segment_without_spurious_points():
    # p = w(x1) with w = 0 on [-1, 1]: the branch is vertical there (p constant, x moving)
    def w(x):
        return np.where(np.abs(x) <= 1, 0.0, np.sign(x) * (np.abs(x) - 1) ** 3)

    def rhs(x, p):
        xr = np.real(x[0])
        dw = 0.0 if abs(xr) <= 1 else 3 * (abs(xr) - 1) ** 2
        return np.array([p[0] - w(xr) - dw * (x[0] - xr), -x[1] + x[0]])   # complex-step friendly
    s = ODESystem(rhs, 2, 1)
    o = ContinuationOptions(ds=0.05, ds_max=0.1, p_min=-0.2, p_max=0.2, max_steps=300)
    b = continue_equilibrium(s, [-1.5, -1.5], [w(-1.5)], 0, o)
    on = np.abs(b.states[:, 0]) < 0.99
    assert on.sum() > 15 and np.max(np.abs(b.parameter[on])) < 1e-12 and np.ptp(b.states[on, 0]) > 1.8
    assert b.special_points == []


def test_options_as_mapping_and_bad_type():
    s = ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2]), 1, 1)
    b = continue_equilibrium(s, [0.9], [0.8], 0, {"ds": 0.05, "ds_max": 0.2, "p_min": -1.0, "p_max": 2.0})
    assert [sp.type for sp in b.special_points] == [PointType.LP]
    with pytest.raises(ValueError, match="unknown key"):
        continue_equilibrium(s, [0.9], [0.8], 0, {"dss": 0.05})
    with pytest.raises(TypeError, match="ContinuationOptions or a mapping"):
        continue_equilibrium(s, [0.9], [0.8], 0, 0.05)
