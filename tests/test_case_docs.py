"""The complete YAML examples in docs/case-files.md and README.md validate (docs stay true)."""

from __future__ import annotations

import pathlib
import re

import pytest

from f4bif.io.case import load_case_text
from f4bif.errors import CaseError

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _blocks():
    out = []
    for doc in ("docs/case-files.md", "README.md"):
        text = (ROOT / doc).read_text()
        for i, m in enumerate(re.finditer(r"```yaml\n(.*?)```", text, re.S)):
            if re.search(r"^name:", m.group(1), re.M):
                out.append(pytest.param(m.group(1), id=f"{doc}#{i}"))
    return out


@pytest.mark.parametrize("text", _blocks())
def test_doc_example_validates(text):
    try:
        case = load_case_text(text, file="example.yaml", base_dir=str(ROOT / "cases"))
    except CaseError as err:
        assert "not found" in str(err) and "results" in str(err), str(err)
        return
    assert case.name


def test_there_are_examples():
    assert len(_blocks()) >= 5
