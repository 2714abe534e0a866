"""`f4bif periodic`: case -> equilibrium branch -> Hopf point -> cycle families -> HDF5 + plots."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.errors import CaseError, stop_words
from f4bif.io.case import Case
from f4bif.io.hdf5 import read_results, write_results
from f4bif.periodic import continue_periodic, pd_start
from f4bif.plot.periodic import amplitude_figure, portrait_figure, save
from f4bif.results import Branch, PeriodicBranch, PointStatus, PointType
from f4bif.runs import build
from f4bif.runs.common import (Progress, ShortRepr, incomplete_meta, numerical_stop, plot_file, say_nothing,
                               step_progress)

log = logging.getLogger(__name__)


@dataclass(repr=False)
class PeriodicResult(ShortRepr):
    """Equilibrium branch(es) and the periodic families of a run (internal units) and where they went."""

    branches: list[Branch]
    periodic: list[PeriodicBranch]
    h5_path: str | None
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)

    def _summary(self) -> str:
        fams = ", ".join(f"{p.id}: {p.n_points} orbits" for p in self.periodic)
        return f"{fams or 'no family'}, h5={self.h5_path!r}, {self.runtime_s:.2f} s"


def hopf_points(branch: Branch) -> list:
    """HB special points of a branch in the order they lie along it (by index)."""
    return sorted((sp for sp in branch.special_points if sp.type == PointType.HB), key=lambda sp: sp.index)


def _stored_branch(case: Case, system) -> Branch:
    sec = case.periodic
    res = read_results(sec.equilibria)
    if not res.branches:
        raise CaseError("the result file holds no equilibrium branch", file=case.path, key="periodic.equilibria")
    b = res.branch(sec.branch) if sec.branch is not None else res.branches[0]
    if b.parameter_name != case.free.name:
        raise CaseError(f"branch {b.id} is continued in {b.parameter_name}, not {case.free.name}",
                        file=case.path, key="periodic.equilibria")
    if tuple(b.state_names) != tuple(system.state_names):
        raise CaseError(f"branch {b.id} has states {', '.join(b.state_names)}; the model has "
                        f"{', '.join(system.state_names)}", file=case.path, key="periodic.equilibria")
    return b


def equilibrium_branch(case: Case, ac, system, progress=None) -> Branch:
    """The branch the Hopf point is taken from: read from `periodic.equilibria`, or continued now."""
    if case.periodic.equilibria:
        return _stored_branch(case, system)
    x0, par0 = build.start_point(case, ac, system)
    b = continue_equilibrium(system, x0, par0, case.free.name, case.continuation.options,
                             directions=build.directions(case), branch_id="0",
                             progress=step_progress(progress, "equilibria"))
    build.label_branch(b, case)
    return b


def labelled_hopf(case: Case, eq: Branch, hbs: list):
    """(HB point, its position among the branch's HB points) for `periodic.label`: the LAB as `f4bif
    points` numbers the points of `periodic.equilibria`, or of the branch continued now (the first branch
    of this run's result)."""
    sec = case.periodic
    if sec.equilibria:
        b, sp = build.point_by_label(sec.equilibria, sec.label, key="periodic.label", case_file=case.path)
        if b.id != eq.id:
            raise CaseError(f"LAB {sec.label} lies on branch {b.id}, not on {eq.id} (periodic.branch)",
                            file=case.path, key="periodic.label", value=sec.label)
    else:
        if not 1 <= sec.label <= len(eq.special_points):
            raise CaseError(f"the equilibrium branch {eq.id} has special points with LAB 1..{len(eq.special_points)}",
                            file=case.path, key="periodic.label", value=sec.label)
        sp = eq.special_points[sec.label - 1]
    if sp.type != PointType.HB:
        raise CaseError(f"LAB {sec.label} is a {sp.type.value} point, not a Hopf point (HB)", file=case.path,
                        key="periodic.label", value=sec.label)
    k = next(i for i, h in enumerate(hbs) if h.index == sp.index)
    return hbs[k], k


def run_periodic(case: Case, *, output: str | None = None, plots: bool = True,
                 progress: Progress | None = None) -> PeriodicResult:
    """Run `f4bif periodic` for a validated case; writes the HDF5 result and the plots."""
    say = progress or say_nothing
    case.require("periodic", "periodic")
    case.require("free_parameter", "periodic")
    sec = case.periodic
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    say("model")
    ac = build.build_aircraft(case)
    system = build.build_system(case, ac)
    say("equilibria")
    eq = equilibrium_branch(case, ac, system, progress)
    timings["equilibria_s"] = time.perf_counter() - t0
    hbs = hopf_points(eq)
    if sec.label is not None:
        hb, k = labelled_hopf(case, eq, hbs)
    else:
        if sec.hopf >= len(hbs):
            raise CaseError(f"the equilibrium branch {eq.id} has {len(hbs)} Hopf point(s)", file=case.path,
                            key="periodic.hopf", value=sec.hopf)
        hb, k = hbs[sec.hopf], sec.hopf
    par = np.array(system.meta.get("par0", [case.controls[n] for n in system.par_names]), dtype=float)
    h5 = output or case.output_h5
    meta = {"case_name": case.name, "command": "periodic", **build.table_meta(ac)}

    def write(families: list[PeriodicBranch], extra: dict) -> None:
        write_results(h5, branches=[eq], periodic=families, case_text=case.text, settings=case.settings,
                      meta={**meta, "runtime_s": time.perf_counter() - t0, "timings": timings, **extra})

    say("periodic orbits")
    t1 = time.perf_counter()
    families: list[PeriodicBranch] = []

    def finished(fam: PeriodicBranch) -> None:
        """A family done: kept, and written as a checkpoint when more families follow."""
        families.append(fam)
        if sec.pd_branches and _located_pds(fam):
            write(families, incomplete_meta(f"checkpoint: {_families(len(families))} done, "
                                            f"period-doubled families to follow"))

    try:
        pb = continue_periodic(system, hb, case.free.name, sec.options, par=par, branch_id="P0",
                               source=f"{eq.id}:HB{k}",
                               progress=step_progress(progress, "periodic orbits", "orbit"))
        _tag(pb, case)                                   # e.g. labels: {"P0": WR}
        finished(pb)
        if sec.pd_branches:
            pd_families(system, pb, case, par, progress, on_family=finished)
    except KeyboardInterrupt as err:
        kept = list(families)
        now = getattr(err, "partial", None)
        if isinstance(now, PeriodicBranch):
            _tag(now, case)
            kept.append(now)
        reason = (f"{stop_words(err)} after {_families(len(families))}"
                  + (f" and {now.n_points} orbits of family {now.id}" if isinstance(now, PeriodicBranch) else ""))
        write(kept, incomplete_meta(reason))
        err.kept = f"the equilibrium branch and {_families(len(kept))} written to {h5}, marked incomplete ({reason})"
        raise
    pb = families[0]
    timings["periodic_s"] = time.perf_counter() - t1
    log.info("%d orbits in %.2f s (%s)", pb.n_points, timings["periodic_s"], pb.stop_reason)
    say("writing results")
    write(families, _numerical_meta(families))
    paths = []
    if plots:
        say("plots")
        paths = save_plots(h5, [eq], families, sec)
    return PeriodicResult([eq], families, h5, paths, time.perf_counter() - t0, timings)


def _tag(fam: PeriodicBranch, case: Case) -> None:
    fam.options["scale"] = case.free.scale
    fam.label = case.continuation.labels.get(fam.id, fam.label)


def _families(n: int) -> str:
    return f"{n} periodic famil{'y' if n == 1 else 'ies'}"


def _located_pds(pb: PeriodicBranch) -> list:
    return [sp for sp in pb.special_points if sp.type == PointType.PD and sp.status == PointStatus.LOCATED]


def _numerical_meta(families: list[PeriodicBranch]) -> dict:
    """Incomplete (the reason) where a family ended on a numerical failure, else nothing to add."""
    for f in families:
        if numerical_stop(f.stop_reason):
            return incomplete_meta(f"numerical stop on family {f.label or f.id}: {f.stop_reason}")
    return {}


def pd_families(system, pb: PeriodicBranch, case: Case, par, progress=None,
                on_family=None) -> list[PeriodicBranch]:
    """The period-doubled family at every located PD point of `pb` (ids P1, P2, ...); `on_family(fam)`,
    if given, is called with each as soon as it is done."""
    opts = case.periodic.options
    out = []
    for sp in _located_pds(pb):
        bid = f"P{len(out) + 1}"
        fam = continue_periodic(system, pd_start(system, sp, case.free.name, opts.ntst, opts.ncol),
                                case.free.name, opts, par=par, branch_id=bid, source=f"{pb.id}:PD{sp.index}",
                                progress=step_progress(progress, f"period-doubled orbits {bid}", "orbit"))
        _tag(fam, case)
        out.append(fam)
        if on_family is not None:
            on_family(fam)
    return out


def save_plots(h5: str, branches: list[Branch], families: list[PeriodicBranch], sec) -> list[str]:
    """The amplitude diagram (states of `amplitude_plots`, every family) and the phase portraits of the
    section (of the first family)."""
    out = []
    pb = families[0]
    ys = [y for y in sec.amplitude_plots if y in pb.state_names]
    if ys:
        out.append(save(amplitude_figure(branches, families, ys), plot_file(h5, {}, "amplitude")))
    for p in sec.portraits:
        out.append(save(portrait_figure(pb, p["x"], p["y"], p.get("orbits")), plot_file(h5, p, f"{p['y']}_vs_{p['x']}")))
    return out
