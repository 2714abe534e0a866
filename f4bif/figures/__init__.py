"""Figure modules `figN_<name>.py`, each with `run(results_dir) -> list[ReportRow]`, and helpers they share."""

from __future__ import annotations

import os
import pathlib

CASES_DIR = pathlib.Path(__file__).resolve().parents[2] / "cases"


def case_path(name: str) -> pathlib.Path:
    """cases/<name>.yaml of the source tree (e.g. case_path('fig1_baseline'))."""
    p = CASES_DIR / f"{name}.yaml"
    if not p.is_file():
        from f4bif.errors import CaseError
        raise CaseError("case file not found", file=str(p))
    return p


def run_continue_case(name: str, results_dir: os.PathLike | str, plots: bool = True):
    """Run `f4bif continue` on cases/<name>.yaml, writing <results_dir>/<name>.h5 (and the case's plots)."""
    from f4bif.io.case import load_case
    from f4bif.pipeline import run_continue
    case = load_case(case_path(name))
    return run_continue(case, output=str(pathlib.Path(results_dir) / f"{name}.h5"), plots=plots)
