"""Fold and Hopf curves and their codim-2 points on normal forms with known answers."""

import numpy as np
import pytest

from f4bif.continuation.codim2 import continue_fold, continue_hopf
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.results import PointStatus, PointType

OPT = ContinuationOptions(ds=0.02, ds_max=0.05, max_steps=200, p_min=-1.0, p_max=1.0, newton_tol=1e-11,
                          locate_tol=1e-10)


def _types(br):
    return [sp.type for sp in br.special_points]


def test_cusp_normal_form():
    # x' = a + b x - x^3: fold curve a = -2 (b/3)^(3/2) ... , cusp at a = b = 0
    sys = ODESystem(lambda x, p: np.array([p[0] + p[1] * x[0] - x[0] ** 3]), 1, 2, par_names=("a", "b"))
    x0 = 0.5
    b0 = 3 * x0 ** 2
    a0 = x0 ** 3 - b0 * x0
    br = continue_fold(sys, [x0], [a0, b0], ("a", "b"), OPT, p2_range=(-0.5, 1.0))
    # on the curve: b = 3 x^2 and a = -2 x^3
    x = br.states[:, 0]
    np.testing.assert_allclose(br.extra["b"], 3 * x ** 2, atol=1e-10)
    np.testing.assert_allclose(br.parameter, -2 * x ** 3, atol=1e-10)
    assert x.min() < -0.3 and x.max() > 0.3       # traced through the cusp to the other fold
    cps = [sp for sp in br.special_points if sp.type == PointType.CP]
    assert len(cps) == 1 and cps[0].status == PointStatus.LOCATED
    assert abs(cps[0].parameter["a"]) < 1e-9 and abs(cps[0].parameter["b"]) < 1e-9
    assert abs(cps[0].state[0]) < 1e-5
    assert PointType.BT not in _types(br) and PointType.ZH not in _types(br)


def _bt_system():
    # x' = y, y' = b1 + b2 x + x^2 - x y: fold b1 = b2^2 / 4, Hopf b1 = 0 (b2 < 0), BT at 0
    def f(z, p):
        x, y = z
        return np.array([y, p[0] + p[1] * x + x * x - x * y])
    return ODESystem(f, 2, 2, par_names=("b1", "b2"))


def test_bogdanov_takens_on_the_fold_curve():
    sys = _bt_system()
    b2 = -0.6
    x0 = -b2 / 2
    br = continue_fold(sys, [x0, 0.0], [b2 * b2 / 4, b2], ("b1", "b2"), OPT, p2_range=(-1, 1))
    np.testing.assert_allclose(br.parameter, br.extra["b2"] ** 2 / 4, atol=1e-10)
    bts = [sp for sp in br.special_points if sp.type == PointType.BT]
    assert len(bts) == 1 and bts[0].status == PointStatus.LOCATED
    assert abs(bts[0].parameter["b1"]) < 1e-9 and abs(bts[0].parameter["b2"]) < 1e-8
    assert abs(bts[0].state[0]) < 1e-8


def test_hopf_curve_ends_at_bogdanov_takens():
    sys = _bt_system()
    b2 = -0.5
    br = continue_hopf(sys, [0.0, 0.0], [0.0, b2], ("b1", "b2"), OPT, p2_range=(-1, 1))
    np.testing.assert_allclose(br.parameter, 0.0, atol=1e-10)                 # b1 = 0 along the curve
    np.testing.assert_allclose(br.extra["omega"], np.sqrt(-br.extra["b2"]), atol=1e-9)
    bts = [sp for sp in br.special_points if sp.type == PointType.BT]
    assert len(bts) == 1 and bts[0].status == PointStatus.LOCATED
    assert abs(bts[0].parameter["b2"]) < 1e-8
    assert "Bogdanov-Takens" in br.stop_reason


def test_generalised_hopf_of_the_bautin_normal_form():
    # z' = (b1 + i) z + b2 z |z|^2 - z |z|^4: Hopf curve b1 = 0, l1 ~ b2, GH at b2 = 0
    def f(z, p):
        x, y = z
        r2 = x * x + y * y
        g = p[0] + p[1] * r2 - r2 * r2
        return np.array([g * x - y, x + g * y])
    sys = ODESystem(f, 2, 2, par_names=("b1", "b2"))
    br = continue_hopf(sys, [0.0, 0.0], [0.0, -0.4], ("b1", "b2"), OPT, p2_range=(-0.5, 0.5))
    np.testing.assert_allclose(br.parameter, 0.0, atol=1e-10)
    ghs = [sp for sp in br.special_points if sp.type == PointType.GH]
    assert len(ghs) == 1 and ghs[0].status == PointStatus.LOCATED
    assert abs(ghs[0].parameter["b2"]) < 1e-6
    assert ghs[0].data["frequency"] == pytest.approx(1.0, abs=1e-9)


