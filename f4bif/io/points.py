"""Special points of a result as the JSON contract of docs/results-format.md and as an AUTO-07p-like terminal table."""

from __future__ import annotations

import json
import math
from typing import Any, Iterable

import numpy as np

from f4bif import units
from f4bif.results import Branch, PeriodicBranch, SpecialPoint

_DATA_KEYS = ("frequency", "period", "multipliers", "lyapunov", "eigenvalues")


def _num(x: Any) -> Any:
    """JSON-safe number: complex -> [re, im], NaN/inf -> None."""
    if isinstance(x, (complex, np.complexfloating)):
        return [_num(float(x.real)), _num(float(x.imag))]
    x = float(x)
    return x if math.isfinite(x) else None


def _vec(v: Any) -> list:
    a = np.asarray(v).ravel()
    return [_num(x) for x in a]


def point_record(branch: Branch | PeriodicBranch, sp: SpecialPoint) -> dict[str, Any]:
    """One special point as the JSON object of the contract (display units; frequency in rad/s)."""
    rec: dict[str, Any] = {
        "type": getattr(sp.type, "value", str(sp.type)),
        "branch": branch.id,
        "label": branch.label,
        "kind": "periodic" if isinstance(branch, PeriodicBranch) else branch.kind,
        "index": int(sp.index),
        "status": getattr(sp.status, "value", str(sp.status)),
        "parameter": {k: _num(units.to_display(k, float(v))) for k, v in sp.parameter.items()},
    }
    state = np.asarray(sp.state, float).ravel()
    rec["state"] = {n: _num(units.to_display(n, state[i])) for i, n in enumerate(branch.state_names)
                    if i < state.size}
    for key in _DATA_KEYS:
        if key in sp.data and sp.data[key] is not None:
            v = sp.data[key]
            rec[key] = _vec(v) if np.ndim(v) > 0 else _num(v)
    if sp.tolerance is not None:
        rec["tolerance"] = _num(sp.tolerance)
    return rec


def point_records(branches: Iterable[Branch], periodic: Iterable[PeriodicBranch] = ()) -> list[dict]:
    """All special points, equilibrium branches first, in file order."""
    out = []
    for b in list(branches) + list(periodic):
        for sp in b.special_points:
            out.append(point_record(b, sp))
    return out


def points_json(branches: Iterable[Branch], periodic: Iterable[PeriodicBranch] = ()) -> str:
    """One JSON array, one special point per line."""
    recs = point_records(branches, periodic)
    if not recs:
        return "[]"
    return "[\n" + ",\n".join(" " + json.dumps(r, allow_nan=False) for r in recs) + "\n]"


_TINY = 1e-14   # display values below this (rounding noise of a zero) print as 0 in the table


def _fmt(x: Any) -> str:
    if x is None:
        return "nan"
    if isinstance(x, list):
        return f"{x[0]:.4g}{x[1]:+.4g}i"
    return "0" if abs(x) < _TINY else f"{x:.6g}"


def points_table(branches: Iterable[Branch], periodic: Iterable[PeriodicBranch] = (),
                 states: Iterable[str] | None = None) -> str:
    """Fixed-width table: BR PT TY LAB, the free parameter, the chosen states (display units), extras.

    PT is the branch point index, LAB a running label over the file (as AUTO-07p numbers its labels).
    """
    recs = point_records(branches, periodic)
    if not recs:
        return "no special points"
    pnames: list[str] = []
    for r in recs:
        for k in r["parameter"]:
            if k not in pnames:
                pnames.append(k)
    snames = list(states) if states is not None else list(recs[0]["state"])
    head = [f"{'BR':>6}", f"{'PT':>5}", f"{'TY':>4}", f"{'LAB':>4}", f"{'STATUS':>10}"]
    widths = {}
    for n in pnames + snames:
        u = units.display_unit(n)
        title = n + (f" [{u}]" if u else "")
        widths[n] = max(14, len(title) + 2)
        head.append(f"{title:>{widths[n]}}")
    head.append("  notes")
    lines = ["".join(head)]
    for lab, r in enumerate(recs, start=1):
        br = r["label"] or r["branch"]
        row = [f"{br:>6}", f"{r['index']:>5}", f"{r['type']:>4}", f"{lab:>4}", f"{r['status']:>10}"]
        for n in pnames:
            row.append(f"{_fmt(r['parameter'].get(n)):>{widths[n]}}")
        for n in snames:
            row.append(f"{_fmt(r['state'].get(n)):>{widths[n]}}")
        notes = []
        if "frequency" in r:
            notes.append(f"omega={_fmt(r['frequency'])} rad/s")
        if "lyapunov" in r:
            notes.append(f"l1={_fmt(r['lyapunov'])}")
        if "period" in r:
            notes.append(f"T={_fmt(r['period'])} s")
        row.append("  " + " ".join(notes))
        lines.append("".join(row).rstrip())
    return "\n".join(lines)
