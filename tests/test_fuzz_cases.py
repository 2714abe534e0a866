"""Property-based fuzzing of case files: every generated text either validates or fails with one line
(`CaseError`, exit status 2), never a traceback.

`make test` runs a few hundred examples; `F4BIF_FUZZ=long make test PYTEST_ARGS=tests/test_fuzz_cases.py`
runs 10,000 (README, "Testing").
"""

from __future__ import annotations

import os

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import yaml  # noqa: E402

from f4bif.errors import CaseError  # noqa: E402
from f4bif.io.case import load_case_text  # noqa: E402
from f4bif.runs.common import INPUT_ERRORS  # noqa: E402

LONG = os.environ.get("F4BIF_FUZZ") == "long"
EXAMPLES = 10_000 if LONG else 150
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=not LONG,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

KEYS = ["name", "description", "model", "controls", "free_parameter", "start", "schedules", "continuation",
        "output", "periodic", "tailor", "simulate", "order", "interpolation", "sas", "fixed_states",
        "delta_stab", "delta_a", "delta_r", "thrust", "delta_tv", "min", "max", "start", "scale", "trim",
        "state", "from_result", "alpha", "beta", "p", "q", "r", "V", "ds", "ds_min", "ds_max", "max_steps",
        "detect", "direction", "discover", "discovery", "h5", "dir", "plots", "x", "y", "file", "labels",
        "yaw_rate_gain", "washout_tau", "actuator_tau", "alpha_guess_deg", "guess", "bounds", "hopf"]

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**30, 10**30),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(KEYS),
    st.text(max_size=20), st.sampled_from(["../../etc", "/etc/passwd", "x.bogusext", "r.h5", "1e-6", "HB"]))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=5), st.dictionaries(st.sampled_from(KEYS) | st.text(max_size=5), inner, max_size=6)),
    max_leaves=30)
documents = st.dictionaries(st.sampled_from(KEYS), values, max_size=8)

VALID = """\
controls: {delta_stab: -3}
free_parameter: {name: delta_stab, min: -10, max: 0}
start: {trim: {alpha_guess_deg: 5}}
continuation: {ds: 0.01}
"""


def _check(text: str, tmp_path) -> None:
    try:
        load_case_text(text, file="fuzz.yaml", base_dir=str(tmp_path))
    except INPUT_ERRORS as err:
        line = str(err)
        assert line and "Traceback" not in line and len(line) < 2000


@FUZZ
@given(doc=documents)
def test_generated_documents_validate_or_fail_in_one_line(doc, tmp_path_factory):
    _check(yaml.safe_dump(doc, allow_unicode=True), tmp_path_factory.getbasetemp())


@FUZZ
@given(edit=st.sampled_from(["continuation", "controls", "free_parameter", "start", "output", "model"]),
       value=values)
def test_one_section_of_a_valid_case_replaced(edit, value, tmp_path_factory):
    doc = yaml.safe_load(VALID)
    doc[edit] = value
    _check(yaml.safe_dump(doc, allow_unicode=True), tmp_path_factory.getbasetemp())


@FUZZ
@given(text=st.text(alphabet=st.sampled_from(list("abc:-[]{}&*!|>'\"#%@`, \n\t0123.e+") + ["\x00", "é"]),
                    max_size=200))
def test_raw_text_validates_or_fails_in_one_line(text, tmp_path_factory):
    _check(text, tmp_path_factory.getbasetemp())


def test_a_case_error_is_what_bad_input_raises():
    with pytest.raises(CaseError):
        load_case_text("model: {order: 9}\n", file="c.yaml")
