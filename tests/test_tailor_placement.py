"""Eigenvalue-placement continuation: drag a real eigenvalue to a target, then hold it there."""

import numpy as np
import pytest

from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.tailoring.placement import drag_eigenvalue, hold_eigenvalue

OPT = ContinuationOptions(ds=0.05, ds_max=0.2, max_steps=300, newton_tol=1e-11)


def _f(x, par):
    # equilibrium x0 = p + 0.1 u, x1 = 0; eigenvalues -1 and u + x0 (= 1.1 u + p)
    p, u = par[0], par[1]
    return np.array([p + 0.1 * u - x[0], (u + x[0]) * x[1] - x[1] ** 3])


SYS = ODESystem(_f, 2, 2, par_names=("p", "u"))


def test_drag_through_a_crossing_keeps_the_same_eigenvalue():
    p0, u0 = 0.2, -2.0                  # selected eigenvalue 1.1 u0 + p0 = -2.0 (the other is -1)
    x0 = np.array([p0 + 0.1 * u0, 0.0])
    br = drag_eigenvalue(SYS, x0, [p0, u0], "u", target=0.5, options=OPT, select=-2.0)
    assert br.parameter[-1] == pytest.approx(0.5, abs=1e-12)
    u = br.extra["u"]
    # analytic: 1.1 u + p0 = tau along the whole drag, even across the crossing with -1
    np.testing.assert_allclose(1.1 * u + p0, br.parameter, atol=1e-10)
    np.testing.assert_allclose(br.extra["lambda_selected"].real, br.parameter, atol=1e-10)
    assert br.parameter.min() < -1.5 and "p_max" in br.stop_reason


def test_hold_traces_the_two_parameter_curve():
    tau = 0.4       # (tau = 0 would make x1 = 0 a line of branch points: a singular extended system)
    p0 = 0.3
    u0 = (tau - p0) / 1.1
    x0 = np.array([p0 + 0.1 * u0, 0.0])
    br = hold_eigenvalue(SYS, x0, [p0, u0], "u", "p", tau, OPT.replace(p_min=-1.0, p_max=1.0), select=tau)
    np.testing.assert_allclose(1.1 * br.extra["u"] + br.parameter, tau, atol=1e-10)
    assert br.parameter.min() == pytest.approx(-1.0) and br.parameter.max() == pytest.approx(1.0)
    for x, p, u in zip(br.states, br.parameter, br.extra["u"]):
        assert np.max(np.abs(_f(x, np.array([p, u])))) < 1e-10


def test_placement_on_a_coupled_system_against_computed_eigenvalues():
    def f(x, par):
        p, u = par
        return np.array([-x[0] + x[1] + p, u * x[0] - 2 * x[1] + 0.3 * x[0] ** 2, -x[2] + x[0] * x[1]])
    sys = ODESystem(f, 3, 2, par_names=("p", "u"))
    x0 = np.zeros(3)
    br = drag_eigenvalue(sys, x0, [0.0, 0.0], "u", target=-0.2, options=OPT, select=0)
    x, u = br.states[-1], br.extra["u"][-1]
    ev = np.linalg.eigvals(sys.dfdx(x, np.array([0.0, u])))
    assert np.min(np.abs(ev - (-0.2))) < 1e-10
    hold = hold_eigenvalue(sys, x, [0.0, u], "u", "p", -0.2, OPT.replace(p_min=-0.5, p_max=0.5), select=-0.2)
    for x, p, u in zip(hold.states[::5], hold.parameter[::5], hold.extra["u"][::5]):
        ev = np.linalg.eigvals(sys.dfdx(x, np.array([p, u])))
        assert np.min(np.abs(ev.real + 0.2)) < 1e-9
    assert hold.n_points > 5


def test_bad_selection_raises():
    with pytest.raises(ValueError, match="`select` index 5"):
        drag_eigenvalue(SYS, [0.0, 0.0], [0.0, -1.0], "u", 0.0, OPT, select=5)
    with pytest.raises(ValueError, match="cannot also be the free parameter"):
        hold_eigenvalue(SYS, [0.0, 0.0], [0.0, -1.0], "u", "u", 0.0, OPT)
