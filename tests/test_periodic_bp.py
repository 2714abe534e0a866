"""Branch points of cycles: a symmetry-breaking pitchfork of periodic orbits, detected, located and switched.

The problem (closed form): a Hopf normal form in (x, y) whose cycle is symmetric under z -> -z,

    x' = (mu + z^2/2) x - (1 + z^2) y - x r^2,   y' = (1 + z^2) x + (mu + z^2/2) y - y r^2,
    z' = (mu - MU0) z - z^3,                       r^2 = x^2 + y^2.

The family from the Hopf point at mu = 0 has z = 0, r^2 = mu, period 2 pi; its z multiplier
exp(2 pi (mu - MU0)) crosses +1 at mu = MU0: a pitchfork of cycles. The bifurcating family has
z = +-sqrt(mu - MU0), r^2 = mu + (mu - MU0)/2 and period 2 pi / (1 + mu - MU0).
"""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.periodic import BPStart, HopfStart, PeriodicOptions, bp_start, continue_periodic
from f4bif.results import PointStatus, PointType
from support.periodic_problems import quintic_hopf
from support.pitchfork_cycles import HOPF, MU0, SYSTEM


def _options(**kw):
    base = dict(ntst=20, ncol=4, ds=0.05, ds_max=0.1, max_steps=40, p_max=1.0)
    base.update(kw)
    return PeriodicOptions(**base)


@pytest.fixture(scope="module")
def family():
    return continue_periodic(SYSTEM, HOPF, "mu", _options(detect={"LPC", "PD", "NS", "BP"}))


def test_bp_is_off_by_default():
    assert PointType.BP not in PeriodicOptions().detect
    assert PointType.BP in PeriodicOptions(detect={"bp"}).detect
    b = continue_periodic(SYSTEM, HOPF, "mu", _options())
    assert not [sp for sp in b.special_points if sp.type == PointType.BP]


def test_pitchfork_of_cycles_located(family):
    bps = [sp for sp in family.special_points if sp.type == PointType.BP]
    assert len(bps) == 1, family.special_points
    bp = bps[0]
    assert bp.status == PointStatus.LOCATED
    assert abs(bp.parameter["mu"] - MU0) < 1e-6
    mu = bp.data["multipliers"]
    assert np.sum(np.abs(mu - 1.0) < 1e-4) == 2          # the trivial multiplier and the critical one
    assert abs(bp.data["period"] - 2 * np.pi) < 1e-8
    assert abs(bp.data["state_max"][0] - np.sqrt(MU0)) < 1e-6
    assert np.all(np.abs(bp.data["profile"][:, 2]) < 1e-10)   # on the symmetric family z = 0


def test_bp_start_direction_breaks_the_symmetry(family):
    bp = next(sp for sp in family.special_points if sp.type == PointType.BP)
    st = bp_start(SYSTEM, bp, "mu")
    assert isinstance(st, BPStart)
    assert abs(st.multiplier - 1.0) < 1e-4
    # the null vector orthogonal to the branch tangent: z only (constant along the orbit)
    assert abs(st.d_par) < 1e-8 and abs(st.d_period) < 1e-8
    np.testing.assert_allclose(st.direction[:, 2], 1.0, atol=1e-8)
    assert np.abs(st.direction[:, :2]).max() < 1e-8
    with pytest.raises(ValueError, match="BP"):
        bp_start(SYSTEM, family.special_points[0].__class__(PointType.PD, 0, {"mu": 0.5}, np.zeros(3),
                                                            PointStatus.LOCATED), "mu")


@pytest.mark.parametrize("direction", [1, -1])
def test_switched_family_matches_closed_form(family, direction):
    bp = next(sp for sp in family.special_points if sp.type == PointType.BP)
    b = continue_periodic(SYSTEM, bp_start(SYSTEM, bp, "mu", ntst=20), "mu", _options(direction=direction))
    assert b.parameter[-1] == pytest.approx(1.0)
    far = b.parameter > MU0 + 0.05
    assert np.sum(far) >= 5
    mu = b.parameter[far]
    z_exact = direction * np.sqrt(mu - MU0)
    np.testing.assert_allclose(b.state_max[far, 2], z_exact, rtol=0, atol=1e-6)
    np.testing.assert_allclose(b.state_min[far, 2], z_exact, rtol=0, atol=1e-6)
    np.testing.assert_allclose(b.state_max[far, 0], np.sqrt(mu + (mu - MU0) / 2), rtol=0, atol=1e-6)
    np.testing.assert_allclose(b.period[far], 2 * np.pi / (1 + mu - MU0), rtol=1e-6)
    # on the bifurcating family the z multiplier is exp(-2 (mu - MU0) T): the orbits are stable
    assert np.all(b.stable[far])


def test_no_bp_at_a_fold_of_cycles():
    # at the fold of quintic_hopf (mu = -1/4) a second multiplier reaches +1 too, but the extended
    # Jacobian stays regular: an LPC, no BP
    opts = PeriodicOptions(ntst=20, ncol=4, ds=0.05, ds_max=0.1, max_steps=40,
                           p_max=0.5, detect={"LPC", "BP"})
    b = continue_periodic(quintic_hopf(), HopfStart(np.zeros(2), np.array([0.0])), "mu", opts)
    types = [sp.type for sp in b.special_points]
    assert types == [PointType.LPC], b.special_points
