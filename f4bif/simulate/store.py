"""Time histories in result files: a `SimulationResult` as an HDF5 group (display units) and back.

Plain data only: `simulation_group` builds the group as nested dicts for the result-file writer
(`f4bif.io.hdf5.write_results(extra_groups=...)`); `read_simulation` turns the groups the reader
returns (`f4bif.io.hdf5.read_results(...)`, or any object with `extra` and `path`) back into a result.
"""

from __future__ import annotations

import json

import numpy as np

from f4bif import units
from f4bif.errors import DataError
from f4bif.simulate.derived import DERIVED_UNITS
from f4bif.simulate.integrate import SimEvent, SimulationResult

_DERIVED_DISPLAY = {"gamma": "alpha"}   # derived angles convert like an angle


def _disp(name: str, v: np.ndarray):
    key = _DERIVED_DISPLAY.get(name, name)
    unit = units.display_unit(key) or DERIVED_UNITS.get(name, ("",))[0]
    return np.asarray(units.to_display(key, np.asarray(v, float)), float), unit


def simulation_group(res: SimulationResult) -> dict:
    """The content of one `extra_groups` entry of `write_results`: t, states/, controls/, derived/."""
    g: dict = {"t": (res.t, "s")}
    g["states"] = {k: _disp(k, res.x[:, i]) for i, k in enumerate(res.state_names)}
    g["states"]["@attrs"] = {"order": list(res.state_names)}
    g["controls"] = {k: _disp(k, res.u[:, i]) for i, k in enumerate(res.control_names)}
    g["controls"]["@attrs"] = {"order": list(res.control_names)}
    if res.derived:
        g["derived"] = {k: _disp(k, v) for k, v in res.derived.items()}
        g["derived"]["@attrs"] = {"order": list(res.derived),
                                  "meaning": {k: DERIVED_UNITS[k][1] for k in res.derived if k in DERIVED_UNITS}}
    if res.engaged is not None and res.engaged.size:
        g["feedback_engaged"] = (res.engaged.astype(np.int8), "1 = engaged")
    if res.actuators is not None and res.actuators.size:
        g["actuators"] = {k: _disp(k.removeprefix("actuator_"), res.actuators[:, i])
                          for i, k in enumerate(res.actuator_names)}
    g["@attrs"] = {
        "success": bool(res.success), "status": int(res.status), "message": res.message,
        "nfev": int(res.nfev), "options": dict(res.options),
        "events": [dict(t=e.t, kind=e.kind, name=e.name,
                        value=float(units.to_display(e.name, e.value)) if e.name in units.UNITS else e.value,
                        message=e.message) for e in res.events],
    }
    return g


def _attr_json(a, key, default):
    v = a.get(key, default)
    if isinstance(v, str) and v[:1] in "[{":
        return json.loads(v)
    return v


def read_simulation(res, group: str = "simulation") -> SimulationResult:
    """A `SimulationResult` (internal units) from the group `group` of a read result file (`res.extra`);
    a `DataError` naming the file (`res.path`) when there is no such group."""
    if group not in res.extra:
        raise DataError(f"no time history {group!r} in the result file (groups: {', '.join(res.extra) or 'none'})",
                        file=res.path)
    g = res.extra[group]
    a = g.get("@attrs", {})
    sn = [str(s) for s in _attr_json(g["states"].get("@attrs", {}), "order", [])]
    cn = [str(s) for s in _attr_json(g["controls"].get("@attrs", {}), "order", [])]
    x = np.column_stack([units.from_display(k, np.asarray(g["states"][k], float)) for k in sn])
    u = np.column_stack([units.from_display(k, np.asarray(g["controls"][k], float)) for k in cn])
    derived = {}
    if "derived" in g:
        for k in _attr_json(g["derived"].get("@attrs", {}), "order", []):
            derived[k] = np.asarray(units.from_display(_DERIVED_DISPLAY.get(k, k), np.asarray(g["derived"][k], float)))
    eng = np.asarray(g["feedback_engaged"], bool) if "feedback_engaged" in g else None
    events = [SimEvent(e["t"], e["kind"], e["name"],
                       float(units.from_display(e["name"], e["value"])) if e["name"] in units.UNITS else e["value"],
                       e["message"]) for e in _attr_json(a, "events", [])]
    return SimulationResult(t=np.asarray(g["t"], float), x=x, u=u, state_names=tuple(sn), control_names=tuple(cn),
                            derived=derived, engaged=eng, events=events, success=bool(a.get("success", True)),
                            status=int(a.get("status", 0)), message=str(a.get("message", "")),
                            nfev=int(a.get("nfev", 0)), options=_attr_json(a, "options", {}))
