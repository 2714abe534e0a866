"""Case files: every class of bad input raises one CaseError naming file, key path and value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from f4bif.io.case import load_case, load_case_text
from f4bif.errors import CaseError
from f4bif.units import DEG

GOOD = """\
name: demo
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -2, thrust: 60000}
free_parameter: {name: delta_stab, min: -21, max: 9}
start:
  trim: {alpha_guess_deg: 5, guess: {V: 150}}
continuation:
  ds: 0.01
  ds_min: 1e-7
  detect: [LP, HB]
  labels: {"0": A}
"""


def _err(write_case, text):
    p = write_case(text)
    with pytest.raises(CaseError) as ei:
        load_case(p)
    return p, ei.value, str(ei.value)


def test_good_case_converts_to_internal_units(write_case):
    case = load_case(write_case(GOOD))
    assert case.name == "demo"
    assert case.model["order"] == 8 and case.model["interpolation"] == "cubic"
    assert math.isclose(case.controls["delta_stab"], -2 * DEG, rel_tol=1e-15)
    assert case.controls["thrust"] == 60000.0
    assert case.controls["delta_tv"] == 0.0
    assert math.isclose(case.free.min, -21 * DEG) and math.isclose(case.free.max, 9 * DEG)
    assert math.isclose(case.free.start, -2 * DEG)
    assert case.start.kind == "trim"
    assert math.isclose(case.start.state["alpha"], 5 * DEG) and case.start.state["V"] == 150.0
    assert case.continuation.options.ds_min == 1e-7     # 1e-7 without a dot is a float
    assert sorted(t.value for t in case.continuation.options.detect) == ["HB", "LP"]
    assert case.continuation.options.max_steps == 500   # default filled in
    assert case.output_h5.endswith("demo.h5")
    assert case.plots == ({"x": "delta_stab", "y": "alpha"},)
    assert case.text.startswith("name: demo")


def test_unknown_key_suggests(write_case):
    p, e, msg = _err(write_case, GOOD.replace("ds_min: 1e-7", "ds_mn: 1e-7"))
    assert e.key == "continuation.ds_mn"
    assert "did you mean 'ds_min'" in msg and str(p) in msg
    assert f"{p}:9" in msg                              # line of the offending key


def test_unknown_top_level_section_suggests(write_case):
    _, e, msg = _err(write_case, GOOD + "contination: {}\n")
    assert e.key == "contination" and "did you mean 'continuation'" in msg


@pytest.mark.parametrize("snippet,key,value", [
    ("model: {order: eight}", "model.order", "eight"),
    ("continuation: {max_steps: 10.5}", "continuation.max_steps", 10.5),
    ("continuation: {discover: 'yes'}", "continuation.discover", "yes"),
    ("controls: {delta_a: [1, 2]}", "controls.delta_a", [1, 2]),
])
def test_wrong_type(write_case, snippet, key, value):
    _, e, msg = _err(write_case, snippet + "\n")
    assert e.key == key and e.value == value and "must be" in msg


@pytest.mark.parametrize("snippet,key", [
    ("model: {order: 6}", "model.order"),
    ("controls: {delta_stab: -25}", "controls.delta_stab"),
    ("controls: {delta_tv: 23}", "controls.delta_tv"),
    ("controls: {thrust: -1}", "controls.thrust"),
    ("model: {interpolation: cubik}", "model.interpolation"),
    ("free_parameter: {name: delta_stab, min: -30, max: 0}", "free_parameter.min"),
    ("free_parameter: {name: delta_stab, min: 0, max: -5}", "free_parameter.max"),
    ("continuation: {ds: 0.5}", "continuation.ds_max"),
    ("continuation: {ds: 0}", "continuation.ds"),
    ("continuation: {ds: -0.01}", "continuation.ds"),
    ("start: {state: {p: 0, q: 0, r: 0, alpha: 200, beta: 0, V: 150, phi: 0, theta: 0}}", "start.state.alpha"),
])
def test_out_of_range(write_case, snippet, key):
    _, e, msg = _err(write_case, snippet + "\n")
    assert e.key == key, msg


def test_enum_suggestion(write_case):
    _, e, msg = _err(write_case, "model: {interpolation: cubik}\n")
    assert "did you mean 'cubic'" in msg


def test_scale_allows_beyond_travel(write_case):
    case = load_case(write_case("free_parameter: {name: delta_stab, min: -20, max: 7.5, scale: 4}\n"
                                "controls: {delta_stab: -8}\n"))
    assert case.free.scale == 4.0
    assert math.isclose(case.free.start, -2 * DEG)      # start of p = delta_stab / k
    assert math.isclose(case.controls["delta_stab"], -8 * DEG)


def test_missing_file(write_case):
    _, e, msg = _err(write_case, "model: {aero_tables: no_such_dir}\n")
    assert e.key == "model.aero_tables" and "not found" in msg and "no_such_dir" in msg
    _, e, msg = _err(write_case, "schedules: [{control: delta_tv, state: alpha, table: sched.csv}]\n")
    assert e.key == "schedules[0].table"


def test_missing_case_file(tmp_path):
    with pytest.raises(CaseError, match="case file not found"):
        load_case(tmp_path / "nope.yaml")


@pytest.mark.parametrize("text,line,col", [
    ("model: {order: 8\n", 2, 1),
    ("model:\n  order: 8\n   bad: 1\n", 3, 7),
    ("a: [1, 2\n", 2, 1),
])
def test_yaml_syntax_error_line_col(write_case, text, line, col):
    _, e, msg = _err(write_case, text)
    assert f"line {line}, column {col}" in msg and "YAML syntax error" in msg


def test_duplicate_key(write_case):
    p, e, msg = _err(write_case, "model: {order: 8}\nmodel: {order: 7}\n")
    assert e.key == "model" and "duplicate" in msg and f"{p}:2" in msg


def test_start_needs_exactly_one(write_case):
    _, e, msg = _err(write_case, "start: {}\n")
    assert "needs one of trim, state, from_result" in msg
    _, e, msg = _err(write_case, "start: {trim: {}, state: {}}\n")
    assert "only one of" in msg


def test_explicit_state_checks_order(write_case):
    _, e, msg = _err(write_case, "model: {order: 5}\nstart: {state: {p: 0, q: 0, r: 0, alpha: 5, beta: 0}}\n"
                     "model2: 1\n")
    assert e.key == "model2"
    case = load_case(write_case("model: {order: 5, fixed_states: {V: 150, phi: 0, theta: 5}}\n"
                                "start: {state: {p: 0, q: 1, r: 0, alpha: 5, beta: 0}}\n"))
    assert math.isclose(case.start.state["q"], DEG) and case.model["fixed_states"]["V"] == 150.0
    _, e, msg = _err(write_case, "model: {order: 7}\nstart: {state: {p: 0, q: 0, r: 0, alpha: 5, beta: 0}}\n")
    assert "missing phi, theta" in msg
    _, e, msg = _err(write_case, "model: {order: 8, fixed_states: {V: 150}}\n")
    assert e.key == "model.fixed_states.V"


def test_schedule_from_csv(write_case, tmp_path):
    (tmp_path / "s.csv").write_text("# provenance: test\nalpha,delta_tv\n18.6,0\n30,9\n40,17.84\n")
    case = load_case(write_case("schedules: [{control: delta_tv, state: alpha, table: s.csv}]\n"))
    sc = case.schedules[0]
    np.testing.assert_allclose(sc.x, np.array([18.6, 30, 40]) * DEG, rtol=1e-15)
    np.testing.assert_allclose(sc.y, np.array([0, 9, 17.84]) * DEG, rtol=1e-15)
    (tmp_path / "bad.csv").write_text("alpha,delta_tv\n12,0\n15,9\n14,3\n")
    _, e, msg = _err(write_case, "schedules: [{control: delta_tv, state: alpha, table: bad.csv}]\n")
    assert "monotonic" in msg
    (tmp_path / "nocol.csv").write_text("alpha,dtv\n18.6,0\n15,9\n")
    _, e, msg = _err(write_case, "schedules: [{control: delta_tv, state: alpha, table: nocol.csv}]\n")
    assert "no column 'delta_tv'" in msg


def test_plot_variable_checked(write_case):
    _, e, msg = _err(write_case, "output: {plots: [{x: delta_stab, y: alpah}]}\n")
    assert e.key == "output.plots[0].y" and "did you mean 'alpha'" in msg


def test_require_section(write_case):
    case = load_case(write_case("model: {order: 8}\n"))
    with pytest.raises(CaseError, match="required by `f4bif continue`"):
        case.require("free_parameter", "continue")


def test_text_without_file():
    case = load_case_text("model: {order: 7}\n")
    assert case.model["order"] == 7 and case.path is None
    with pytest.raises(CaseError, match=r"line 1"):
        load_case_text("model: {ordr: 7}\n")


def test_registered_section_default_none_is_absent():
    from f4bif.io import case as case_mod
    from f4bif.io.schema import Mapping, Scalar
    spec = Mapping({"k": Scalar(float, required=True)}, default=None)
    case_mod.register_section("zz_test", spec, lambda v, s, ctx: {"k2": v["k"] * 2})
    try:
        assert "zz_test" not in load_case_text("model: {order: 8}\n").sections
        c = load_case_text("zz_test: {k: 1.5}\n")
        assert c.sections["zz_test"] == {"k2": 3.0}
        with pytest.raises(CaseError, match="zz_test.k"):
            load_case_text("zz_test: {}\n")
    finally:
        case_mod._EXTRA_SECTIONS.pop("zz_test")


def test_sas_keys_checked(write_case):
    _, e, msg = _err(write_case, "model: {order: 10, sas: {yaw_rate_gian: 1.0}}\n")
    assert e.key == "model.sas.yaw_rate_gian" and "did you mean 'yaw_rate_gain'" in msg
    _, e, msg = _err(write_case, "model: {order: 8, sas: {yaw_rate_gain: 1.0}}\n")
    assert e.key == "model.sas" and "order 10" in msg


def test_sas_states_in_case_files():
    case = load_case_text("model: {order: 10}\noutput: {plots: [{x: delta_stab, y: r_washout}]}\n")
    assert case.plots[0]["y"] == "r_washout"
    with pytest.raises(CaseError, match="output.plots"):
        load_case_text("model: {order: 8}\noutput: {plots: [{x: delta_stab, y: r_washout}]}\n")


def test_unknown_state_name(write_case):
    _, e, msg = _err(write_case, "start: {trim: {guess: {alpah: 5}}}\n")
    assert e.key == "start.trim.guess.alpah" and "did you mean 'alpha'" in msg
    _, e, msg = _err(write_case, "start: {trim: {guess: {zzz: 5}}}\n")
    assert e.key == "start.trim.guess.zzz" and "unknown state" in msg
    case = load_case(write_case("model: {order: 10}\nstart: {trim: {guess: {r_washout: 0.5}}}\n"))
    assert case.start.state["r_washout"] == 0.5
