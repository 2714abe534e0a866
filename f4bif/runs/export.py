"""`f4bif export`: the branches and special points of a result as MATLAB .mat or CSV, in display units."""

from __future__ import annotations

import csv
import os
import re

import numpy as np

from f4bif import units
from f4bif.errors import CaseError
from f4bif.files import atomic_path
from f4bif.io.hdf5 import read_results
from f4bif.io.points import point_records

FORMATS = ("mat", "csv")


def _title(name: str) -> str:
    u = units.display_unit(name)
    return f"{name} [{u}]" if u else name


def _ident(bid: str) -> str:
    """A MATLAB field name for a branch id ('0' -> 'b_0')."""
    return "b_" + re.sub(r"\W", "_", str(bid))


def branch_table(b) -> tuple[list[str], np.ndarray]:
    """Header (name [unit]) and rows of one equilibrium branch: point, parameter, states, stable, n_unstable."""
    scale = getattr(b, "scale", 1.0)
    cols = [np.arange(b.n_points), units.to_display(b.parameter_name, np.asarray(b.parameter) * scale)]
    head = ["point", _title(b.parameter_name)]
    for k, n in enumerate(b.state_names):
        cols.append(units.to_display(n, np.asarray(b.states)[:, k]))
        head.append(_title(n))
    if b.stable is not None:
        cols.append(np.asarray(b.stable, dtype=float))
        head.append("stable [1/0]")
    if b.n_unstable is not None:
        cols.append(np.asarray(b.n_unstable, dtype=float))
        head.append("n_unstable")
    return head, np.column_stack([np.asarray(c, dtype=float) for c in cols])


def run_export(result: str, fmt: str, output: str | None = None) -> list[str]:
    """Write `result` as fmt 'mat' (one file, default RESULT.mat: a struct per branch and a points struct
    array) or 'csv' (a folder, default RESULT_csv/: one <branch>.csv per branch and points.csv). Returns
    the paths written."""
    if fmt not in FORMATS:
        raise CaseError(f"unknown format; use one of {', '.join(FORMATS)}", key="--format", value=fmt)
    res = read_results(result)
    stem = os.path.splitext(result)[0]
    recs = point_records(res.branches, res.periodic)
    if fmt == "mat":
        from scipy.io import savemat  # deferred: scipy.io only for this export
        out = output or stem + ".mat"
        branches = {}
        for b in res.branches:
            head, rows = branch_table(b)
            branches[_ident(b.id)] = {"id": b.id, "label": b.label or "", "columns": np.array(head, dtype=object),
                                      "data": rows}
        points = {k: np.array([r.get(k, "") for r in recs], dtype=object) for k in ("type", "branch", "status")}
        points["index"] = np.array([r["index"] for r in recs], dtype=float)
        points["label"] = np.arange(1, len(recs) + 1, dtype=float)
        names = sorted({n for r in recs for n in list(r["parameter"]) + list(r["state"])})
        for n in names:
            points[n] = np.array([_val(r, n) for r in recs], dtype=float)
        points["units"] = np.array([_title(n) for n in names], dtype=object)
        with atomic_path(out, suffix=".mat") as tmp:
            savemat(tmp, {"branches": branches, "points": points, "source": os.path.basename(result)})
        return [out]
    folder = output or stem + "_csv"
    os.makedirs(folder, exist_ok=True)
    paths = []
    for b in res.branches:
        head, rows = branch_table(b)
        p = os.path.join(folder, f"branch_{re.sub(r'[^A-Za-z0-9_.-]', '_', str(b.id))}.csv")
        _write_csv(p, head, [[_cell(v) for v in row] for row in rows])
        paths.append(p)
    names = []
    for r in recs:
        for n in list(r["parameter"]) + list(r["state"]):
            if n not in names:
                names.append(n)
    head = ["LAB", "type", "branch", "label", "index", "status"] + [_title(n) for n in names] + \
        ["frequency [rad/s]", "lyapunov l1", "period [s]"]
    rows = []
    for lab, r in enumerate(recs, start=1):
        rows.append([lab, r["type"], r["branch"], r["label"] or "", r["index"], r["status"]]
                    + [_cell(_val(r, n)) for n in names]
                    + [_cell(r.get("frequency")), _cell(r.get("lyapunov")), _cell(r.get("period"))])
    p = os.path.join(folder, "points.csv")
    _write_csv(p, head, rows)
    return paths + [p]


def _val(r: dict, n: str) -> float:
    v = r["parameter"].get(n, r["state"].get(n))
    return float("nan") if v is None or isinstance(v, list) else float(v)


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, list):
        return f"{v[0]:.10g}{v[1]:+.10g}i"
    v = float(v)
    return "" if not np.isfinite(v) else f"{v:.10g}"


def _write_csv(path: str, head: list[str], rows: list[list]) -> None:
    with atomic_path(path, suffix=".csv") as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(head)
            w.writerows(rows)
