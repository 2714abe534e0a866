"""Case files on a declarative aircraft (model.aircraft: f16-lofi): validation against the definition,
`f4bif continue`, `f4bif simulate` and the level-flight branch through the run layer, the table-range
error as the model's OutOfTableRange, and bad input as one line with exit status 2."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.aircraft import OutsideTable
from f4bif.cli import main
from f4bif.errors import CaseError, OutOfTableRange
from f4bif.figures.f16_study import FT, half_unit, table_3_6_2
from f4bif.io.case import load_case_text
from f4bif.runs import build
from f4bif.runs.continue_ import run_continue
from f4bif.runs.level_flight import run_level_flight
from f4bif.runs.simulate import run_simulate

BASE = """
model: {aircraft: f16-lofi, altitude: 10000 ft, params: {xcg: 0.35}}
start: {trim: {speed: 500 ft/s}}
free_parameter: {name: delta_e, min: -25, max: 25}
continuation: {ds: 0.05, ds_max: 0.5, max_steps: 40, direction: forward}
"""


def case(text=BASE, tmp_path=None):
    return load_case_text(text, file="f16.yaml", base_dir=str(tmp_path or "."))


def test_case_in_definition_units():
    c = case(BASE + "controls: {delta_a: 1.5, throttle: 0.2}\n")
    assert c.declarative and c.model["order"] == 13
    assert c.model["altitude"] == pytest.approx(10000 * FT)
    assert c.controls["delta_a"] == pytest.approx(np.radians(1.5))
    assert c.controls["throttle"] == 0.2
    assert c.free.min == pytest.approx(np.radians(-25))
    assert case(BASE.replace("0.35}}", "0.35}, power: held}")).model["order"] == 12


@pytest.mark.parametrize("old, new, key", [
    ("name: delta_e", "name: delta_stab", "free_parameter.name"),
    ("aircraft: f16-lofi", "aircraft: f17", "model.aircraft"),
    ("10000 ft", "10000 parsec", "model.altitude"),
    ("10000 ft", "90 km", "model.altitude"),
    ("xcg: 0.35", "xcb: 0.35", "model.params.xcb"),
    ("min: -25", "min: -40", "free_parameter.min"),
    ("speed: 500 ft/s", "speed: 500 ft", "start.trim.speed"),
    ("speed: 500 ft/s", "speed: 5 ft/s", "start.trim"),
])
def test_bad_input_names_the_key(old, new, key):
    text = BASE.replace(old, new)
    with pytest.raises(CaseError) as e:
        c = case(text)
        build.build_aircraft(c)
    assert e.value.key == key, str(e.value)


def test_other_controls_and_sections_refused():
    with pytest.raises(CaseError, match="unknown key") as e:
        case(BASE + "controls: {thrust: 3}\n")
    assert e.value.key == "controls.thrust"
    with pytest.raises(CaseError) as e:
        case(BASE + "controls: {delta_e: 30}\n")
    assert e.value.key == "controls.delta_e"


def test_cli_bad_input_one_line_exit_2(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text(BASE + "controls: {delta_r: 99}\n")
    r = CliRunner().invoke(main, ["check", str(p)])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "controls.delta_r" in lines[0] and "99" in lines[0], r.output


def test_outside_table_is_out_of_table_range():
    assert issubclass(OutsideTable, OutOfTableRange)
    ac = build.build_aircraft(case())
    lo, hi = ac.table_range("alpha")
    assert (np.degrees(lo), np.degrees(hi)) == pytest.approx((-10.0, 45.0))


def test_continue_from_trim(tmp_path):
    c = case()
    ac = build.build_aircraft(c)
    assert ac.trim_result.residual["V"] == pytest.approx(0.0, abs=1e-9)
    res = run_continue(c, output=str(tmp_path / "e.h5"), plots=False)
    b = res.branches[0]
    assert b.parameter_name == "delta_e" and b.state_names[-1] == "power"
    assert b.parameter[0] == pytest.approx(ac.controls_si["delta_e"], abs=1e-9)
    assert b.n_points >= 20 and b.n_unstable is not None
    # one point is an equilibrium of the rhs at its elevator
    sysm = build.build_system(c, ac)
    par = np.array(sysm.meta["par0"])             # [delta_e, the other controls]
    par[0] = b.parameter[-1]
    assert sysm.par_names[0] == "delta_e" and len(par) == 4
    assert np.max(np.abs(sysm.f(b.states[-1], par))) < 1e-8


def test_level_flight_matches_table_3_6_2(tmp_path):
    c = load_case_text(BASE.replace("10000 ft", "0 ft").replace("max_steps: 40", "max_steps: 400"),
                       file="lf.yaml")
    rows = [r for r in table_3_6_2() if 300 <= float(r["V_ftps"]) <= 500]
    speeds = [float(r["V_ftps"]) * FT for r in rows]
    res = run_level_flight(c, speeds[0], speeds[-1], speeds=speeds, output=str(tmp_path / "lf.h5"))
    assert res.branch.parameter.min() == pytest.approx(speeds[0])
    for r, t in zip(rows, res.trims):
        assert abs(t["controls"]["throttle"] - float(r["throttle"])) <= half_unit(r["throttle"])
        assert abs(np.degrees(t["states"]["alpha"]) - float(r["alpha_deg"])) <= half_unit(r["alpha_deg"])
        assert abs(np.degrees(t["controls"]["delta_e"]) - float(r["delta_e_deg"])) <= half_unit(r["delta_e_deg"])
        assert abs(t["branch"]["throttle"] - t["controls"]["throttle"]) < 1e-3


def test_simulate_from_trim_stays_trimmed(tmp_path):
    c = case(BASE + "simulate: {t_end: 2, rtol: 1.0e-9, atol: 1.0e-11}\n")
    res = run_simulate(c, output=str(tmp_path / "s.h5"), plots=False)
    x = res.result.x
    assert np.max(np.abs(x[-1] - x[0])) < 1e-5
