"""Figure modules `figN_<name>.py`, each with `run(results_dir) -> list[ReportRow]`, and helpers they share."""

from __future__ import annotations

import pathlib

from f4bif.errors import CaseError

CASES_DIR = pathlib.Path(__file__).resolve().parents[2] / "cases"


def case_path(name: str) -> pathlib.Path:
    """cases/<name>.yaml of the source tree (e.g. case_path('fig1_baseline'))."""
    p = CASES_DIR / f"{name}.yaml"
    if not p.is_file():
        raise CaseError("case file not found", file=str(p))
    return p
