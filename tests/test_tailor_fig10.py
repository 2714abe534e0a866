"""Figure 10 pipeline: all branches of the scheduled system and the spin-branch stability row (T7)."""

import numpy as np
import pytest

from f4bif.calibration.branches import label_branches
from f4bif.figures import fig10_scheduled_all
from f4bif.figures.fig8_scheduled import run_scheduled_case

DEG = np.pi / 180


@pytest.fixture(scope="module")
def run10(tmp_path_factory):
    d = tmp_path_factory.mktemp("results10")
    study = run_scheduled_case("fig10_scheduled_all", d)
    return d, study.run, study.schedule


def test_branches_are_equilibria_of_the_scheduled_system(run10):
    from f4bif.model import Aircraft
    _, res, sched = run10
    assert len(res.branches) >= 3
    ac = Aircraft.from_config(order=8)
    u0 = ac.controls({"delta_stab": -2 * DEG})
    for b in res.branches:
        for k in range(0, b.n_points, max(1, b.n_points // 5)):
            u = u0.copy()
            u[0] = b.parameter[k]
            f = ac.f(b.states[k], sched.apply(b.states[k], u))
            assert np.max(np.abs(f)) < 1e-7, (b.id, k)


def test_spin_branches_and_row(run10):
    d, res, _ = run10
    label_branches(res.branches)
    spins = fig10_scheduled_all.spin_branches(res.branches)
    assert spins, "discovery found no spin branch"
    info = [fig10_scheduled_all.describe(b) for b in spins]
    for b, s in zip(spins, info):
        assert s["n_stable"] == int(np.sum(b.stable))
        assert np.all(np.abs(b.states[:, 0]) + np.abs(b.states[:, 2]) > 0)
    rows = fig10_scheduled_all.run(d)
    stable_c = [s for s in info if s["label"] == "C" and s["n_stable"]]
    assert rows[0].id == "T7" and rows[0].passed == bool(stable_c)
    # reconstruction 2.0: part of the steep spin is stable under the schedule, at alpha 47-50 deg, on the
    # stretch between two located folds of the branch
    assert stable_c, [(s["label"], s["alpha"], s["min_max_re"]) for s in info]
    lo, hi = stable_c[0]["stable_alpha"]
    assert 40.0 <= lo < hi <= 55.0
    assert any(lo - 1.0 <= a <= hi + 1.0 for _, a in stable_c[0]["folds"])


def test_original_system_comparison_has_the_spins_too(run10):
    d, _, _ = run10
    orig = fig10_scheduled_all.original_spins(d)
    assert orig, "no spin branch of the original system"
    # the original system's spins have no stable point (paper §4, T3): min over each branch of max Re > 0
    assert all(o["n_stable"] == 0 and o["min_max_re"] > 0 for o in orig), orig
