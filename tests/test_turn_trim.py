"""Coordinated-turn trim of the F-4 model (`Aircraft.trim_turn`), `f4bif trim --aircraft f4` and
`start.trim.turn_rate_deg_s` in case files."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.cli import main
from f4bif.io.case import load_case
from f4bif.model import Aircraft, TrimError
from f4bif.model.trim import flight_path_sine, lateral_specific_force, trim_turn, turn_rates
from f4bif.runs.build import build_aircraft, build_system, start_point

DEG = np.pi / 180.0


@pytest.fixture(scope="module")
def ac8():
    return Aircraft.from_config(order=8)


@pytest.fixture(scope="module")
def ac10():
    return Aircraft.from_config(order=10)


@pytest.mark.parametrize("gamma", [0.0, 3 * DEG])
def test_zero_turn_rate_is_the_wings_level_trim(ac8, gamma):
    u = ac8.controls()
    x0, u0, _ = ac8.trim_condition(u, V=150.0, gamma=gamma)
    x1, u1, solved = ac8.trim_turn(u, V=150.0, gamma=gamma, turn_rate=0.0)
    assert solved == ["delta_stab", "delta_a", "delta_r", "thrust"]
    assert np.max(np.abs(x1 - x0)) < 1e-10
    assert np.max(np.abs(u1 - u0) / np.maximum(1.0, np.abs(u0))) < 1e-10


@pytest.mark.parametrize("order", [8, 10])
@pytest.mark.parametrize("coordination", ["beta", "ay"])
def test_turn_is_an_equilibrium_with_the_turn_kinematics(ac8, ac10, order, coordination):
    ac = ac8 if order == 8 else ac10
    V, gamma, om = 150.0, 2 * DEG, 5 * DEG
    x, u, _ = ac.trim_turn(ac.controls(), V=V, gamma=gamma, turn_rate=om, coordination=coordination)
    assert np.max(np.abs(ac.f(x, u))) < 1e-9
    s = dict(zip(ac.state_names, x))
    p, q, r = turn_rates(s["phi"], s["theta"], om)
    assert abs(s["p"] - p) < 1e-12 and abs(s["q"] - q) < 1e-12 and abs(s["r"] - r) < 1e-12
    assert abs(flight_path_sine(s["alpha"], s["beta"], s["phi"], s["theta"]) - np.sin(gamma)) < 1e-10
    assert abs(s["V"] - V) < 1e-12 and u[4] == 0.0          # delta_tv held
    if coordination == "beta":
        assert abs(s["beta"]) < 1e-12
    else:
        assert abs(lateral_specific_force(ac.expand(x), ac.params.g)) < 1e-8
        assert 0 < abs(s["beta"]) < 1 * DEG
    if order == 10:
        assert abs(s["r_washout"] - r) < 1e-12 and abs(s["delta_r_act"] - u[2]) < 1e-12


def test_level_turn_bank_angle_follows_the_load_factor(ac8):
    """tan(phi) = V Omega / g holds for the wind-axis bank mu of a level turn at beta = 0 up to the side force
    of the aileron and rudder (sin(mu) = sin(phi) cos(theta) at beta = gamma = 0); the body bank phi exceeds
    mu through the pitch attitude, tan(theta) = cos(phi) tan(alpha) in a level turn at beta = 0: tan(phi) exceeds
    V Omega / g by a few percent at alpha ~ 10 deg (1/cos(theta) at the same mu)."""
    g = ac8.params.g
    for V, om in ((150.0, 5 * DEG), (200.0, 3 * DEG), (130.0, 2 * DEG)):
        x, u, _ = ac8.trim_turn(ac8.controls(), V=V, gamma=0.0, turn_rate=om)
        s = dict(zip(ac8.state_names, x))
        mu = np.arcsin(np.sin(s["phi"]) * np.cos(s["theta"]))
        assert np.tan(mu) == pytest.approx(V * om / g, rel=2e-3)
        assert np.tan(s["phi"]) == pytest.approx(V * om / g, rel=0.05)
        assert np.tan(s["theta"]) == pytest.approx(np.cos(s["phi"]) * np.tan(s["alpha"]), rel=1e-10)


def test_turn_trim_failure_says_what_was_tried(ac8):
    # a tolerance below rounding: every start stalls, and the error names the starts and the closest residual
    with pytest.raises(TrimError) as e:
        trim_turn(ac8, ac8.controls(), V=150.0, gamma=0.0, turn_rate=5 * DEG, tol=1e-300)
    msg = str(e.value)
    assert "turn trim at V = 150 m/s" in msg and "from alpha = " in msg and "closest residual" in msg


def test_turn_trim_needs_phi_and_theta():
    ac7 = Aircraft.from_config(order=5)
    with pytest.raises(ValueError, match="order 8"):
        ac7.trim_turn(V=150.0, turn_rate=5 * DEG)


def _cli(*args):
    return CliRunner().invoke(main, ["trim", "--aircraft", "f4", "--speed", "150", "--altitude", "15000ft", *args])


def test_cli_f4_turn_trim():
    r = _cli("--turn-rate", "5", "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    assert out["aircraft"] == "f4" and out["order"] == 8 and out["coordination"] == "beta = 0"
    assert out["residual_max_si"] < 1e-9
    assert out["states"]["phi"] == pytest.approx(53.714, abs=1e-3)      # reconstruction 2.0 tables
    assert out["solved"] == ["delta_stab", "delta_a", "delta_r", "thrust"]
    text = _cli("--turn-rate", "5", "--order", "10", "--gamma", "2").output
    assert "f4, order 10 trim at V = 150 m/s, h = 4572 m, gamma = 2 deg, turn rate = 5 deg/s" in text
    assert "r_washout = " in text and "residual: max" in text
    r = _cli("--turn-rate", "3", "--control", "thrust=60000", "--json")   # thrust held: gamma follows
    out = json.loads(r.output)
    assert out["controls"]["thrust"] == 60000.0 and out["condition"]["gamma"] is None
    assert out["residual_max_si"] < 1e-9 and "flight-path angle follows" in out["notes"][0]


def test_cli_f4_refuses_other_altitudes_and_orders():
    r = CliRunner().invoke(main, ["trim", "--aircraft", "f4", "--speed", "150", "--altitude", "0"])
    assert r.exit_code == 2 and r.output.count("\n") == 1
    assert "15,000 ft (4572 m)" in r.output
    r = _cli("--param", "xcg=0.3")
    assert r.exit_code == 2 and "--param" in r.output
    r = CliRunner().invoke(main, ["trim", "--aircraft", "f16-lofi", "--speed", "502ft/s", "--altitude", "0",
                                  "--order", "8"])
    assert r.exit_code == 2 and "--order" in r.output


def test_case_file_turn_trim(tmp_path, ac8):
    """`start.trim.turn_rate_deg_s` beside V and gamma_deg: the start point is the turn of `trim_turn`, and the
    solved controls other than the free parameter hold for the run."""
    p = tmp_path / "c.yaml"
    p.write_text(f"""model: {{order: 8}}
free_parameter: {{name: delta_stab, min: -21, max: 9}}
start: {{trim: {{V: 150, gamma_deg: 0, turn_rate_deg_s: 5}}}}
continuation: {{max_steps: 5}}
output: {{h5: {tmp_path}/c.h5}}
""")
    case = load_case(str(p))
    assert case.start.condition["turn_rate"] == pytest.approx(5 * DEG)
    ac = build_aircraft(case)
    system = build_system(case, ac)
    x0, par0 = start_point(case, ac, system)
    x, u, _ = ac8.trim_turn(ac8.controls(), V=150.0, gamma=0.0, turn_rate=5 * DEG)
    assert np.max(np.abs(x0 - x)) < 1e-12
    assert np.max(np.abs(par0[:4] - u[:4]) / np.maximum(1.0, np.abs(u[:4]))) < 1e-12
    assert np.max(np.abs(system.f(x0, par0))) < 1e-9
    r = CliRunner().invoke(main, ["continue", str(p), "--no-plots"])
    assert r.exit_code == 0, r.output
