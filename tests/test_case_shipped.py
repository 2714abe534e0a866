"""Every case file under cases/ validates (a schedule made by an earlier figure may not exist yet)."""

from __future__ import annotations

import pathlib

import pytest

from f4bif.io.case import load_case
from f4bif.errors import CaseError

CASES = sorted((pathlib.Path(__file__).resolve().parents[1] / "cases").glob("*.yaml"))


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_shipped_case_validates(path):
    try:
        case = load_case(path)
    except CaseError as err:
        # only acceptable failure: an input produced by another figure run (results/...) is missing
        assert "not found" in str(err) and "results" in str(err), str(err)
        return
    assert case.name == path.stem
    assert case.output_h5.endswith(f"{path.stem}.h5")
