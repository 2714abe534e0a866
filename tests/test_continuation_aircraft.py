"""The engine on the F-4 model: symmetric branch with a located Hopf point, and discovery of other branches.

Only engine properties are asserted (equilibria to tolerance, located points, mirror images), not the
calibration targets, which belong to the model's tests.
"""

import numpy as np
import pytest

from f4bif.continuation.discovery import discover_branches
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.results import PointStatus, PointType
from f4bif.units import DEG

model = pytest.importorskip("f4bif.model")


@pytest.fixture(scope="module")
def aircraft_system():
    ac = model.Aircraft.from_config(order=8)
    s = ac.as_system(free="delta_stab", controls={"delta_stab": -2.0 * DEG, "thrust": 60000.0})
    par0 = np.array(s.meta["par0"], float)
    return ac, s, par0, ac.trim(par0)


def test_symmetric_branch_hopf_located(aircraft_system):
    ac, s, par0, x0 = aircraft_system
    o = ContinuationOptions(ds=0.01, ds_max=0.5, p_min=-21 * DEG, p_max=-2 * DEG, eigenvectors=True)
    b = continue_equilibrium(s, x0, par0, "delta_stab", o, directions=(-1,))
    assert b.stop_reason == "-1: p_min (delta_stab = -21 deg) reached"   # display units of the aircraft
    par = par0.copy()
    res = []
    for x, p in zip(b.states, b.parameter):
        par[0] = p
        res.append(np.max(np.abs(s.rhs(x, par))))
    assert max(res) < 1e-8
    # symmetric: p, r, beta, phi stay zero
    assert np.max(np.abs(b.states[:, [0, 2, 4, 6]])) < 1e-10
    hbs = [sp for sp in b.special_points if sp.type == PointType.HB]
    assert hbs and all(sp.status is PointStatus.LOCATED for sp in hbs)
    hb = hbs[0]
    par[0] = hb.parameter["delta_stab"]
    w = np.linalg.eigvals(s.dfdx(hb.state, par))
    crit = w[np.argmin(np.abs(w - 1j * hb.data["frequency"]))]
    assert abs(crit.real) < 1e-8 and hb.data["frequency"] > 0
    assert np.isfinite(hb.data["lyapunov"]) and hb.data["lyapunov"] != 0.0
    # stability changes at the Hopf point
    k = hb.index
    assert b.n_unstable[k] != b.n_unstable[k + 1]


def test_discovery_on_the_aircraft(aircraft_system):
    ac, s, par0, _ = aircraft_system
    lo = np.array([-2.0, -2.0, -3.0, -80 * DEG, -30 * DEG, 20.0, -np.pi, -np.pi / 2])
    hi = np.array([2.0, 2.0, 3.0, 100 * DEG, 30 * DEG, 300.0, np.pi, np.pi / 2])
    o = ContinuationOptions(ds=0.01, ds_max=0.5, max_steps=150)
    stats = {}
    bs = discover_branches(s, "delta_stab", (-21 * DEG, -2 * DEG), o, n_seeds=24, n_par=2, par0=par0,
                           bounds=(lo, hi), stats=stats, switch=False)
    assert len({b.id for b in bs}) == len(bs) >= 2
    par = par0.copy()
    for b in bs:
        for k in (0, b.n_points // 2, b.n_points - 1):
            par[0] = b.parameter[k]
            assert np.max(np.abs(s.rhs(b.states[k], par))) < 1e-8
        if "mirror_of" in b.options:
            orig = next(o_ for o_ in bs if o_.id == b.options["mirror_of"])
            assert np.allclose(b.states, np.array([ac.mirror_state(x) for x in orig.states]))
    assert stats["time_total_s"] < 60
