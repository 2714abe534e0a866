"""Floquet multipliers of collocation orbits against a shooting oracle; period doubling on Rossler."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from f4bif.results import PointStatus, PointType
from f4bif.periodic import HopfStart, OrbitStart, PeriodicOptions, continue_periodic
from support.periodic_problems import hopf_with_stable_modes, rossler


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


def test_period_doubled_family_from_the_pd_point():
    from f4bif.periodic import pd_start

    s = rossler()
    start = settled_orbit(s, np.array([0.2, 0.2, 2.5]), np.array([1.0, 1.0, 0.0]))
    b = continue_periodic(s, start, "c", PeriodicOptions(ntst=40, ds=0.05, ds_max=0.5, max_steps=30,
                                                         p_max=3.2, detect={"PD"}))
    pd = b.special_points[0]
    ps = pd_start(s, pd, "c", ntst=80)
    assert abs(ps.multiplier + 1.0) < 1e-6
    assert ps.period == pytest.approx(2 * pd.data["period"], rel=1e-14)
    b2 = continue_periodic(s, ps, "c", PeriodicOptions(ntst=80, ds=0.02, ds_max=0.3, max_steps=60, p_max=4.2,
                                                       detect={"PD"}))
    assert b2.parameter[0] == pytest.approx(pd.parameter["c"], abs=1e-12)
    assert np.all(np.diff(b2.parameter) > 0)                    # supercritical flip: the new family grows in c
    np.testing.assert_allclose(b2.period[:3], 2 * pd.data["period"], rtol=1e-2)
    # genuinely period two: the two traversals separate (the first orbit is the period-one orbit twice)
    half = (b2.profiles.shape[1] - 1) // 2
    split = np.abs(b2.profiles[:, :half] - b2.profiles[:, half:2 * half]).max(axis=(1, 2))
    assert split[0] < 1e-10 and split[1] > 1e-2 and np.all(np.diff(split[1:6]) > 0)
    assert b2.stable[1:5].all()
    # the flip's normal form says the same: c < 0, a stable period-two family on the side where the
    # period-one orbit is unstable
    from f4bif.periodic.normal_forms import point_normal_form
    nf = point_normal_form(s, pd)
    assert nf.criticality == "supercritical" and abs(nf.multiplier + 1.0) < 1e-6
    assert np.max(b2.trivial_multiplier_error) < 1e-6
    # the next flip of the cascade, checked by shooting
    pd2 = [sp for sp in b2.special_points if sp.type == PointType.PD]
    assert len(pd2) == 1 and pd2[0].status == PointStatus.LOCATED
    c2 = pd2[0].parameter["c"]
    assert 3.6 < c2 < 4.0
    mu_sh, xend = shooting_multipliers(s, pd2[0].state, np.array([0.2, 0.2, c2]), pd2[0].data["period"])
    np.testing.assert_allclose(xend, pd2[0].state, atol=1e-6)
    assert np.min(np.abs(mu_sh + 1.0)) < 1e-5
