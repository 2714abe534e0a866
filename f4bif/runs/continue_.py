"""`f4bif continue`: case -> aircraft -> system -> start point -> branches (and discovery) -> HDF5 + plots."""

from __future__ import annotations

import copy
import logging
import re
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from f4bif import units
from f4bif.continuation.discovery import discover_branches
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.switching import SwitchError, switch_branch
from f4bif.errors import stop_words
from f4bif.io.case import Case
from f4bif.io.hdf5 import write_results
from f4bif.plot.diagrams import save_diagram
from f4bif.results import Branch, PointType
from f4bif.runs import build
from f4bif.runs.common import (Progress, ShortRepr, incomplete_meta, numerical_stop, plot_file, say_nothing,
                               step_progress)

log = logging.getLogger(__name__)

# Branch discovery rewrites the result file (marked incomplete) with the branches found so far at most
# this often (seconds), at a seed once a branch was found since the last checkpoint.
CHECKPOINT_EVERY_S = 5.0


@dataclass(repr=False)
class ContinueResult(ShortRepr):
    """What a continuation run produced (branches in internal units) and where it was written."""

    branches: list[Branch]
    h5_path: str | None
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)

    def _summary(self) -> str:
        n = sum(b.n_points for b in self.branches)
        return f"{len(self.branches)} branch(es), {n} points, h5={self.h5_path!r}, {self.runtime_s:.2f} s"


def run_continue(case: Case, *, output: str | None = None, plots: bool = True,
                 progress: Progress | None = None,
                 labeller: Callable[[list[Branch]], object] | None = None) -> ContinueResult:
    """Run `f4bif continue` for a validated case; writes the HDF5 result and the case's plots.

    `labeller(branches)`, if given, names the branches (e.g. `f4bif.calibration.branches.label_branches`)
    after the case's own labels and before anything is written; the result file records which one."""
    say = progress or say_nothing
    case.require("free_parameter", "continue")
    case.require("start", "continue")
    t0 = time.perf_counter()
    timings: dict[str, float] = {}

    say("model")
    ac = build.build_aircraft(case)
    system = build.build_system(case, ac)
    say("start point")
    x0, par0 = build.start_point(case, ac, system)
    timings["setup_s"] = time.perf_counter() - t0
    options = case.continuation.options

    h5 = output or case.output_h5
    meta = {"case_name": case.name, "command": "continue", **build.table_meta(ac)}

    def write(branches: list[Branch], extra: dict) -> None:
        write_results(h5, branches=branches, case_text=case.text, settings=case.settings,
                      meta={**meta, "runtime_s": time.perf_counter() - t0, "timings": timings, **extra})

    say("continuation")
    t1 = time.perf_counter()
    try:
        main = continue_equilibrium(system, x0, par0, case.free.name, options,
                                    directions=build.directions(case), branch_id="0",
                                    progress=step_progress(progress, "continuation"))
    except KeyboardInterrupt as err:
        part = getattr(err, "partial", None)
        if isinstance(part, Branch):
            build.label_branch(part, case)
            reason = f"{stop_words(err)} during the continuation of branch 0 ({part.n_points} points)"
            write([part], incomplete_meta(reason))
            err.kept = f"the {part.n_points} points of branch 0 so far written to {h5}, marked incomplete ({reason})"
        raise
    branches = [main]
    timings["continuation_s"] = time.perf_counter() - t1
    if case.continuation.discover:
        say("branch discovery")
        t2 = time.perf_counter()
        kept = Kept(main, case, lambda bs, why: write(bs, incomplete_meta(f"checkpoint: {why}")))
        try:
            branches = discover(system, main, options, case, step_progress(progress, "branch discovery", "seed"),
                                kept=kept)
        except KeyboardInterrupt as err:
            kept.found = getattr(err, "partial", kept.found)
            so_far = kept.branches()
            reason = f"{stop_words(err)} {kept.where()}"
            write(so_far, incomplete_meta(reason))
            err.kept = (f"{len(so_far)} branch(es) found so far written to {h5}, marked incomplete "
                        f"({reason})")
            raise
        timings["discovery_s"] = time.perf_counter() - t2
    for b in branches:
        build.label_branch(b, case)
    if labeller is not None:
        labeller(branches)
        meta["labels"] = f"{labeller.__module__}.{labeller.__qualname__}"
    runtime = time.perf_counter() - t0
    log.info("%d branch(es), %d points in %.2f s", len(branches), sum(b.n_points for b in branches), runtime)

    say("writing results")
    write(branches, numerical_meta(branches))
    plot_paths = []
    if plots and case.plots:
        say("plots")
        for p in case.plots:
            path = plot_file(h5, p, f"{p['y']}_vs_{p['x']}")
            plot_paths.append(save_diagram(path, branches, x=p["x"], y=[p["y"]], title=p.get("title")))
    return ContinueResult(branches, h5, plot_paths, time.perf_counter() - t0, timings)


