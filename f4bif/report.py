"""Paper-vs-ours rows (`ReportRow`) and the writer of `results/REPORT.md`."""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
import os
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

from f4bif import __version__, files

HEADER = """# f4bif: reproduction of Lowenberg (1998)

The aircraft data are a documented, calibrated **reconstruction** of an F-4J-class data set (see
`docs/model.md`), not the original Mitchell, Johnston & Myers (1980) tables: the rows below compare the
paper's published values with what f4bif computes from that reconstruction.
"""


@dataclass
class ReportRow:
    """One target: the paper's value, ours, the tolerance and whether it passed (None: not judged)."""

    id: str
    what: str
    paper: str
    ours: str
    tolerance: str = ""
    passed: bool | None = None
    runtime_s: float | None = None
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "ReportRow":
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


def _cell(x: Any) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def _verdict(p: bool | None) -> str:
    return "pass" if p is True else ("**FAIL**" if p is False else "—")


def _secs(t: float | None) -> str:
    return "" if t is None or (isinstance(t, float) and math.isnan(t)) else f"{t:.1f}"


def render(figures: Mapping[str, Mapping[str, Any]], commit: str | None = None,
           now: _dt.datetime | None = None) -> str:
    """REPORT.md text. `figures`: module name -> {'rows': [ReportRow], 'runtime_s', 'error', 'finished'}."""
    now = now or _dt.datetime.now(_dt.timezone.utc)
    rows = [r for f in figures.values() for r in f.get("rows", [])]
    n_pass = sum(r.passed is True for r in rows)
    n_fail = sum(r.passed is False for r in rows)
    n_none = sum(r.passed is None for r in rows)
    errors = {k: f["error"] for k, f in figures.items() if f.get("error")}
    out = [HEADER]
    out.append(f"Generated {now.isoformat(timespec='seconds')} by f4bif {__version__}"
               + (f" (commit {commit})" if commit else "") + ".\n")
    out.append(f"**{n_pass} passed, {n_fail} failed, {n_none} not judged"
               + (f", {len(errors)} figure module(s) raised" if errors else "") + ".**\n")
    out.append("## Targets\n")
    out.append("| id | what | paper | ours | tolerance | result | time (s) | note |")
    out.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        out.append("| " + " | ".join(_cell(c) for c in (r.id, r.what, r.paper, r.ours, r.tolerance,
                                                        _verdict(r.passed), _secs(r.runtime_s), r.note)) + " |")
    if not rows:
        out.append("| — | no figure module has reported yet | | | | | | |")
    out.append("\n## Run times\n")
    out.append("| figure module | time (s) | finished | status |")
    out.append("| --- | --- | --- | --- |")
    for k, f in figures.items():
        status = "raised: " + _cell(f["error"]) if f.get("error") else f"{len(f.get('rows', []))} row(s)"
        out.append(f"| {k} | {_secs(f.get('runtime_s'))} | {f.get('finished', '')} | {status} |")
    return "\n".join(out) + "\n"


def save_figure_rows(results_dir: str | os.PathLike, module: str, rows: Iterable[ReportRow],
                     runtime_s: float, error: str | None = None) -> None:
    """Keep one figure module's rows in results/.report/<module>.json so single-figure runs merge."""
    rec = {"rows": [r.to_dict() for r in rows], "runtime_s": runtime_s, "error": error,
           "finished": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
    files.write_text(os.path.join(results_dir, ".report", f"{module}.json"), json.dumps(rec, indent=1))


def load_figure_rows(results_dir: str | os.PathLike, modules: Iterable[str]) -> dict[str, dict[str, Any]]:
    out = {}
    for m in modules:
        p = os.path.join(results_dir, ".report", f"{m}.json")
        if os.path.isfile(p):
            with open(p, encoding="utf-8") as fh:
                rec = json.load(fh)
            rec["rows"] = [ReportRow.from_dict(r) for r in rec.get("rows", [])]
            out[m] = rec
    return out


def write_report(path: str | os.PathLike, figures: Mapping[str, Mapping[str, Any]],
                 commit: str | None = None) -> str:
    """Render and write REPORT.md atomically; returns its path."""
    return files.write_text(path, render(figures, commit))
