"""Two-parameter curves of cycle bifurcations (f4bif/periodic/cycle_curves.py) against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.periodic import HopfStart, PeriodicOptions, continue_lpc, continue_ns, continue_pd, continue_periodic
from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.bordered import CurveSystem
from f4bif.periodic.cycle_curves import TESTS
from f4bif.periodic.switching import _located_orbit
from support.cycle_curve_problems import bautin, circle_start, twisted

START = {"PD": [-0.5, 0.5], "NS": [-0.5, 0.2]}


def _family_point(kind):
    sysm = twisted(kind)
    fam = continue_periodic(sysm, circle_start(START[kind]), "p0",
                            PeriodicOptions(ntst=20, ds=0.05, ds_max=0.1, max_steps=30, p_max=0.2))
    (sp,) = [s for s in fam.special_points if s.type.value == kind]
    return sysm, sp


@pytest.fixture(scope="module")
def ns_point():
    return _family_point("NS")


@pytest.fixture(scope="module")
def pd_point():
    return _family_point("PD")


@pytest.mark.parametrize("kind", ["PD", "NS"])
def test_defining_jacobian_matches_differences(kind, request):
    sysm, sp = request.getfixturevalue(f"{kind.lower()}_point")
    mesh, U, T, full = _located_orbit(sp, ("profile", "mesh", "period", "par"))
    cs = CurveSystem(BatchedRHS(sysm), mesh, 0, 1, full, kind)
    th = sp.data.get("ns_angle")
    z = cs.join(U + 0.01 * np.sin(np.arange(U.size)).reshape(U.shape), 1.01 * T, full[0] + 0.01, full[1],
                None if th is None else th + 0.02)
    cs.init_borders(z)
    r, J, _, _ = cs.linearise(z, U)
    J = J.toarray()
    fd = np.empty_like(J)
    for j in range(z.size):                 # central differences: the test oracle only
        e = np.zeros(z.size)
        e[j] = 1e-6
        fd[:, j] = (cs.linearise(z + e, U)[0] - cs.linearise(z - e, U)[0]) / 2e-6
    assert np.max(np.abs(J - fd)) < 1e-6
    k = 2 if kind == "NS" else 1
    assert np.max(np.abs(J[-k:] - fd[-k:])) < 1e-8 * (1 + np.max(np.abs(J[-k:])))


def test_pd_curve_closed_form(pd_point):
    sysm, pd = pd_point
    assert abs(pd.parameter["p0"] + 0.25) < 1e-9
    cur = continue_pd(sysm, pd, ("p0", "p1"), PeriodicOptions(ds=0.05, ds_max=0.1, max_steps=20), p2_range=(-0.8, 0.9))
    assert cur.kind == "PD curve" and cur.n_points > 10
    assert "p1 = 0.9 reached" in cur.stop_reason and "p1 = -0.8 reached" in cur.stop_reason
    assert cur.pb.min() == pytest.approx(-0.8, abs=1e-9) and cur.pb.max() == pytest.approx(0.9, abs=1e-9)
    assert np.max(np.abs(cur.pa + cur.pb ** 2)) < 1e-8          # p0 = -p1^2
    assert np.allclose(cur.period, 2 * np.pi, atol=1e-8)
    assert np.all(np.abs(np.abs(cur.multipliers[:, 1:]).min(axis=1) - np.exp(-2 * np.pi)) < 1e-5)


def test_ns_curve_closed_form_angle_and_resonances(ns_point):
    sysm, ns = ns_point
    cur = continue_ns(sysm, ns, ("p0", "p1"), PeriodicOptions(ds=0.02, ds_max=0.05, max_steps=40),
                      p2_range=(0.15, 0.45))
    assert np.max(np.abs(cur.pa + (cur.pb - 0.3) ** 2)) < 1e-10
    assert np.max(np.abs(cur.theta - 2 * np.pi * cur.pb)) < 1e-8   # multipliers e^{+-2 pi i p1}
    found = {s.type.value: s for s in cur.special_points}
    assert set(found) == {"R3", "R4"}
    assert found["R4"].status.value == "located" and abs(found["R4"].parameter["p1"] - 0.25) < 1e-8
    assert found["R3"].status.value == "located" and abs(found["R3"].parameter["p1"] - 1 / 3) < 1e-8
    assert abs(found["R3"].data["ns_angle"] - 2 * np.pi / 3) < 1e-8


def test_lpc_curve_closed_form():
    sysm = bautin()
    fam = continue_periodic(sysm, HopfStart(np.zeros(2), np.array([0.0, 1.0])), "b1",
                            PeriodicOptions(ntst=20, ds=0.02, ds_max=0.05, max_steps=60, p_min=-1, p_max=0.5))
    (lpc,) = [s for s in fam.special_points if s.type.value == "LPC"]
    cur = continue_lpc(sysm, lpc, ("b1", "b2"), PeriodicOptions(ds=0.05, ds_max=0.1, max_steps=40),
                       p2_range=(0.5, 2.0))
    assert np.max(np.abs(cur.pa + cur.pb ** 2 / 4)) < 1e-10                 # b1 = -b2^2 / 4
    assert np.max(np.abs(cur.state_max[:, 0] ** 2 - cur.pb / 2)) < 1e-8     # at r^2 = b2 / 2
    assert cur.special_points == []


def test_curve_start_checks(pd_point):
    sysm, pd = pd_point
    with pytest.raises(ValueError, match="starts at a located NS point"):
        continue_ns(sysm, pd, ("p0", "p1"))
    with pytest.raises(ValueError, match="not detected on a PD curve"):
        continue_pd(sysm, pd, ("p0", "p1"), tests=("R3",))
    with pytest.raises(ValueError, match="must differ"):
        continue_pd(sysm, pd, ("p0", "p0"))
    with pytest.raises(ValueError, match=r"the start \(p1 = 0.5\) lies outside its range \[0.6, 0.9\]"):
        continue_pd(sysm, pd, ("p0", "p1"), p2_range=(0.6, 0.9))


def _bt(x, p):        # Bogdanov-Takens normal form x' = y, y' = b1 + b2 x + x^2 - x y
    x = np.asarray(x)
    return np.stack([x[..., 1], p[0] + p[1] * x[..., 0] + x[..., 0] ** 2 - x[..., 0] * x[..., 1]], axis=-1)


def test_fixed_period_curve_approximates_the_bt_homoclinic_curve():
    from f4bif.continuation.system import ODESystem
    from f4bif.periodic import continue_fixed_period
    sysm = ODESystem(_bt, 2, 2, par_names=("b1", "b2"))
    par = np.array([0.0, -0.5])
    with pytest.warns(UserWarning, match="homoclinic"):
        fam = continue_periodic(sysm, HopfStart(np.zeros(2), par), "b1",
                                PeriodicOptions(ntst=80, ds=0.01, ds_max=0.5, max_steps=400, period_max=400.0,
                                                weights=(0.01, 1.0)))
    assert fam.stop_reason.startswith("period_max (400) reached")
    values = (-0.4, -0.2, -0.1, -0.05, -0.02)
    cur = continue_fixed_period(sysm, (fam, -1), ("b1", "b2"), PeriodicOptions(ds=0.01, ds_max=0.05, max_steps=200),
                                par=par, p2_range=(-0.6, -0.02), user_points=values)
    assert cur.kind == "fixed-period curve" and np.allclose(cur.period, 400.0, atol=1e-8)
    uz = sorted((sp.parameter["b2"], sp.parameter["b1"]) for sp in cur.special_points if sp.type.value == "UZ")
    assert np.allclose([b2 for b2, _ in uz], sorted(values), atol=1e-9)
    # the homoclinic curve b1 = -(6/25) b2^2 + O(|b2|^3): the ratio's gap closes linearly in b2 (measured
    # 0.0111, 0.0057, 0.0029, 0.0014, 0.0006)
    gaps = [abs(b1 / b2 ** 2 + 6 / 25) for b2, b1 in uz]
    assert all(g <= 0.03 * abs(b2) + 2e-4 for g, (b2, _) in zip(gaps, uz)), gaps
    assert gaps == sorted(gaps, reverse=True)


def test_codim2_points_on_pd_and_ns_curves():
    # PD curve p0 = -p1^2: a second multiplier at -1 at p1 = 0.7 (R2), one at +1 at p1 = 0.6 (LPPD)
    sysm = twisted("PD", lam2_at=0.7, w_at=0.6)
    fam = continue_periodic(sysm, circle_start([-0.5, 0.5], 4), "p0",
                            PeriodicOptions(ntst=20, ds=0.05, ds_max=0.1, max_steps=30, p_max=0.2))
    pd = next(s for s in fam.special_points if s.type.value == "PD")
    cur = continue_pd(sysm, pd, ("p0", "p1"), PeriodicOptions(ds=0.05, ds_max=0.1, max_steps=20), p2_range=(0.3, 0.8))
    found = {s.type.value: s for s in cur.special_points}
    assert set(found) == {"R2", "LPPD"}, cur.special_points
    assert all(s.status.value == "located" for s in found.values())
    assert abs(found["R2"].parameter["p1"] - 0.7) < 1e-7 and abs(found["LPPD"].parameter["p1"] - 0.6) < 1e-7
    # NS curve: a multiplier at +1 at p1 = 0.4 (LPNS) besides R3 and R4
    sysm = twisted("NS", w_at=0.4)
    fam = continue_periodic(sysm, circle_start([-0.5, 0.2], 4), "p0",
                            PeriodicOptions(ntst=20, ds=0.05, ds_max=0.1, max_steps=30, p_max=0.2))
    ns = next(s for s in fam.special_points if s.type.value == "NS")
    cur = continue_ns(sysm, ns, ("p0", "p1"), PeriodicOptions(ds=0.02, ds_max=0.05, max_steps=40),
                      p2_range=(0.15, 0.45), directions=(1,))
    found = {s.type.value: s for s in cur.special_points}
    assert set(found) == {"R4", "R3", "LPNS"}, cur.special_points
    assert found["LPNS"].status.value == "located" and abs(found["LPNS"].parameter["p1"] - 0.4) < 1e-7
    assert abs(found["LPNS"].data["ns_angle"] - 0.8 * np.pi) < 1e-6


def test_cycle_curve_figure(ns_point, tmp_path):
    from f4bif.plot.cycles2 import save_cycle_curves
    sysm, ns = ns_point
    cur = continue_ns(sysm, ns, ("p0", "p1"), PeriodicOptions(ds=0.02, ds_max=0.05, max_steps=15),
                      p2_range=(0.15, 0.3))
    path = save_cycle_curves(str(tmp_path / "ns.png"), [cur], starts=[ns], title="NS curve")
    assert (tmp_path / "ns.png").stat().st_size > 5000 and path.endswith("ns.png")


def test_codim2_points_on_an_lpc_curve():
    from support.cycle_curve_problems import bautin_plus
    sysm = bautin_plus()
    t = np.linspace(0.0, 1.0, 41)[:-1]
    rho = 0.5 * (1.0 + np.sqrt(1.0 - 4 * 0.2))             # b1 = -0.2, b2 = 1: the outer cycle r^2 = rho
    orbit = np.zeros((t.size, 6))
    orbit[:, 0], orbit[:, 1] = np.sqrt(rho) * np.cos(2 * np.pi * t), np.sqrt(rho) * np.sin(2 * np.pi * t)
    from f4bif.periodic import OrbitStart
    fam = continue_periodic(sysm, OrbitStart(t, orbit, 2 * np.pi, np.array([-0.2, 1.0])), "b1",
                            PeriodicOptions(ntst=20, ds=0.02, ds_max=0.05, max_steps=40, direction=-1,
                                            p_min=-0.5, p_max=0.0))
    lpc = next(s for s in fam.special_points if s.type.value == "LPC")
    cur = continue_lpc(sysm, lpc, ("b1", "b2"), PeriodicOptions(ds=0.05, ds_max=0.1, max_steps=30),
                       p2_range=(0.9, 1.7), directions=(1,))
    assert np.max(np.abs(cur.pa + cur.pb ** 2 / 4)) < 1e-9
    found = {s.type.value: s for s in cur.special_points}
    assert set(found) == {"LPPD", "LPNS"}, cur.special_points
    assert all(s.status.value == "located" for s in found.values())
    assert abs(found["LPPD"].parameter["b2"] - 1.5) < 1e-7 and abs(found["LPNS"].parameter["b2"] - 1.2) < 1e-7


def test_gpd_and_ch_on_pd_and_ns_curves():
    # the cubic coefficient s = p1 - 0.6 (PD) / p1 - 0.29 (NS): c = -s / (2 pi), Re d = -2 s / (2 pi)
    sysm = twisted("PD", cubic_at=0.6)
    fam = continue_periodic(sysm, circle_start([-0.5, 0.5]), "p0",
                            PeriodicOptions(ntst=20, ds=0.05, ds_max=0.1, max_steps=30, p_max=0.2))
    pd = next(s for s in fam.special_points if s.type.value == "PD")
    cur = continue_pd(sysm, pd, ("p0", "p1"), PeriodicOptions(ds=0.05, ds_max=0.1, max_steps=20), p2_range=(0.3, 0.8),
                      tests=TESTS["PD"])
    (gpd,) = [s for s in cur.special_points if s.type.value == "GPD"]
    assert gpd.status.value == "located" and abs(gpd.parameter["p1"] - 0.6) < 1e-7, gpd.parameter
    assert abs(gpd.parameter["p0"] + 0.36) < 1e-7 and abs(gpd.data["test_function"]) < 1e-7
    sysm = twisted("NS", cubic_at=0.29)
    fam = continue_periodic(sysm, circle_start([-0.5, 0.2]), "p0",
                            PeriodicOptions(ntst=20, ds=0.05, ds_max=0.1, max_steps=30, p_max=0.2))
    ns = next(s for s in fam.special_points if s.type.value == "NS")
    cur = continue_ns(sysm, ns, ("p0", "p1"), PeriodicOptions(ds=0.02, ds_max=0.05, max_steps=40),
                      p2_range=(0.15, 0.45), directions=(1,), tests=TESTS["NS"])
    found = {s.type.value: s for s in cur.special_points}
    assert set(found) == {"R4", "R3", "CH"}, cur.special_points
    assert found["CH"].status.value == "located" and abs(found["CH"].parameter["p1"] - 0.29) < 1e-7
    assert abs(found["CH"].data["ns_angle"] - 0.58 * np.pi) < 1e-6


def test_cpc_on_an_lpc_curve():
    from f4bif.periodic import OrbitStart
    from support.cycle_curve_problems import cusp_cycles
    sysm = cusp_cycles(0.5)
    t = np.linspace(0.0, 1.0, 41)[:-1]
    orbit = np.stack([np.sqrt(1.5) * np.cos(2 * np.pi * t), np.sqrt(1.5) * np.sin(2 * np.pi * t)], axis=1)
    fam = continue_periodic(sysm, OrbitStart(t, orbit, 2 * np.pi / 1.75, np.array([-0.01, 0.27])), "b1",
                            PeriodicOptions(direction=-1, ntst=20, ds=0.02, ds_max=0.05, max_steps=30,
                                            p_min=-1, p_max=1))
    lpc = next(s for s in fam.special_points if s.type.value == "LPC")        # at s = 0.3
    cur = continue_lpc(sysm, lpc, ("b1", "b2"), PeriodicOptions(ds=0.05, ds_max=0.1, max_steps=30),
                       p2_range=(-0.1, 0.5), tests=TESTS["LPC"])
    # the fold curve (b1, b2) = (-2 s^3, 3 s^2): its cusp at s = 0, where b = 6 s rho (1 + rho / 2) / (1/2)
    # changes sign
    assert np.max(np.abs(np.abs(cur.pa) - 2 * (np.clip(cur.pb, 0.0, None) / 3) ** 1.5)) < 1e-8
    assert cur.pa.min() < -1e-3 and cur.pa.max() > 1e-3                            # through the cusp
    (cpc,) = [s for s in cur.special_points if s.type.value == "CPC"]
    assert cpc.status.value == "located"
    assert abs(cpc.parameter["b1"]) < 1e-9 and abs(cpc.parameter["b2"]) < 1e-7, cpc.parameter
    assert abs(float(np.sum(cpc.state ** 2)) - 1.0) < 1e-7
