"""Guards on user systems, user points (UZ), exact ends on every bound, parameter scales and weights, long
periods and the BT point of a Hopf curve: each checked against a closed form."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from f4bif.continuation.codim2.curves import continue_fold, continue_hopf
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.io.points import points_json
from f4bif.periodic.continue_ import LongPeriodWarning, continue_periodic
from f4bif.periodic.hopf_start import HopfStart
from f4bif.periodic.options import PeriodicOptions
from f4bif.results import PointStatus, PointType


def fold_system(exp=np.exp):
    """x0' = p - x0^2, x1' = exp(-x0) - x1: a fold at p = 0 (x0 = +-sqrt(p) on the branch)."""
    return ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2 + 0 * x[1], exp(-x[0]) - x[1]]), 2, 1,
                     par_names=("alpha",))


def hopf_system(b=-0.9):
    """Hopf normal form with amplitude-dependent frequency: r' = r (mu - r^2), theta' = 1 + b r^2; the
    orbits r = sqrt(mu) have period 2 pi / (1 + b mu)."""
    def f(x, p):
        mu = p[0]
        r2 = x[0] ** 2 + x[1] ** 2
        w = 1.0 + b * r2
        return np.array([mu * x[0] - w * x[1] - r2 * x[0], w * x[0] + mu * x[1] - r2 * x[1]])
    return ODESystem(f, 2, 1, par_names=("alpha",))


# ---------------------------------------------------------------- A. guards
def test_math_exp_rhs_is_rejected_with_its_cause():
    with pytest.raises(ValueError, match=r"disagrees with finite differences.*d f\[x1\] / d x0.*math\.\*"):
        continue_equilibrium(fold_system(math.exp), [1.0, math.exp(-1.0)], [1.0], 0)


def test_abs_and_wrong_user_jacobian_are_rejected():
    sysm = ODESystem(lambda x, p: np.array([p[0] - abs(x[0]) * x[0]]), 1, 1)
    with pytest.raises(ValueError, match="abs"):
        continue_equilibrium(sysm, [1.0], [1.0], 0)
    wrong = ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2]), 1, 1, jac_x=lambda x, p: np.array([[-1.0]]))
    with pytest.raises(ValueError, match="given jac_x does not match f"):
        continue_equilibrium(wrong, [1.0], [1.0], 0)
    # the check can be switched off; a kink (two one-sided slopes) is not a mismatch
    continue_equilibrium(sysm, [1.0], [1.0], 0, ContinuationOptions(check_jacobian=False, max_steps=3))
    kink = ODESystem(lambda x, p: np.array([p[0] - x[0] - np.where(x[0].real > 0, x[0], 0 * x[0])]), 1, 1)
    kink.check_jacobians([0.0], [0.0])


def test_generic_parameter_named_alpha_is_not_shown_in_degrees():
    sysm = hopf_system(0.0)
    pb = continue_periodic(sysm, HopfStart(np.zeros(2), np.array([0.0]), 1.0), 0,
                           PeriodicOptions(ntst=10, p_max=0.3, ds=0.05, ds_max=0.1, max_steps=50))
    assert pb.stop_reason.startswith("parameter left [-inf, 0.3] (ends at 0.3)"), pb.stop_reason
    assert "deg" not in pb.stop_reason


# ---------------------------------------------------------------- B. user points
def test_user_points_and_functions_on_an_equilibrium_branch():
    o = ContinuationOptions(p_min=-1, p_max=2, user_points=(0.5, ("alpha", 1.5)),
                            user_functions={"x1 = 0.5": lambda x, p: x[1] - 0.5})
    br = continue_equilibrium(fold_system(), [1.0, math.exp(-1.0)], [1.0], 0, o)
    uz = [sp for sp in br.special_points if sp.type == PointType.UZ]
    assert sorted(sp.data["label"] for sp in uz) == ["alpha = 0.5", "alpha = 0.5", "alpha = 1.5", "alpha = 1.5",
                                                     "x1 = 0.5"]
    for sp in uz:
        p, x = sp.parameter["alpha"], sp.state
        assert br.parameter[sp.index] == p and np.array_equal(br.states[sp.index], x)   # a point of the branch
        assert abs(p - x[0] ** 2) < 1e-12                                              # on the branch
        if sp.data["label"].startswith("alpha"):
            assert p == pytest.approx(float(sp.data["label"].split("= ")[1]), abs=1e-12)
    fn = [sp for sp in uz if sp.data["label"] == "x1 = 0.5"][0]
    assert fn.state[0] == pytest.approx(math.log(2.0), abs=1e-10) and fn.parameter["alpha"] == pytest.approx(
        math.log(2.0) ** 2, abs=1e-10)
    assert json.loads(json.dumps(points_json([br], []), default=str))


def test_stop_at_user_points_ends_on_them():
    o = ContinuationOptions(p_min=-1, p_max=2, user_points=(0.5, 1.5), stop_at_user_points=True)
    br = continue_equilibrium(fold_system(), [1.0, math.exp(-1.0)], [1.0], 0, o)
    assert br.stop_reason == "-1: user point alpha = 0.5 reached; +1: user point alpha = 1.5 reached"
    assert br.parameter[0] == pytest.approx(0.5, abs=1e-12) and br.parameter[-1] == pytest.approx(1.5, abs=1e-12)
    with pytest.raises(ValueError, match="not the free parameter"):
        continue_equilibrium(fold_system(), [1.0, math.exp(-1.0)], [1.0], 0,
                             ContinuationOptions(user_points=(("beta", 1.0),)))


def cusp_system():
    """x' = a + b x - x^3: the fold curve is b = 3 x^2, a = -2 x^3."""
    return ODESystem(lambda x, p: np.array([p[0] + p[1] * x[0] - x[0] ** 3]), 1, 2, par_names=("a", "b"))


