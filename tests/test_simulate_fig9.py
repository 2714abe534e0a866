"""Figure 9 through the pipeline: both time histories written, the T8 rows computed from them (target T8)."""

import pathlib
import shutil
from types import SimpleNamespace

import numpy as np
import pytest

from f4bif.figures import fig9_time_history as fig9
from f4bif.io.hdf5 import read_results
from f4bif.io.schedule_files import read_schedule
from f4bif.results import Branch
from f4bif.simulate.metrics import departure, transition
from f4bif.simulate.store import read_simulation

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEG = np.pi / 180


@pytest.fixture(scope="module")
def fig9_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("fig9")
    src = ROOT / "results" / "fig7_tailor_schedule.csv"
    if src.is_file():          # the schedule fig7 wrote; otherwise fig9 runs the tailoring itself
        shutil.copy(src, d / src.name)
    sched, base, h5, paths = fig9.run_pair(d, plots=True)
    rows = {r.id: r for r in fig9.rows_from(sched, base)}
    return d, sched, base, h5, paths, rows


def test_both_histories_in_the_result_file(fig9_run):
    d, sched, base, h5, paths, rows = fig9_run
    res = read_results(h5)
    s2, b2 = read_simulation(res, "simulation"), read_simulation(res, "simulation_baseline")
    assert np.allclose(s2.x, sched.x, rtol=1e-12, atol=1e-12) and np.allclose(b2.u, base.u, atol=1e-12)
    # same input: the stabilator ramp -2 -> -18 deg and the aileron pulse, in both runs
    for r in (s2, b2):
        ds = np.degrees(r.control("delta_stab"))
        assert ds[0] == pytest.approx(-2.0) and ds[-1] == pytest.approx(-18.0)
        assert np.degrees(r.control("delta_a")).max() == pytest.approx(2.0)
    assert np.all(b2.control("delta_tv") == 0.0) and s2.control("delta_tv").max() > 15 * DEG
    assert s2.events and s2.events[0].kind == "engage"
    assert (d / "fig9_time_history.png").stat().st_size > 20_000


def test_rows_are_the_measured_values(fig9_run):
    d, sched, base, h5, paths, rows = fig9_run
    back = read_simulation(read_results(h5), "simulation")
    tr = transition(back, alpha_min=40 * DEG)
    assert f"alpha {np.degrees(tr.alpha_final):.1f} deg" in rows["T8a"].ours
    assert f"{np.degrees(tr.overshoot):.1f} deg" in rows["T8b"].ours
    assert rows["T8b"].passed == (np.degrees(tr.overshoot) <= fig9.OVERSHOOT_TOL_DEG)
    assert f"{tr.V0:.1f} -> {tr.V_final:.1f} m/s" in rows["T8c"].ours
    assert tr.overshoot == pytest.approx(tr.alpha_max - tr.alpha_final)


def test_scheduled_run_ends_in_symmetric_flight_above_40_deg(fig9_run):
    _, sched, _, _, _, rows = fig9_run
    tr = transition(sched, alpha_min=40 * DEG)
    assert sched.status == 0 and tr.reached and tr.symmetric, rows["T8a"].ours
    assert rows["T8a"].passed
    # the final window is settled (the overshoot of T8b is measured against the trim, not a passing swing)
    assert np.degrees(tr.alpha_spread_final) <= 0.5, rows["T8a"].ours


def test_feedback_engages_after_the_transition(fig9_run):
    _, sched, _, _, _, rows = fig9_run
    ev = [e for e in sched.events if e.kind == "engage"]
    assert ev, sched.events
    # engaged once alpha has reached 40 deg (the paper: deployed after the transition), not on the way up
    a = np.degrees(np.interp(ev[0].t, sched.t, sched.state("alpha")))
    assert a == pytest.approx(40.0, abs=0.05)
    assert ev[0].t <= transition(sched, alpha_min=40 * DEG).t_cross <= ev[0].t + 0.1
    assert not sched.engaged[sched.t < ev[0].t].any()
    assert "after the transition" in rows["T8b"].note and f"t = {ev[0].t:.1f} s" in rows["T8b"].note


