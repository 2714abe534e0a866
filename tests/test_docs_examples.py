"""The Python examples of docs/api.md and README.md run as written."""

from __future__ import annotations

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _blocks(path: pathlib.Path, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", path.read_text(), re.S)


# self-contained examples: the blocks that import what they use (the others are call signatures)
API_EXAMPLES = [b for b in _blocks(ROOT / "docs" / "api.md", "python") if re.search(r"^(import|from) ", b, re.M)]


def test_api_md_has_examples():
    assert len(API_EXAMPLES) >= 2


@pytest.mark.parametrize("code", API_EXAMPLES, ids=lambda c: c.splitlines()[0][:40])
def test_api_md_example_runs(code, capsys):
    exec(compile(code, "docs/api.md", "exec"), {"__name__": "__docs__"})


def test_readme_python_example_runs_on_the_minimal_case(tmp_path, monkeypatch):
    readme = ROOT / "README.md"
    (case,) = [b for b in _blocks(readme, "yaml") if b.startswith("name: baseline")]
    (code,) = _blocks(readme, "python")
    (tmp_path / "baseline.yaml").write_text(case)
    monkeypatch.chdir(tmp_path)
    ns = {"__name__": "__docs__"}
    exec(compile(code, "README.md", "exec"), ns)
    assert ns["branch"].n_points > 10
    assert (tmp_path / "results" / "baseline.h5").is_file()