def test_user_points_of_both_parameters_on_a_fold_curve():
    x0 = 0.5
    o = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=400, p_min=-1, p_max=1,
                            user_points=(("b", 0.27), -0.016), stop_at_user_points=False)
    br = continue_fold(cusp_system(), [x0], [-2 * x0 ** 3, 3 * x0 ** 2], ("a", "b"), o, p2_range=(-0.5, 1.0))
    uz = [sp for sp in br.special_points if sp.type == PointType.UZ]
    got = sorted((sp.data["label"], round(sp.state[0], 9)) for sp in uz)
    assert got == [("a = -0.016", 0.2), ("b = 0.27", -0.3), ("b = 0.27", 0.3)], got
    for sp in uz:
        x = sp.state[0]
        assert abs(sp.parameter["b"] - 3 * x ** 2) < 1e-10 and abs(sp.parameter["a"] + 2 * x ** 3) < 1e-10


# ---------------------------------------------------------------- C. exact ends
def test_two_parameter_run_ends_on_the_second_parameters_bound():
    x0 = 0.4
    o = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=400, p_min=-1, p_max=1, exact_ends=True)
    br = continue_fold(cusp_system(), [x0], [-2 * x0 ** 3, 3 * x0 ** 2], ("a", "b"), o, p2_range=(-0.5, 0.6))
    assert br.stop_reason == "-: bound b = 0.6 reached; +: bound b = 0.6 reached"
    assert br.extra["b"][0] == pytest.approx(0.6, abs=1e-10) and br.extra["b"][-1] == pytest.approx(0.6, abs=1e-10)
    # the default (exact_ends False) keeps the end at the last point inside, as before
    br0 = continue_fold(cusp_system(), [x0], [-2 * x0 ** 3, 3 * x0 ** 2], ("a", "b"), o.replace(exact_ends=False),
                        p2_range=(-0.5, 0.6))
    assert "second parameter b left [-0.5, 0.6]" in br0.stop_reason and br0.extra["b"][-1] < 0.6


def test_periodic_run_ends_on_period_max_with_a_long_period_warning():
    sysm = hopf_system(-0.9)
    T_max = 2 * math.pi * 8
    with pytest.warns(LongPeriodWarning, match="homoclinic"):
        pb = continue_periodic(sysm, HopfStart(np.zeros(2), np.array([0.0]), 1.0), 0,
                               PeriodicOptions(ntst=20, ds=0.02, ds_max=0.5, max_steps=300, period_max=T_max))
    assert pb.stop_reason.startswith(f"period_max ({T_max:g}) reached; the period grew steadily"), pb.stop_reason
    assert pb.period[-1] == pytest.approx(T_max, rel=1e-9)
    mu = pb.parameter[-1]
    assert pb.period[-1] == pytest.approx(2 * math.pi / (1 - 0.9 * mu), rel=1e-6)      # the closed form
    assert pb.options["warnings"]


