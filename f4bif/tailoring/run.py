"""`run_tailor(case)`: the tailoring run behind `f4bif tailor` (trim, swap continuation, schedule files, travel check)."""

from __future__ import annotations

import logging
import os
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from f4bif import units
from f4bif.results import Branch
from f4bif.errors import CaseError
from f4bif.io.schedule_files import read_schedule, write_schedule

from .schedule import Schedule, ScheduleTravelError
from .swap import compute_schedule

log = logging.getLogger("f4bif.tailor")


@dataclass
class TailorResult:
    schedule: Schedule
    branch: Branch
    h5_path: str
    csv_path: str
    plot_paths: list[str]
    start_state: np.ndarray
    travel_exceeded: list[float]            # state values (internal) where |control| > travel
    runtime_s: float
    messages: list[str] = field(default_factory=list)

    def value_at(self, xi: float) -> float:
        """Scheduled control at state value xi (internal units)."""
        return float(np.real(self.schedule.value(xi)))


def _options(case):
    from f4bif.continuation.options import ContinuationOptions
    from f4bif.results import PointType
    c = case.continuation
    return ContinuationOptions(ds=c["ds"], ds_min=c["ds_min"], ds_max=c["ds_max"], max_steps=c["max_steps"],
                               newton_tol=c["newton_tol"], newton_max_iter=c["newton_max_iter"],
                               locate_tol=c["locate_tol"],
                               detect=frozenset(PointType(d) for d in c["detect"]),
                               eigenvectors=False, sensitivities=False)


def _prescribed(case, tl, system) -> dict:
    """{control: fun(x)} from `tailor.prescribed`: each control follows its schedule file (the original
    value below the schedule's start)."""
    out = {}
    for j, pr in enumerate(tl.get("prescribed", [])):
        try:
            s = read_schedule(pr["table"], kind=pr.get("interpolation")).bind(system.state_names, system.par_names)
        except (ValueError, OSError) as err:
            raise CaseError(str(err), file=case.path, key=f"tailor.prescribed[{j}].table") from None
        if s.control != pr["control"]:
            raise CaseError(f"the file schedules {s.control}, not {pr['control']}", file=case.path,
                            key=f"tailor.prescribed[{j}].table")
        k = system.par_index(s.control)
        base = float(np.asarray(system.meta["par0"])[k])
        out[s.control] = (lambda sch, b: (lambda x: sch.control_at(x, b)))(s, base)
    return out


def run_tailor(case, *, output: str | None = None, schedule_csv: str | None = None, plots: bool = True,
               progress=None) -> TailorResult:
    """Schedule case.tailor.control as a function of case.tailor.state with the other controls fixed."""
    from f4bif.model import Aircraft
    say = progress or (lambda msg: None)
    case.require("tailor", "tailor")
    tl = case.sections["tailor"]
    st, ctl = tl["state"], tl["control"]
    t0 = time.perf_counter()
    say("model")
    ac = Aircraft.from_config(**case.model)
    if st not in ac.state_names:
        raise CaseError(f"is not a state of the order-{ac.order} model ({', '.join(ac.state_names)})",
                        file=case.path, key="tailor.state", value=st)
    free = case.free.name if case.free is not None and case.free.name != ctl else "delta_stab"
    system = ac.as_system(free=free, controls=case.controls)
    u0 = np.array(system.meta["par0"], dtype=float)
    say("start trim")
    guess = ac.default_state(alpha=tl["start_guess"] if st == "alpha" else 5.0 * np.pi / 180, u=u0)
    if case.start is not None and case.start.state:
        for k, v in case.start.state.items():
            if k in ac.state_names:
                guess[ac.state_names.index(k)] = v
    x0 = ac.trim(u0, x_guess=guess)
    i = ac.state_names.index(st)
    xi0 = float(x0[i])
    tol = 0.5 * np.pi / 180 if st in ("alpha", "beta", "phi", "theta") else 1e-3 * (1 + abs(tl["min"]))
    if xi0 < tl["min"] - tol or xi0 >= tl["max"]:
        raise CaseError(f"the trim at the case controls has {st} = {units.to_display(st, xi0):.4g} "
                        f"{units.display_unit(st)}, outside the tailoring range", file=case.path, key="tailor.min",
                        value=units.to_display(st, tl["min"]))
    lo = min(tl["min"], xi0)
    prescribed = _prescribed(case, tl, system)
    say("swap continuation")
    try:
        sched, br = compute_schedule(system, x0, u0, st, ctl, lo, tl["max"], _options(case),
                                     prescribed=prescribed, kind=tl["interpolation"], blend=tl["blend"],
                                     branch_id="schedule", grid=tl.get("grid"), margin=tl["margin"])
    except ValueError as err:
        raise CaseError(str(err), file=case.path, key="tailor") from None
    sched.meta.update({f"{k}_{units.display_unit(k) or 'si'}".replace("/", "_per_"): float(units.to_display(k, u0[j]))
                       for j, k in enumerate(system.par_names) if k != ctl})
    sched.meta["source_case"] = case.name
    msgs = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            bad = sched.check_travel(tl["travel"], action=tl["on_travel"])
        except ScheduleTravelError as err:
            raise CaseError(str(err), file=case.path, key="tailor.travel",
                            value=units.to_display(ctl, tl["travel"])) from None
    for w in caught:
        msgs.append(str(w.message))
        log.warning("%s", w.message)
    runtime = time.perf_counter() - t0
    say("writing results")
    from f4bif.io.hdf5 import write_results
    h5 = output or case.output_h5
    csv = schedule_csv or tl.get("schedule_csv") or os.path.join(os.path.dirname(h5) or ".",
                                                 f"{os.path.splitext(os.path.basename(h5))[0]}_schedule.csv")
    br.label = "schedule"
    write_results(h5, branches=[br], case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "tailor", "runtime_s": runtime})
    write_schedule(sched, h5, group="schedule")
    write_schedule(sched, csv)
    paths = []
    if plots:
        say("plots")
        from f4bif.plot.schedule import save_schedule_plot
        paths.append(save_schedule_plot(os.path.splitext(h5)[0] + ".png", sched, br,
                                        travel=tl["travel"]))
    return TailorResult(sched, br, h5, csv, paths, x0, bad, time.perf_counter() - t0, msgs)