_MAX_STEPS = re.compile(r"^([+-]1): max_steps \((\d+)\) reached(?:: .*)?$")


def max_steps_notes(branches: list[Branch], case: Case) -> list[str]:
    """One plain line for each end of a branch that stopped on max_steps short of its parameter bound:
    where it stopped and the bound it did not reach (display units), and what to raise."""
    name, scale = case.free.name, case.free.scale
    unit = units.display_unit(name)

    def shown(p: float) -> str:
        return f"{float(units.to_display(name, scale * p)):.4g} {unit}".rstrip()

    notes = []
    for b in branches:
        for piece in b.stop_reason.split("; "):
            m = _MAX_STEPS.match(piece.strip())
            if not m or b.n_points < 2:
                continue
            end, before = (b.parameter[0], b.parameter[1]) if m.group(1) == "-1" else (b.parameter[-1], b.parameter[-2])
            p_end = float(end)
            bound = case.free.max if end >= before else case.free.min      # the bound it was heading for
            notes.append(f"branch {b.label or b.id} stopped after {m.group(2)} steps (max_steps) at "
                         f"{name} = {shown(p_end)}, short of its bound {shown(bound)}; "
                         f"raise continuation.max_steps or ds_max")
    return notes


# Seed box of branch discovery where the model leaves a state unbounded (display units: deg/s, deg, m/s).
DEFAULT_BOUNDS_DISPLAY = {"p": (-200.0, 200.0), "q": (-100.0, 100.0), "r": (-200.0, 200.0),
                          "alpha": (-90.0, 110.0), "beta": (-30.0, 30.0), "V": (20.0, 300.0),
                          "phi": (-180.0, 180.0), "theta": (-90.0, 90.0)}


