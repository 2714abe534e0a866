"""The `periodic` run as a library call: case -> equilibrium branch -> Hopf point -> cycle family -> HDF5 + plots."""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from f4bif.results import Branch, PeriodicBranch, PointType
from f4bif.io.case import Case
from f4bif.errors import CaseError

log = logging.getLogger(__name__)


@dataclass
class PeriodicRunResult:
    """Equilibrium branch(es) and the periodic branch of a run (internal units) and where they went."""

    branches: list[Branch]
    periodic: list[PeriodicBranch]
    h5_path: str | None
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)


def hopf_points(branch: Branch) -> list:
    """HB special points of a branch in the order they lie along it (by index)."""
    return sorted((sp for sp in branch.special_points if sp.type == PointType.HB), key=lambda sp: sp.index)


def equilibrium_branch(case: Case, system) -> Branch:
    """The branch the Hopf point is taken from: read from `periodic.equilibria`, or continued now."""
    sec = case.sections["periodic"]
    if sec["equilibria"]:
        from f4bif.io.hdf5 import read_results
        res = read_results(sec["equilibria"])
        if not res.branches:
            raise CaseError("the result file holds no equilibrium branch", file=case.path, key="periodic.equilibria")
        b = res.branch(sec["branch"]) if sec["branch"] is not None else res.branches[0]
        if b.parameter_name != case.free.name:
            raise CaseError(f"branch {b.id} is continued in {b.parameter_name}, not {case.free.name}",
                            file=case.path, key="periodic.equilibria")
        if tuple(b.state_names) != tuple(system.state_names):
            raise CaseError(f"branch {b.id} has states {', '.join(b.state_names)}; the model has "
                            f"{', '.join(system.state_names)}", file=case.path, key="periodic.equilibria")
        return b
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.pipeline import _directions, build_aircraft, start_point
    ac = build_aircraft(case)
    x0, par0 = start_point(case, ac, system)
    b = continue_equilibrium(system, x0, par0, case.free.name, case.continuation_options(),
                             directions=_directions(case), branch_id="0")
    b.label = case.continuation["labels"].get(b.id, b.label)
    b.options.setdefault("scale", case.free.scale)
    return b


def run_periodic(case: Case, *, output: str | None = None, plots: bool = True,
                 progress: Callable[[str], None] | None = None) -> PeriodicRunResult:
    """Run `f4bif periodic` for a validated case; writes the HDF5 result and the plots."""
    from f4bif.periodic import PeriodicOptions, continue_periodic
    from f4bif.pipeline import build_aircraft, build_system
    say = progress or (lambda msg: None)
    case.require("periodic", "periodic")
    case.require("free_parameter", "periodic")
    sec = case.sections["periodic"]
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    say("model")
    system = build_system(case, build_aircraft(case))
    say("equilibria")
    eq = equilibrium_branch(case, system)
    timings["equilibria_s"] = time.perf_counter() - t0
    hbs = hopf_points(eq)
    if sec["hopf"] >= len(hbs):
        raise CaseError(f"the equilibrium branch {eq.id} has {len(hbs)} Hopf point(s)", file=case.path,
                        key="periodic.hopf", value=sec["hopf"])
    hb = hbs[sec["hopf"]]
    par = np.array(system.meta.get("par0", [case.controls[n] for n in system.par_names]), dtype=float)
    try:
        opts = PeriodicOptions(**sec["options"])
    except ValueError as err:
        raise CaseError(str(err), file=case.path, key="periodic") from None
    say("periodic orbits")
    t1 = time.perf_counter()
    pb = continue_periodic(system, hb, case.free.name, opts, par=par, branch_id="P0",
                           source=f"{eq.id}:HB{sec['hopf']}")
    pb.options["scale"] = case.free.scale
    pb.label = case.continuation["labels"].get(pb.id, pb.label)     # e.g. labels: {"P0": WR}
    families = [pb]
    if sec.get("pd_branches"):
        families += pd_families(system, pb, case, opts, par)
    timings["periodic_s"] = time.perf_counter() - t1
    runtime = time.perf_counter() - t0
    log.info("%d orbits in %.2f s (%s)", pb.n_points, timings["periodic_s"], pb.stop_reason)
    say("writing results")
    from f4bif.io.hdf5 import write_results
    h5 = output or case.output_h5
    write_results(h5, branches=[eq], periodic=families, case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "periodic", "runtime_s": runtime, "timings": timings})
    paths = []
    if plots:
        say("plots")
        paths = save_plots(h5, [eq], families, sec)
    return PeriodicRunResult([eq], families, h5, paths, time.perf_counter() - t0, timings)


def pd_families(system, pb: PeriodicBranch, case: Case, opts, par) -> list[PeriodicBranch]:
    """The period-doubled family at every located PD point of `pb` (ids P1, P2, ...)."""
    from f4bif.results import PointStatus
    from f4bif.periodic import continue_periodic, pd_start
    out = []
    for sp in pb.special_points:
        if sp.type != PointType.PD or sp.status != PointStatus.LOCATED:
            continue
        bid = f"P{len(out) + 1}"
        fam = continue_periodic(system, pd_start(system, sp, case.free.name, opts.ntst, opts.ncol),
                                case.free.name, opts, par=par, branch_id=bid, source=f"{pb.id}:PD{sp.index}")
        fam.options["scale"] = case.free.scale
        fam.label = case.continuation["labels"].get(bid, fam.label)
        out.append(fam)
    return out


def save_plots(h5: str, branches: list[Branch], families: list[PeriodicBranch], sec: dict) -> list[str]:
    """The amplitude diagram (states of `amplitude_plots`, every family) and the phase portraits of the
    section (of the first family)."""
    from f4bif.plot.periodic import amplitude_figure, portrait_figure, save
    stem = os.path.splitext(h5)[0]
    out = []
    pb = families[0]
    ys = [y for y in sec["amplitude_plots"] if y in pb.state_names]
    if ys:
        out.append(save(amplitude_figure(branches, families, ys), f"{stem}_amplitude.png"))
    for p in sec["portraits"]:
        path = p.get("file") or f"{stem}_{p['y']}_vs_{p['x']}.png"
        if p.get("file") and not os.path.isabs(path):
            path = os.path.join(os.path.dirname(h5), path)
        out.append(save(portrait_figure(pb, p["x"], p["y"], p.get("orbits")), path))
    return out