def _zh_system():
    # u' = b1 - u^2, (x, y)' = rotation with real part b2 + u: fold b1 = 0, Hopf u = -b2, b1 = b2^2
    def f(z, p):
        u, x, y = z
        a = p[1] + u
        return np.array([p[0] - u * u, a * x - y, x + a * y])
    return ODESystem(f, 3, 2, par_names=("b1", "b2"))


def test_zero_hopf_on_fold_and_hopf_curves():
    sys = _zh_system()
    fold = continue_fold(sys, [0.0, 0.0, 0.0], [0.0, 0.4], ("b1", "b2"), OPT, p2_range=(-0.6, 0.6))
    zh = [sp for sp in fold.special_points if sp.type == PointType.ZH]
    assert len(zh) == 1 and zh[0].status == PointStatus.LOCATED
    assert abs(zh[0].parameter["b2"]) < 1e-9 and abs(zh[0].parameter["b1"]) < 1e-9
    hopf = continue_hopf(sys, [0.3, 0.0, 0.0], [0.09, -0.3], ("b1", "b2"), OPT, p2_range=(-0.6, 0.6))
    np.testing.assert_allclose(hopf.parameter, hopf.extra["b2"] ** 2, atol=1e-10)
    zh = [sp for sp in hopf.special_points if sp.type == PointType.ZH]
    assert len(zh) == 1 and zh[0].status == PointStatus.LOCATED
    assert abs(zh[0].parameter["b2"]) < 1e-9


def test_bad_arguments():
    sys = _bt_system()
    with pytest.raises(ValueError, match="two free parameters must differ"):
        continue_fold(sys, [0.3, 0.0], [0.09, -0.6], ("b1", "b1"), OPT)
    with pytest.raises(ValueError, match="GH"):
        continue_fold(sys, [0.3, 0.0], [0.09, -0.6], ("b1", "b2"), OPT, tests=("GH",))


def test_two_parameter_plot_and_result_file(tmp_path):
    from f4bif.io.hdf5 import read_results, write_results
    from f4bif.plot.two_parameter import save_two_parameter
    sys = _bt_system()
    fold = continue_fold(sys, [0.3, 0.0], [0.09, -0.6], ("b1", "b2"), OPT, p2_range=(-1, 1))
    hopf = continue_hopf(sys, [0.0, 0.0], [0.0, -0.5], ("b1", "b2"), OPT, p2_range=(-1, 1), branch_id="HB0")
    p = save_two_parameter(str(tmp_path / "bt.png"), [fold, hopf])
    assert (tmp_path / "bt.png").stat().st_size > 1000 and p.endswith("bt.png")
    h5 = write_results(str(tmp_path / "bt.h5"), branches=[fold, hopf])
    back = read_results(h5)
    assert [b.kind for b in back.branches] == ["LP curve", "HB curve"]
    bt = [sp for sp in back.branches[0].special_points if sp.type == PointType.BT]
    assert len(bt) == 1 and set(bt[0].parameter) == {"b1", "b2"}
    np.testing.assert_allclose(back.branches[0].extra["b2"], fold.extra["b2"], rtol=1e-14)


@pytest.mark.parametrize("test", ["bordered", "det"])
def test_fold_curve_defining_systems_agree_on_the_bt_normal_form(test):
    sys = _bt_system()
    br = continue_fold(sys, [0.3, 0.0], [0.09, -0.6], ("b1", "b2"), OPT, p2_range=(-1, 1), test=test)
    np.testing.assert_allclose(br.parameter, br.extra["b2"] ** 2 / 4, atol=1e-10)
    for x, b1, b2 in zip(br.states, br.parameter, br.extra["b2"]):
        assert abs(np.linalg.det(sys.dfdx(x, np.array([b1, b2])))) < 1e-9
    bts = [sp for sp in br.special_points if sp.type == PointType.BT]
    assert len(bts) == 1 and abs(bts[0].parameter["b2"]) < 1e-8
    with pytest.raises(ValueError, match="fold test 'trace'"):
        continue_fold(sys, [0.3, 0.0], [0.09, -0.6], ("b1", "b2"), OPT, test="trace")