def discovery_bounds(system: Any, given: dict[str, tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """Finite seed box: the case's bounds, else the model's, else DEFAULT_BOUNDS_DISPLAY; SAS states +-1."""
    n = system.n
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    if system.state_bounds is not None:
        lo, hi = (np.array(b, float) for b in system.state_bounds)
    for i, name in enumerate(system.state_names):
        if name in given:
            lo[i], hi[i] = given[name]
            continue
        d = DEFAULT_BOUNDS_DISPLAY.get(name, (-1.0, 1.0))
        dlo, dhi = (float(units.from_display(name, v)) for v in d)
        lo[i] = max(lo[i], dlo) if np.isfinite(lo[i]) else dlo
        hi[i] = min(hi[i], dhi) if np.isfinite(hi[i]) else dhi
    return lo, hi


def _switched_at_bps(system: Any, main: Branch, options: Any) -> list[Branch]:
    """The branches switched to at the branch points of the main branch (ids s1, s2, ...)."""
    out: list[Branch] = []
    for sp in main.special_points:
        if sp.type == PointType.BP:
            try:
                out.append(switch_branch(system, main, sp, options, branch_id=f"s{len(out) + 1}"))
            except SwitchError as err:
                log.info("no branch switched to at %s (index %d): %s", sp.type.value, sp.index, err)
    return out


def _renumber(branches: list[Branch]) -> list[Branch]:
    """Ids '1', '2', ... in order of discovery; a mirror image keeps its original's number plus 'm'."""
    new_id: dict[str, str] = {}
    for b in branches:
        old = b.id
        if old.endswith("m") and old[:-1] in new_id:
            b.id = new_id[old[:-1]] + "m"
        else:
            b.id = str(len(new_id) + 1)
            new_id[old] = b.id
        b.options["discovery_id"] = old
    return branches


def numerical_meta(branches: list[Branch]) -> dict:
    """The result attributes of a run whose branches are all done: complete, or (a branch stopped on a
    numerical failure) incomplete with that stop as the reason."""
    for b in branches:
        if numerical_stop(b.stop_reason):
            return incomplete_meta(f"numerical stop on branch {b.label or b.id}: {b.stop_reason}")
    return {}


class Kept:
    """What a branch discovery has found so far, for checkpoints and for the file an interrupt leaves:
    `seeds(done, total)` and `found(branches)` are its engine's callbacks; `write(branches, why)` is
    called (at most every CHECKPOINT_EVERY_S seconds, and only when a branch was found since the last
    time) with the branches as the final file would number and label them."""

    def __init__(self, main: Branch, case: Case, write: Callable[[list[Branch], str], None]):
        self.main, self.case, self.write = main, case, write
        self.known: list[Branch] = []          # switched at the main branch's BPs
        self.found: list[Branch] = []          # found by discover_branches so far
        self.done = self.total = 0
        self.t_last = time.monotonic()
        self.n_written = -1

    def where(self) -> str:
        return f"after {self.done} of {self.total} seeds of branch discovery" if self.total else \
            "before the seeds of branch discovery"

    def branches(self) -> list[Branch]:
        """Copies of the branches so far, renumbered and labelled (the originals are left as they are)."""
        out = []
        for b in [self.main] + self.known + self.found:
            c = copy.copy(b)
            c.options = dict(b.options)
            out.append(c)
        out = [out[0]] + _renumber(out[1:])
        for b in out:
            build.label_branch(b, self.case)
        return out

    def seeds(self, done: float, total: float) -> None:
        self.done, self.total = int(done), int(total)
        n = len(self.known) + len(self.found)
        if n != self.n_written and time.monotonic() - self.t_last >= CHECKPOINT_EVERY_S:
            self.write(self.branches(), self.where())
            self.n_written, self.t_last = n, time.monotonic()

    def on_branch(self, found: list[Branch]) -> None:
        self.found = found


def discover(system: Any, main: Branch, options: Any, case: Case, progress=None,
             kept: Kept | None = None) -> list[Branch]:
    """The main branch ('0'), the branches switched to at its BPs, then all that `discover_branches` finds
    (`progress(done, total)`: its seeds). `kept`, if given, follows the discovery (checkpoints; what an
    interrupt leaves)."""
    d = case.continuation.discovery
    known = [main] + (_switched_at_bps(system, main, options) if d.switch else [])
    tell, on_branch = progress, None
    if kept is not None:
        kept.known = known[1:]

        def tell(done: float, total: float) -> None:
            kept.seeds(done, total)
            if progress is not None:
                progress(done, total)
        on_branch = kept.on_branch
    par0 = np.array(system.meta["par0"], float)
    stats: dict = {}
    found = discover_branches(system, case.free.name, (case.free.min, case.free.max), options,
                              n_seeds=d.n_seeds, n_par=d.n_par, par0=par0,
                              bounds=discovery_bounds(system, d.bounds), known=known, seed=d.seed,
                              mirrors=d.mirrors, switch=d.switch, max_branches=d.max_branches,
                              dedup_tol=d.dedup_tol, id_prefix="d", stats=stats, progress=tell,
                              on_branch=on_branch)
    log.info("discovery: %s", stats)
    main.options["discovery_stats"] = stats
    return [main] + _renumber(known[1:] + list(found))
