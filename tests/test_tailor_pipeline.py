"""The whole tailoring pipeline on the aircraft: `f4bif tailor` (fig. 7), the scheduled branch (fig. 8), targets T5, T6."""

import pathlib

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.cli import main
from f4bif.figures import fig7_tailor, fig8_scheduled
from f4bif.io.schedule_files import read_schedule

DEG = np.pi / 180


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    d = tmp_path_factory.mktemp("results")
    rows7 = fig7_tailor.run(d)
    rows8 = fig8_scheduled.run(d)
    return d, {r.id: r for r in rows7 + rows8}


def test_tailor_writes_schedule_files_that_agree(results):
    d, rows = results
    csv, h5 = d / "fig7_tailor_schedule.csv", d / "fig7_tailor.h5"
    assert csv.is_file() and h5.is_file()
    for png in ("fig7_tailor.png", "fig7_tailor_hopf_curve.png", "fig8_scheduled.png",
                "fig8_scheduled_eigenvalues.png"):
        assert (d / png).stat().st_size > 10_000, png
    a, b = read_schedule(csv), read_schedule(h5)
    assert (a.state, a.control) == ("alpha", "delta_tv")
    np.testing.assert_allclose(a.values, b.values, rtol=1e-14)
    header = [line for line in csv.read_text().splitlines() if not line.startswith("#")][0]
    assert header == "alpha,delta_tv"
    # the schedule starts at the trim at delta_stab = -8 deg with delta_tv = 0 there
    assert abs(float(np.real(a.value(a.start)))) < 1e-7
    assert a.breakpoints[0] < a.start                 # data from below the start (margin)
    assert a.start == pytest.approx(18.6 * DEG, abs=0.3 * DEG)
    assert a.end == pytest.approx(42 * DEG, abs=1e-9)
    # stationary points of the schedule are located: the derivative vanishes there
    for xs in a.stationary_points():
        assert abs(a.derivative(xs)) < 1e-6 * np.max(np.abs(np.diff(a.values) / np.diff(a.breakpoints)))


def test_swap_points_are_equilibria_of_the_original_system(results):
    from f4bif.io.hdf5 import read_results
    from f4bif.model import Aircraft
    d, _ = results
    ac = Aircraft.from_config(order=8)
    s = read_schedule(d / "fig7_tailor_schedule.csv")
    br = read_results(d / "fig7_tailor.h5").branches[0]
    u = ac.controls({"delta_stab": -8 * DEG})
    for k in range(0, br.n_points, 9):
        x = br.states[k].copy()
        x[3] = br.parameter[k]
        u2 = u.copy()
        u2[4] = br.states[k, 3]
        assert np.max(np.abs(ac.f(x, u2))) < 1e-8
        if s.start < br.parameter[k] < s.end:      # the spline through the grid reproduces the curve
            # to its interpolation error: 3.7e-5 deg measured with the tables of reconstruction 2.0
            assert float(np.real(s.value(br.parameter[k]))) == pytest.approx(u2[4], abs=1e-4 * DEG)


def test_stationary_schedule_points_are_folds_of_the_original_system(results):
    """det f_x = -S' det h_y: where dS/dalpha = 0 the original system (delta_tv frozen) is singular."""
    _, rows = results
    t = fig8_scheduled.LAST_SUMMARY
    for alpha, ev in t.stationary:
        assert ev < 1e-4, (alpha, ev)
    if not t.stationary:
        assert t.min_abs_eig_original > 1e-3


def test_rows_are_computed_and_judged_consistently(results):
    _, rows = results
    tv = float(rows["T5"].ours.split()[0])
    assert rows["T5"].passed == (abs(tv - 17.84) <= 1.5)
    assert rows["T6"].passed, rows["T6"]              # vertical transition at -8 deg, alpha 18.6 -> >= 40
    gap = float(rows["T6c"].ours.split("gap ")[1].split()[0])
    start = float(rows["T6c"].ours.split("stable from ")[1].split()[0])
    assert gap == pytest.approx(abs(start + 8.0), abs=2e-3)
    assert rows["T6c"].passed == (gap <= 0.1 and start <= -8.0 + 0.01)
    top = float(rows["T6b"].ours.split()[0])
    assert 45.0 < top < 60.0 and rows["T6b"].passed == (abs(top - 50.0) <= 3.0)
    assert rows["T6d"].passed is None and "min|lambda|" in rows["T6d"].ours


def test_scheduled_branch_transition_numbers(results):
    from f4bif.io.hdf5 import read_results
    d, _ = results
    b = read_results(d / "fig8_scheduled.h5").branches[0]
    a = b.states[:, 3]
    p = b.parameter
    on = (a > 19.5 * DEG) & (a < 39.0 * DEG)
    assert on.sum() > 10
    assert np.max(np.abs(p[on] + 8 * DEG)) < 0.01 * DEG
    # the scheduled Jacobian is singular on the line of equilibria
    assert np.min(np.abs(b.eigenvalues[on]), axis=1).max() < 5e-3     # original: min|lambda| > 0.1
    # low-alpha part stable below the Hopf, new high-alpha branch stable beyond the schedule's end
    hi = (a > 44 * DEG) & (a < 50 * DEG)
    assert hi.sum() >= 3 and np.all(b.stable[hi])
    lo = (a > 5 * DEG) & (a < 18 * DEG)
    assert np.all(b.stable[lo])