def test_hand_over_above_the_schedule_end(fig9_run):
    d, sched, _, _, _, rows = fig9_run
    # the alpha law engages once, where alpha passes the schedule's end, and stays on (no chattering)
    ev = [e for e in sched.events if e.name == "feedback[1]"]
    assert [e.kind for e in ev] == ["engage"]
    end = read_schedule(d / "fig7_tailor_schedule.csv")
    assert np.degrees(ev[0].value) == pytest.approx(np.degrees(end.end), abs=1e-6)
    assert "alpha -> delta_tv engaged" in rows["T8b"].note
    # at the final trim the nozzle is the schedule's end value plus -1 deg per deg of alpha beyond it
    # (q is zero there), as the case's law says
    a, q = sched.state("alpha")[-1], sched.state("q")[-1]
    expect = float(end.value(end.end)) - 1.0 * (a - end.end) - 0.5 * q
    assert sched.control("delta_tv")[-1] == pytest.approx(expect, abs=1e-6)


def test_branch_alpha_at_interpolates_the_stable_high_alpha_points(tmp_path, monkeypatch):
    names = ("V", "beta", "p", "alpha", "q", "r", "phi", "theta")
    alpha = np.radians([20.0, 42.0, 45.0, 48.0])
    states = np.zeros((4, 8))
    states[:, 3] = alpha
    b = Branch(id="0", parameter_name="delta_stab", state_names=names,
               parameter=np.radians([-8.0, -8.0, -14.0, -20.0]), states=states, arclength=np.arange(4.0),
               stable=np.array([True, False, True, True]))
    f = tmp_path / "eq.h5"
    f.write_bytes(b"")
    monkeypatch.setattr(fig9, "read_results", lambda path: SimpleNamespace(branches=[b]))
    assert fig9.branch_alpha_at(f, np.radians(-17.0)) == pytest.approx(46.5)
    assert fig9.branch_alpha_at(f, np.radians(-10.0)) is None       # between an unstable and a stable point
    assert fig9.branch_alpha_at(tmp_path / "missing.h5", np.radians(-17.0)) is None


def test_stabilator_held_through_the_transition(fig9_run):
    _, sched, _, _, _, _ = fig9_run
    a, ds = np.degrees(sched.state("alpha")), np.degrees(sched.control("delta_stab"))
    tr = transition(sched, alpha_min=40 * DEG)
    up = (a > 19.0) & (sched.t < tr.t_cross)       # the way up through the transition region
    assert up.sum() > 100 and np.max(np.abs(ds[up] + 8.0)) < 0.01
    assert ds[-1] == pytest.approx(-18.0, abs=1e-6)


def test_speed_drops_considerably(fig9_run):
    _, sched, _, _, _, rows = fig9_run
    tr = transition(sched, alpha_min=40 * DEG)
    assert tr.V_drop >= fig9.V_DROP_MIN * tr.V0 and rows["T8c"].passed


def test_baseline_departs_in_a_roll_oscillation(fig9_run):
    _, _, base, _, _, rows = fig9_run
    dep = departure(base)
    assert dep.departed and np.isfinite(dep.t_wing_rock) and dep.t_wing_rock <= dep.t_departure
    assert dep.p_max > 100 * DEG and rows["T8d"].passed


def test_overshoot_is_negligible(fig9_run):
    _, sched, _, _, _, _ = fig9_run
    assert np.degrees(transition(sched, alpha_min=40 * DEG).overshoot) <= fig9.OVERSHOOT_TOL_DEG


def test_baseline_departs_into_the_spin(fig9_run):
    """T8e: after the wing rock the baseline yaws up and pitches into the spin region; the spin branches are
    unstable (T3) and the motion leaves the tables at the beta edge (the row's "tables left"), a few seconds
    after the departure, with alpha and the yaw rate of a spin entry in those last seconds."""
    _, _, base, _, _, rows = fig9_run
    dep = departure(base)
    assert dep.spin and rows["T8e"].passed
    last = base.t >= base.t[-1] - 5.0
    if base.status == 1:           # stopped at the edge of the tables: the spin entry just before
        assert "beta" in base.message and base.t[-1] - dep.t_departure < 10.0, (base.message, dep.t_departure)
        assert np.max(base.state("alpha")[last]) >= 40 * DEG
        assert np.max(np.abs(base.state("r")[last])) >= 50 * DEG
    else:                          # or a spin held over the final window
        assert np.degrees(dep.r_mean_final) >= 20.0 and np.mean(base.state("alpha")[base.t >= base.t[-1] - 10]) >= 30 * DEG
