"""`f4bif export-auto`: the case's aircraft, free parameter, controls and start as an AUTO-07p model."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from f4bif.auto07p.export import AutoExport, export_model, write_export
from f4bif.facts import CONTROL_NAMES
from f4bif.io.case import Case
from f4bif.model import TrimError
from f4bif.model.trim import newton
from f4bif.runs import build


def _equilibrium(system, x0, par0, case: Case):
    """The equilibrium of `system` near x0 at par0 (the scheduled system too), or a TrimError."""
    try:
        return newton(lambda z: np.stack([system.rhs(zz, par0) for zz in np.atleast_2d(z)]), x0,
                      names=system.state_names, what="export-auto start point")
    except TrimError as err:
        raise TrimError(f"{case.path}: {err}") from None


def model_name(case: Case, name: str | None = None) -> str:
    """An AUTO-07p model name (a plain identifier) for the case."""
    nm = name or "".join(ch if ch.isalnum() else "_" for ch in case.name)
    return nm if nm and nm[0].isalpha() else "f4_" + nm


def run_export_auto(case: Case, out_dir: str | Path, name: str | None = None) -> AutoExport:
    """Export the model, free parameter, controls and start of a case (as `f4bif continue` sees it)."""
    case.require("free_parameter", "export-auto")
    case.require("start", "export-auto")
    ac = build.build_aircraft(case)
    schedules = build.build_schedules(case)
    fp = case.free
    system = build.build_system(case, ac)
    x0, par0 = build.start_point(case, ac, system)
    u = par0.copy()
    u[system.par_index(fp.name)] *= fp.scale
    if float(np.max(np.abs(system.rhs(x0, par0)))) > 1e-8:     # a guess: AUTO needs an equilibrium
        x0 = _equilibrium(system, x0, par0, case)
    o = case.continuation.options
    controls = {n: float(u[k]) for k, n in enumerate(CONTROL_NAMES)}
    exp = export_model(ac, free=fp.name, controls=controls, scale=fp.scale, x0=x0, p_range=(fp.min, fp.max),
                       name=model_name(case, name), ds=abs(o.ds), ds_min=o.ds_min, ds_max=o.ds_max,
                       max_steps=o.max_steps, note=f"Case: {case.path}", schedules=schedules)
    write_export(exp, out_dir)
    return exp