# ---------------------------------------------------------------- D. scales and weights
def test_par_scale_takes_few_steps_in_newtons():
    thrust = ODESystem(lambda x, p: np.array([p[0] / 1000.0 - x[0]]), 1, 1, par_names=("thrust",))
    runs = {c: continue_equilibrium(thrust, [0.0], [0.0], 0, ContinuationOptions(
        p_min=0, p_max=800, ds_max=0.5, max_steps=5000, par_scale=c), directions=(1,)) for c in (1.0, 1000.0)}
    assert runs[1.0].n_points > 1600 and runs[1000.0].n_points < 20
    for br in runs.values():
        assert br.parameter[-1] == 800.0 and br.states[-1, 0] == pytest.approx(0.8, abs=1e-12)


def test_max_steps_before_the_bound_says_so():
    br = continue_equilibrium(fold_system(), [1.0, math.exp(-1.0)], [1.0], 0,
                              ContinuationOptions(p_min=-1, p_max=2, max_steps=3), directions=(1,))
    assert br.stop_reason.startswith("+1: max_steps (3) reached: ends at ") and br.stop_reason.endswith(
        ", short of p_max (2)")


def test_periodic_weights_change_the_steps_not_the_orbits():
    sysm = hopf_system(-0.5)
    out = []
    for w in ((1.0, 1.0), (1.0, 10.0)):
        pb = continue_periodic(sysm, HopfStart(np.zeros(2), np.array([0.0]), 1.0), 0,
                               PeriodicOptions(ntst=10, ds=0.02, ds_max=0.05, max_steps=400, p_max=0.5, weights=w))
        np.testing.assert_allclose(pb.period, 2 * math.pi / (1 - 0.5 * pb.parameter), rtol=1e-6)
        out.append(pb.n_points)
    assert out[1] > 2 * out[0]          # the parameter weighs ten times as much: smaller steps in it


# ---------------------------------------------------------------- E. periodic starts
def test_periodic_start_outside_the_range_is_rejected():
    with pytest.raises(ValueError, match=r"outside \[p_min, p_max\]"):
        continue_periodic(hopf_system(), HopfStart(np.zeros(2), np.array([0.0]), 1.0), 0,
                          PeriodicOptions(p_min=0.0025, p_max=1.0))


# ---------------------------------------------------------------- F. BT on a Hopf curve
def test_bt_located_on_the_hopf_curve_of_the_normal_form():
    # x' = y, y' = b1 + b2 x + x^2 - x y: Hopf curve b1 = 0, b2 < 0 (omega^2 = -b2); BT at b1 = b2 = 0
    sysm = ODESystem(lambda x, p: np.array([x[1], p[0] + p[1] * x[0] + x[0] ** 2 - x[0] * x[1]]), 2, 2,
                     par_names=("b1", "b2"))
    o = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=400, p_min=-2.0, p_max=1.0, newton_tol=1e-11,
                            locate_tol=1e-10)
    br = continue_hopf(sysm, [0.0, 0.0], [0.0, -1.0], ("b2", "b1"), o, p2_range=(-1.0, 1.0))
    bt = [sp for sp in br.special_points if sp.type == PointType.BT]
    assert len(bt) == 1 and bt[0].status == PointStatus.LOCATED
    assert abs(bt[0].parameter["b1"]) < 1e-10 and abs(bt[0].parameter["b2"]) < 1e-10
    assert np.max(np.abs(bt[0].state)) < 1e-10
    np.testing.assert_allclose(br.extra["omega"] ** 2, -br.parameter, atol=1e-9)


@pytest.mark.auto07p
def test_user_points_match_auto07p_uzr_on_ab():
    from f4bif.auto07p.constants import TIGHT
    from f4bif.auto07p.runner import AutoSession, auto_available
    from support.auto_problems import AB
    if not auto_available():
        pytest.skip("AUTO-07p not installed")
    with AutoSession("ab", AB.source()) as s:
        r = s.run(AB.auto_constants(**TIGHT, UZR={1: [0.05, 0.1]}), run_name="eq")
        ref = [(p["parameter"], p["solution"].u.ravel()) for p in r.special_points
               if p["type"] == "UZ" and p["parameter"] in (0.05, 0.1)]
    br = continue_equilibrium(AB.system(), AB.x0, AB.par0, 0, ContinuationOptions(
        ds=0.01, ds_max=0.05, max_steps=2000, p_min=-0.01, p_max=0.15, newton_tol=1e-11, user_points=(0.05, 0.1)))
    ours = [sp for sp in br.special_points if sp.type == PointType.UZ]
    assert len(ours) == len(ref) == 4
    for (p, u), sp in zip(ref, ours):
        assert sp.parameter["D"] == pytest.approx(p, abs=1e-12)
        np.testing.assert_allclose(sp.state, u, rtol=1e-7)
