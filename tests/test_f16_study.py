"""The F-16 high-fidelity study (f4bif/figures/f16_hifi.py, `make f16`): the case files validate, the
continuation's alpha bound is the basic tables' -20 ... 90 deg (the leading-edge-flap tables extrapolate
above 45 deg), the model has no mirror symmetry, the split-stabilator definition of the tailoring study is
f16-hifi, and a short continuation on the high-alpha branch of cases/f16_hifi_elevator.yaml passes
alpha = 45 deg and finds the Hopf point results/F16_REPORT.md lists there."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from f4bif.aircraft import FlightModel, load
from f4bif.errors import CaseError
from f4bif.io.case import load_case, load_case_text
from f4bif.results import PointType
from f4bif.runs import build
from f4bif.runs.continue_ import run_continue

ROOT = pathlib.Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
NEW = ["f16_hifi_elevator", "f16_hifi_periodic", "f16_tailor", "f16_scheduled", "f16_tailor_simulate"]

# thrust (lbf) and lateral controls (deg) of the 500 ft/s, 10,000 ft trim of f16_hifi_elevator (cubic)
TRIM = {"thrust": 2025.5546, "delta_a": -0.0271225, "delta_r": -0.5587605}

HIGH_ALPHA = f"""
name: hi
model: {{aircraft: f16-hifi, altitude: 10000 ft, interpolation: cubic, params: {{xcg: 0.30}}}}
controls: {{thrust: {TRIM['thrust']}, delta_h: -22.880086, delta_a: {TRIM['delta_a']}, delta_r: {TRIM['delta_r']}}}
start:
  state: {{V: 67.31708, alpha: 43.93172, beta: -0.3391763, phi: -33.08077, theta: -19.61905, p: -4.329336,
          q: 6.629215, r: -10.17666}}
free_parameter: {{name: delta_h, min: -24.9, max: 24.9}}
continuation: {{ds: 0.05, ds_max: 0.5, max_steps: 14, direction: backward, detect: [HB, LP]}}
"""


def _schedule_csv(tmp_path) -> pathlib.Path:
    p = tmp_path / "f16_tailor_schedule.csv"
    p.write_text("# schedule: delta_s as a function of alpha\n# units: alpha deg, delta_s deg\n# kind: cubic\n"
                 "# start: 9.25\n# beyond: hold\nalpha,delta_s\n8.75,0.2\n9.25,0.0\n20,-3.1\n31,-3.7\n")
    return p


@pytest.mark.parametrize("name", NEW)
def test_new_case_files_validate(name, tmp_path):
    path = CASES / f"{name}.yaml"
    text = path.read_text(encoding="utf-8")
    text = text.replace("../results/f16_tailor_schedule.csv", str(_schedule_csv(tmp_path)))
    text = text.replace("../results/f16_hifi_elevator.h5", str(tmp_path / "e.h5"))
    try:
        case = load_case_text(text, file=str(path), base_dir=str(path.parent))
    except CaseError as err:        # the periodic case reads a result file that the study writes first
        assert name == "f16_hifi_periodic" and "e.h5" in str(err), str(err)
        return
    assert case.name == name and case.declarative
    if name in ("f16_scheduled", "f16_tailor_simulate"):
        assert [s.control for s in case.schedules] == ["delta_s"]
    if name == "f16_tailor":
        assert (case.tailor.state, case.tailor.control) == ("alpha", "delta_s")


def test_tailor_case_controls_are_the_trims():
    """The tailoring cases hold thrust and the lateral controls at f16_hifi_elevator's trim."""
    ac = build.build_aircraft(load_case(CASES / "f16_hifi_elevator.yaml"))
    c = ac.controls_si
    assert c["thrust"] / 4.4482216152605 == pytest.approx(TRIM["thrust"], rel=1e-7)
    for k in ("delta_a", "delta_r"):
        assert np.degrees(c[k]) == pytest.approx(TRIM[k], abs=1e-6)
    for name in ("f16_tailor", "f16_tailor_simulate"):
        text = (CASES / f"{name}.yaml").read_text(encoding="utf-8")
        assert all(f"{k}: {v}" in text for k, v in TRIM.items()), name


