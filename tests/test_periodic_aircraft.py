"""Wing rock of the F-4 model: cycles from the Hopf point of the symmetric branch to the torus point, checked
against a shooting oracle (monodromy matrix from the variational equations)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.results import PointStatus, PointType
from f4bif.model import Aircraft
from f4bif.periodic import PeriodicOptions, continue_periodic
from f4bif.units import DEG


@pytest.fixture(scope="module")
def wing_rock():
    ac = Aircraft.from_config(order=8)
    sysm = ac.as_system(free="delta_stab", controls={"delta_stab": -5 * DEG, "thrust": 60e3})
    par0 = np.array(sysm.meta["par0"], float)
    x0 = ac.trim(par0, x_guess=ac.default_state(alpha=15 * DEG, u=par0))
    eq = continue_equilibrium(sysm, x0, par0, "delta_stab",
                              ContinuationOptions(ds=0.05, ds_max=1.0, max_steps=400, p_min=-21 * DEG,
                                                  p_max=0.0), directions=(-1,))
    hb = sorted((s for s in eq.special_points if s.type == PointType.HB), key=lambda s: s.index)
    assert hb, "no Hopf point on the symmetric branch"
    opts = PeriodicOptions(ntst=50, ncol=4, ds=0.01, ds_max=0.2, max_steps=300, p_min=-21 * DEG, p_max=0.0,
                           stop_on={"NS"})
    fam = continue_periodic(sysm, hb[0], "delta_stab", opts, par=par0)
    return sysm, hb[0], fam


def shooting(sysm, x0, par, T):
    n = sysm.n

    def rhs(t, z):
        x, Phi = z[:n], z[n:].reshape(n, n)
        return np.concatenate([sysm.f(x, par), (sysm.dfdx(x, par) @ Phi).ravel()])
    sol = solve_ivp(rhs, (0, T), np.concatenate([x0, np.eye(n).ravel()]), rtol=1e-10, atol=1e-12, method="DOP853")
    return sol.y[:n, -1], np.linalg.eigvals(sol.y[n:, -1].reshape(n, n))


def test_family_starts_at_the_hopf_point_and_is_roll_dominated(wing_rock):
    sysm, hb, fam = wing_rock
    assert fam.n_points > 20
    assert fam.parameter[0] == pytest.approx(hb.parameter["delta_stab"], abs=1e-12)
    assert fam.period[0] == pytest.approx(2 * np.pi / hb.data["frequency"], rel=1e-10)
    assert np.max(fam.trivial_multiplier_error) < 2e-2          # NTST = 50 on a C2 spline model (O(h^3))
    names = list(fam.state_names)
    amp = fam.state_max[-1] - fam.state_min[-1]
    p, q, r = (amp[names.index(k)] for k in ("p", "q", "r"))
    assert p > 5 * max(q, r)
    # stable cycles exist before the torus point
    assert fam.stable[1:].sum() >= 5


def test_multipliers_agree_with_shooting(wing_rock):
    """The last orbit of the family (the torus point when one is reached: whether it is, and where, is
    the calibration's target T2, judged in fig2) against the shooting oracle."""
    sysm, hb, fam = wing_rock
    ns = [s for s in fam.special_points if s.type == PointType.NS]
    if ns:
        assert ns[0].status == PointStatus.LOCATED
        x0, par, T, mu = ns[0].state, np.array(ns[0].data["par"], float), ns[0].data["period"], ns[0].data["multipliers"]
    else:
        k = fam.n_points - 1
        par = np.array(sysm.meta["par0"], float)
        par[0] = fam.parameter[k]
        x0, T, mu = fam.profiles[k, 0], fam.period[k], fam.multipliers[k]
    xend, mu_sh = shooting(sysm, x0, par, T)
    np.testing.assert_allclose(xend, x0, atol=1e-4)            # periodic (NTST = 50 discretisation error)
    for m in mu[np.abs(mu) > 0.05]:
        assert np.min(np.abs(mu_sh - m)) < 5e-3
    if ns:
        crit = mu_sh[np.abs(mu_sh.imag) > 1e-3]
        assert crit.size >= 2 and np.min(np.abs(np.abs(crit) - 1.0)) < 2e-3