def test_target_T5(results):
    assert results[1]["T5"].passed, results[1]["T5"]          # delta_tv(40 deg) = 17.84 +- 1.5 deg


def test_target_T6_stable_range_and_no_hysteresis(results):
    rows = results[1]
    assert rows["T6b"].passed, rows["T6b"]                     # stable up to about 50 +- 3 deg
    assert rows["T6c"].passed, rows["T6c"]                     # stable from -8 deg (gap <= 0.1 deg)


def test_cli_tailor_and_bad_input(tmp_path):
    runner = CliRunner()
    case = pathlib.Path(fig7_tailor.__file__).resolve().parents[2] / "cases" / "fig7_tailor.yaml"
    bad = tmp_path / "bad.yaml"
    bad.write_text(case.read_text().replace("control: delta_tv", "control: delta_zz"))
    r = runner.invoke(main, ["tailor", str(bad)])
    assert r.exit_code == 2 and "tailor.control" in r.output
    bad.write_text(case.read_text().replace("max: 42", "max: 10"))
    r = runner.invoke(main, ["tailor", str(bad)])
    assert r.exit_code == 2 and "tailor.max" in r.output
    strict = tmp_path / "strict.yaml"
    strict.write_text(case.read_text().replace("on_travel: warn", "on_travel: error").replace("travel: 22", "travel: 15")
                      .replace("results/fig7_tailor_schedule.csv", str(tmp_path / "s.csv")))
    r = runner.invoke(main, ["tailor", str(strict), "-o", str(tmp_path / "t.h5"), "--no-plots"])
    assert r.exit_code == 2 and "exceeds its travel ±15" in r.output and "alpha from" in r.output
    short = tmp_path / "short.yaml"             # a swap that cannot reach tailor.max in its steps: one line
    short.write_text(case.read_text().replace("max_steps: 600", "max_steps: 3")
                     .replace("results/fig7_tailor_schedule.csv", str(tmp_path / "s2.csv")))
    r = runner.invoke(main, ["tailor", str(short), "-o", str(tmp_path / "t2.h5"), "--no-plots"])
    assert r.exit_code == 2 and "tailor.max" in r.output and "stopped at" in r.output, r.output
    assert len(r.output.strip().splitlines()) == 1 and not (tmp_path / "t2.h5").exists()


def test_two_parameter_hopf_curve_of_the_aircraft(results):
    from f4bif.io.hdf5 import read_results
    d, rows = results
    curve = read_results(d / "fig7_tailor_hopf_curve.h5").branches[0]
    assert curve.kind == "HB curve" and curve.n_points > 10
    for k in range(0, curve.n_points, 7):
        w = curve.eigenvalues[k]
        j = np.argmin(np.abs(w - 1j * curve.extra["omega"][k]))
        assert abs(w[j].real) < 1e-8 and w[j].imag == pytest.approx(curve.extra["omega"][k], rel=1e-8)
    # the lateral Hopf is governed by alpha: delta_tv moves it in delta_stab, hardly in alpha
    a = curve.states[:, 3]
    assert np.ptp(curve.extra["delta_tv"]) > 20 * DEG and np.ptp(a) < 0.5 * DEG
    assert rows["C2"].passed is None and "crosses delta_stab = -8 deg" in rows["C2"].note


def test_eigenvalue_placement_on_the_aircraft(results):
    from f4bif.io.hdf5 import read_results
    d, rows = results
    b = read_results(d / "fig7_tailor_placement.h5").branches[0]
    assert b.kind == "placement" and b.n_points > 20
    # along the drag the selected eigenvalue's real part equals the continuation parameter
    for k in range(0, b.n_points, 20):
        w = b.eigenvalues[k]
        assert np.min(np.abs(w.real - b.parameter[k])) < 1e-9
    assert rows["P1"].passed is None and "Re lambda" in rows["P1"].ours


def test_cli_curve_and_modal_from_a_continue_result(tmp_path):
    case = tmp_path / "orig.yaml"
    case.write_text(f"""
name: orig
model: {{order: 8}}
controls: {{delta_stab: -7, thrust: 60000}}
free_parameter: {{name: delta_stab, min: -10, max: 0}}
start: {{trim: {{alpha_guess_deg: 17}}}}
continuation: {{ds: 0.02, ds_max: 0.3, max_steps: 120, direction: backward, detect: [HB]}}
output: {{h5: {tmp_path / 'orig.h5'}}}
""")
    runner = CliRunner()
    r = runner.invoke(main, ["continue", str(case), "--no-plots"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(main, ["tailor", str(case), "--curve", str(tmp_path / "orig.h5"), "--label", "1",
                             "--second", "delta_tv", "--second-range", "-5", "5", "--no-plots"])
    assert r.exit_code == 0, r.output
    assert "HB curve" in r.output and (tmp_path / "orig_curve1.h5").is_file()
    r = runner.invoke(main, ["tailor", str(case), "--modal", str(tmp_path / "orig.h5"), "--label", "1",
                             "--no-plots"])
    assert r.exit_code == 0, r.output
    assert "antisymmetric" in r.output and "delta_r" in r.output
    r = runner.invoke(main, ["tailor", str(case), "--modal", str(tmp_path / "orig.h5"), "--label", "9"])
    assert r.exit_code == 2 and "--label" in r.output
