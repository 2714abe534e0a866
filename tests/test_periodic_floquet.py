"""Floquet multipliers of collocation orbits against a shooting oracle; period doubling on Rossler."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from f4bif.continuation.types import PointStatus, PointType
from f4bif.periodic import HopfStart, OrbitStart, PeriodicOptions, continue_periodic
from f4bif.periodic.problems import hopf_with_stable_modes, rossler


def shooting_multipliers(system, x0, par, T):
    """Oracle: eigenvalues of the monodromy matrix from the variational equations (solve_ivp)."""
    n = system.n

    def rhs(t, z):
        x, Phi = z[:n], z[n:].reshape(n, n)
        return np.concatenate([system.f(x, par), (system.dfdx(x, par) @ Phi).ravel()])

    sol = solve_ivp(rhs, (0, T), np.concatenate([x0, np.eye(n).ravel()]), rtol=1e-11, atol=1e-12,
                    method="DOP853")
    M = sol.y[n:, -1].reshape(n, n)
    return np.linalg.eigvals(M), sol.y[:n, -1]


def settled_orbit(system, par, x_init, t_settle=400.0, n=200):
    sol = solve_ivp(lambda t, x: system.f(x, par), (0, t_settle), x_init, rtol=1e-10, atol=1e-12)
    x0 = sol.y[:, -1]
    f0 = system.f(x0, par)

    def ev(t, x):
        return np.dot(system.f(x0, par), x - x0)
    ev.direction = 1.0
    s2 = solve_ivp(lambda t, x: system.f(x, par), (0, 60), x0 + 1e-9 * f0, rtol=1e-11, atol=1e-12,
                   events=ev, dense_output=True)
    T = s2.t_events[0][0]
    tt = np.linspace(0, 1, n, endpoint=False)
    return OrbitStart(tt, s2.sol(tt * T).T, T, par)


def test_multipliers_match_shooting_oracle():
    s = hopf_with_stable_modes(8, 5.5)
    b = continue_periodic(s, HopfStart(np.zeros(8), np.array([0.0])), "mu",
                          PeriodicOptions(ntst=40, ds=0.1, ds_max=0.3, max_steps=8))
    k = b.n_points - 1
    par = np.array([b.parameter[k]])
    mu_sh, xend = shooting_multipliers(s, b.profiles[k, 0], par, b.period[k])
    np.testing.assert_allclose(xend, b.profiles[k, 0], atol=1e-7)      # it is periodic
    mu_c = b.multipliers[k]
    assert abs(mu_c[0] - 1) < 1e-6
    for m in mu_c:
        assert np.min(np.abs(mu_sh - m)) < 1e-6 * max(1.0, abs(m))


def test_rossler_period_doubling_from_a_simulated_orbit():
    s = rossler()
    par = np.array([0.2, 0.2, 2.5])
    start = settled_orbit(s, par, np.array([1.0, 1.0, 0.0]))
    b = continue_periodic(s, start, "c", PeriodicOptions(ntst=40, ds=0.05, ds_max=0.5, max_steps=30,
                                                         p_max=3.2, detect={"PD"}))
    assert b.parameter[0] == pytest.approx(2.5, abs=1e-12)
    pd = [sp for sp in b.special_points if sp.type == PointType.PD]
    assert len(pd) == 1 and pd[0].status == PointStatus.LOCATED
    c_pd = pd[0].parameter["c"]
    assert 2.80 < c_pd < 2.86
    # oracle: shooting on the located orbit has a multiplier -1
    par_pd = np.array([0.2, 0.2, c_pd])
    mu_sh, xend = shooting_multipliers(s, pd[0].state, par_pd, pd[0].data["period"])
    np.testing.assert_allclose(xend, pd[0].state, atol=1e-6)
    assert np.min(np.abs(mu_sh + 1.0)) < 1e-5
    assert np.max(b.trivial_multiplier_error) < 1e-6
    assert b.stable[b.parameter < c_pd - 1e-3].all() and not b.stable[b.parameter > c_pd + 1e-3].any()
