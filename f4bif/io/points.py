"""Special points of a result as the JSON contract of docs/results-format.md and as an AUTO-07p-like terminal table."""

from __future__ import annotations

import json
import math
from typing import Any, Iterable

import numpy as np

from f4bif import units
from f4bif.results import Branch, CycleCurve, PeriodicBranch, SpecialPoint

_DATA_KEYS = ("frequency", "period", "ns_angle", "multipliers", "lyapunov", "eigenvalues")


def _num(x: Any) -> Any:
    """JSON-safe number: complex -> [re, im], NaN/inf -> None."""
    if isinstance(x, (complex, np.complexfloating)):
        return [_num(float(x.real)), _num(float(x.imag))]
    x = float(x)
    return x if math.isfinite(x) else None


def _vec(v: Any) -> list:
    a = np.asarray(v).ravel()
    return [_num(x) for x in a]


def point_record(branch: Branch | PeriodicBranch | CycleCurve, sp: SpecialPoint) -> dict[str, Any]:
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


def point_records(branches: Iterable[Branch], periodic: Iterable[PeriodicBranch] = (),
                  curves: Iterable[CycleCurve] = ()) -> list[dict]:
    """All special points, equilibrium branches first, then periodic families, then cycle curves, in file
    order."""
    out = []
    for b in list(branches) + list(periodic) + list(curves):
        for sp in b.special_points:
            out.append(point_record(b, sp))
    return out


def points_json(branches: Iterable[Branch], periodic: Iterable[PeriodicBranch] = (),
                curves: Iterable[CycleCurve] = ()) -> str:
    """One JSON array, one special point per line."""
    recs = point_records(branches, periodic, curves)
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


def _end_record(branch: Branch, i: int) -> dict[str, Any]:
    """An end point (EP) of an equilibrium branch as a table row (display units; no LAB)."""
    state = np.asarray(branch.states[i], float).ravel()
    scale = getattr(branch, "scale", 1.0)
    return {"type": "EP", "branch": branch.id, "label": branch.label, "index": int(i) % branch.n_points,
            "status": "end",
            "parameter": {branch.parameter_name: _num(units.to_display(branch.parameter_name,
                                                                        float(branch.parameter[i]) * scale))},
            "state": {n: _num(units.to_display(n, state[k])) for k, n in enumerate(branch.state_names)
                      if k < state.size}}


def _curve_end_record(curve: CycleCurve, i: int) -> dict[str, Any]:
    """An end point (EP) of a curve of cycle bifurcations as a table row (display units; no LAB)."""
    i = int(i) % curve.n_points
    a, b = curve.parameter_names
    prof = np.asarray(curve.profiles[i], float)
    state = prof[np.isfinite(prof[:, 0])][0] if prof.size else np.full(len(curve.state_names), np.nan)
    rec = {"type": "EP", "branch": curve.id, "label": curve.label, "index": i, "status": "end",
           "parameter": {a: _num(units.to_display(a, float(curve.pa[i]))),
                         b: _num(units.to_display(b, float(curve.pb[i])))},
           "state": {n: _num(units.to_display(n, state[k])) for k, n in enumerate(curve.state_names)},
           "period": _num(float(curve.period[i]))}
    if np.isfinite(curve.theta[i]):
        rec["ns_angle"] = _num(float(curve.theta[i]))
    return rec


L1_NOTE = ("l1: first Lyapunov coefficient (< 0: supercritical), internal units (rad, rad/s, m/s, s), "
           "eigenvectors normalised |q| = 1, p^H q = 1 as in MatCont; only its sign is invariant")


def points_table(branches: Iterable[Branch], periodic: Iterable[PeriodicBranch] = (),
                 states: Iterable[str] | None = None, *, labels: dict | None = None, ends: bool = False,
                 legend: bool = False, curves: Iterable[CycleCurve] = ()) -> str:
    """Fixed-width table: BR PT TY LAB, the free parameter, the chosen states (display units), extras.

    PT is the branch point index, LAB a running label over the file (as AUTO-07p numbers its labels):
    `labels` maps (branch id, point index, type) to the LAB when the rows shown are a selection of the
    file's points (default: the rows numbered 1, 2, ...). `ends=True` adds the two end points (EP, no LAB)
    of every equilibrium branch and every curve of cycle bifurcations around its special points.
    `legend=True`: a line stating the units and normalisation of l1 follows when a row has one
    (`L1_NOTE`). `curves`: two-parameter curves of cycle bifurcations, whose points follow those of the
    periodic families.
    """
    branches, periodic = list(branches), list(periodic)
    rows: list[tuple[dict, str]] = []
    lab = 0
    for b in branches + periodic + list(curves):
        mine = [point_record(b, sp) for sp in b.special_points]
        end = _curve_end_record if isinstance(b, CycleCurve) else _end_record if isinstance(b, Branch) else None
        with_ends = ends and end is not None and b.n_points > 0
        if with_ends:
            rows.append((end(b, 0), "-"))
        for r in mine:
            lab += 1
            key = (r["branch"], r["index"], r["type"])
            rows.append((r, str(labels.get(key, "?")) if labels is not None else str(lab)))
        if with_ends and b.n_points > 1:
            rows.append((end(b, b.n_points - 1), "-"))
    if not rows:
        return "no special points"
    recs = [r for r, _ in rows]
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
    has_l1 = False
    for r, lab_s in rows:
        br = r["label"] or r["branch"]
        row = [f"{br:>6}", f"{r['index']:>5}", f"{r['type']:>4}", f"{lab_s:>4}", f"{r['status']:>10}"]
        for n in pnames:
            row.append(f"{_fmt(r['parameter'].get(n)):>{widths[n]}}")
        for n in snames:
            row.append(f"{_fmt(r['state'].get(n)):>{widths[n]}}")
        notes = []
        if "frequency" in r:
            notes.append(f"omega={_fmt(r['frequency'])} rad/s")
        if "lyapunov" in r:
            notes.append(f"l1={_fmt(r['lyapunov'])}")
            has_l1 = True
        if "period" in r:
            notes.append(f"T={_fmt(r['period'])} s")
        if "ns_angle" in r:
            notes.append(f"theta={_fmt(r['ns_angle'])} rad")
        row.append("  " + " ".join(notes))
        lines.append("".join(row).rstrip())
    if has_l1 and legend:
        lines.append(L1_NOTE)
    return "\n".join(lines)


def label_map(branches: Iterable[Branch], periodic: Iterable[PeriodicBranch] = (),
              curves: Iterable[CycleCurve] = ()) -> dict:
    """(branch id, point index, type) -> LAB for every special point of a result (file order)."""
    out, lab = {}, 0
    for b in list(branches) + list(periodic) + list(curves):
        for sp in b.special_points:
            lab += 1
            out.setdefault((b.id, int(sp.index), getattr(sp.type, "value", str(sp.type))), lab)
    return out
