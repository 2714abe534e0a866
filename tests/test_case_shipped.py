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


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_shipped_case_checks_through_the_cli(path):
    """`f4bif check` describes every shipped case in one line (declarative aircraft included), or refuses
    one whose input another run makes with exit 2 and one line, never with a traceback."""
    from click.testing import CliRunner

    from f4bif.cli import main

    res = CliRunner().invoke(main, ["check", "--no-model", str(path)])
    if res.exit_code == 2:
        assert "not found" in res.output and "results" in res.output and "Traceback" not in res.output, res.output
        return
    assert res.exit_code == 0, res.output
    line = res.output.strip()
    assert line.startswith(f"{path}: ok (") and line.endswith(f"{path.stem}.h5)"), line
    if "f16" in path.stem:
        assert "aircraft " in line and "altitude" in line