def test_alpha_bound_is_the_basic_tables():
    hifi = build.build_aircraft(load_case_text("model: {aircraft: f16-hifi}\n", file="h.yaml"))
    lofi = build.build_aircraft(load_case_text("model: {aircraft: f16-lofi}\n", file="l.yaml"))
    assert np.degrees(hifi.table_range("alpha")) == pytest.approx((-20.0, 90.0))
    assert np.degrees(hifi.table_range("beta")) == pytest.approx((-30.0, 30.0))
    assert np.degrees(lofi.table_range("alpha")) == pytest.approx((-10.0, 45.0))   # every table extrapolates
    assert not hifi.mirror_symmetric() and lofi.mirror_symmetric()
    s = hifi.system("delta_h")
    assert s.symmetry is None and s.par_names == ("delta_h", "thrust", "delta_a", "delta_r")
    assert lofi.system("delta_e").symmetry is not None


def test_split_definition_is_f16_hifi():
    a = FlightModel(load("f16-hifi"))
    b = FlightModel(load(str(CASES / "f16_hifi_split")))
    rng = np.random.default_rng(3)
    for _ in range(4):
        x = [60 + 150 * rng.random(), np.radians(rng.uniform(-15, 85)), np.radians(rng.uniform(-20, 20)),
             0.3, 0.2, 0.0, 0.3, -0.2, 0.1, 0.0, 0.0, 2000.0]
        dh, ds = np.radians(rng.uniform(-20, 20)), np.radians(rng.uniform(-4, 4))
        ca = {"thrust": 20000.0, "delta_h": dh, "delta_a": 0.02, "delta_r": -0.03}
        cb = {"thrust": 20000.0, "delta_p": dh - ds, "delta_s": ds, "delta_a": 0.02, "delta_r": -0.03}
        np.testing.assert_allclose(b.rhs(x, cb, {}), a.rhs(x, ca, {}), rtol=1e-13, atol=1e-13)
    # apart from the split, the file is the shipped one
    ship = (ROOT / "f4bif/data/aircraft/f16-hifi/aircraft.yaml").read_text(encoding="utf-8").splitlines()
    split = (CASES / "f16_hifi_split/aircraft.yaml").read_text(encoding="utf-8")
    split = split.replace("../../f4bif/data/aircraft/f16-hifi/", "").splitlines()
    body = [ln for ln in ship if not ln.startswith("#") and "delta_h: {unit: deg" not in ln and "name: f16" not in ln]
    rest = set(split)
    assert [ln for ln in body if ln not in rest] == []


def test_short_hifi_continuation_passes_45_deg(tmp_path):
    """From alpha 43.9 deg nose-up on the discovered branch of f16_hifi_elevator that reaches alpha 47 deg at
    delta_h -24.9 deg: past 45 deg, with the Hopf point at delta_h -24.51 deg, alpha 46.21 deg of that run."""
    case = load_case_text(HIGH_ALPHA, file=str(tmp_path / "hi.yaml"))
    res = run_continue(case, output=str(tmp_path / "hi.h5"), plots=False)
    b = res.branches[0]
    alpha = np.degrees(b.states[:, list(b.state_names).index("alpha")])
    assert alpha.min() < 45.0 < alpha.max()
    hb = [sp for sp in b.special_points if sp.type == PointType.HB]
    assert hb, [sp.type for sp in b.special_points]
    h = min(hb, key=lambda sp: abs(np.degrees(sp.parameter["delta_h"]) + 24.51))
    assert np.degrees(h.parameter["delta_h"]) == pytest.approx(-24.513, abs=0.01)
    assert np.degrees(h.state[1]) == pytest.approx(46.21, abs=0.05)
    system = build.build_system(case, build.build_aircraft(case))
    par = np.array(system.meta["par0"])
    k = int(np.argmax(alpha))
    par[0] = b.parameter[k]
    assert np.max(np.abs(system.f(b.states[k], par))) < 1e-8
