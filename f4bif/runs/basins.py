"""`f4bif basins`: case -> attractors from result files, samples of initial conditions, chunks of batch
runs (here or on a Dask cluster, checkpointed), labels -> HDF5 + basin map."""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from f4bif import units
from f4bif.basins.attractors import Attractor, cycle_attractor, equilibrium_attractor
from f4bif.basins.classify import (
    BasinSettings,
    ChunkMeasures,
    Labels,
    assign_labels,
    measure_chunk,
)
from f4bif.basins.samples import grid_samples, segment_samples, sobol_samples
from f4bif.basins.scaleout import Cluster, map_chunks
from f4bif.errors import CaseError, DataError
from f4bif.facts import CONTROL_NAMES
from f4bif.io.case import Case
from f4bif.io.checkpoint import Checkpoint
from f4bif.io.hdf5 import read_results, write_results
from f4bif.model import TrimError
from f4bif.plot.basins import save_basin_map
from f4bif.runs import build
from f4bif.runs.common import Progress, ShortRepr, plot_file, say_nothing
from f4bif.simulate.feedback import actuators_from_data, feedback_from_data

WRAPPED = ("phi", "psi")      # angles compared modulo 360 deg


class BasinsInterrupted(KeyboardInterrupt):
    """Ctrl-C during a basin run: the finished chunks stay in `checkpoint` (rerun with --resume)."""

    def __init__(self, checkpoint: str, done: int, total: int):
        super().__init__(f"{done} of {total} chunks kept in {checkpoint}; rerun with --resume")
        self.checkpoint, self.done, self.total = checkpoint, done, total


@dataclass(repr=False)
class BasinsResult(ShortRepr):
    labels: Labels
    measures: ChunkMeasures
    x0: np.ndarray                       # (N, n) initial conditions, internal units
    shape: tuple[int, ...]
    axes: tuple[str, ...]
    attractors: list[Attractor]
    state_names: tuple[str, ...]
    h5_path: str | None
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    chunks_resumed: int = 0
    where: str = ""
    coords: np.ndarray | None = None     # segment samples: (N, 1 or 2) of (s, offset in display units)
    coord_names: tuple[str, ...] = ()    # their axis labels
    segment_ends: np.ndarray | None = None   # segment samples: (2, n) the states at s = 0 and s = 1
    segment_scale: np.ndarray | None = None  # (n,) the distance unit of each state (basins.scale)

    @property
    def fractions(self) -> dict[str, float]:
        return self.labels.fractions()

    @property
    def n(self) -> int:
        return int(self.x0.shape[0])

    def _summary(self) -> str:
        f = ", ".join(f"{k} {v:.0%}" for k, v in self.fractions.items() if v > 0)
        return f"{self.n} trajectories, {f}, h5={self.h5_path!r}, {self.runtime_s:.2f} s"


# ------------------------------------------------------------------ attractors of the case
def _vector_field(ac, schedules, u0: np.ndarray) -> Callable:
    def g(z):
        u = np.broadcast_to(u0, z.shape[:-1] + (u0.size,))
        for s in schedules:
            u = s.apply(z, u)
        return ac.f(z, u)
    return g


def _find(items, name: str, what: str, case: Case, key: str):
    hits = [b for b in items if name in (b.id, b.label)]
    if not hits:
        have = ", ".join(b.id + (f" ({b.label})" if b.label else "") for b in items) or "none"
        raise CaseError(f"the result file holds no {what} {name!r}; have {have}", file=case.path, key=key)
    return hits[0]


def _parameter_value(case: Case, name: str, scale: float, key: str) -> float:
    if name not in CONTROL_NAMES:
        raise CaseError(f"the branch's parameter {name!r} is not a control", file=case.path, key=key)
    return case.controls[name] / scale


def _crossings(par: np.ndarray, v: float) -> list[tuple[int, float]]:
    """(i, w): the branch passes v between point i and i+1 at weight w."""
    out = []
    for i in range(par.size - 1):
        a, b = par[i] - v, par[i + 1] - v
        if a == 0 or a * b < 0:
            out.append((i, 0.0 if a == 0 else a / (a - b)))
    if par.size and par[-1] == v:
        out.append((par.size - 1, 0.0))
    return out


def _equilibria(ref, i: int, res, ac, g, case: Case) -> list[Attractor]:
    key = f"basins.attractors[{i}]"
    b = _find(res.branches, ref.branch, "branch", case, f"{key}.branch")
    if tuple(b.state_names) != tuple(ac.state_names):
        raise CaseError(f"branch {b.id} has states {', '.join(b.state_names)}; this model has "
                        f"{', '.join(ac.state_names)}", file=case.path, key=f"{key}.file")
    label = ref.label or b.label or b.id
    if ref.index is not None:
        if not -b.n_points <= ref.index < b.n_points:
            raise CaseError(f"branch {b.id} has {b.n_points} points", file=case.path, key=f"{key}.index",
                            value=ref.index)
        guesses = [(np.asarray(b.states[ref.index], float), ref.index)]
    else:
        v = _parameter_value(case, b.parameter_name, b.scale, f"{key}.branch")
        cr = _crossings(np.asarray(b.parameter, float), v)
        if not cr:
            raise CaseError(f"branch {b.id} does not reach {b.parameter_name} = "
                            f"{units.to_display(b.parameter_name, v * b.scale):g} (the case's controls)",
                            file=case.path, key=f"{key}.branch")
        j = np.minimum(np.arange(b.n_points) + 1, b.n_points - 1)
        guesses = [((1 - w) * b.states[k] + w * b.states[j[k]], k) for k, w in cr]
        if ref.near:
            names = list(b.state_names)
            d = [max(abs(x[names.index(n)] - val) for n, val in ref.near.items()) for x, _ in guesses]
            guesses = [guesses[int(np.argmin(d))]]
    out = []
    for m, (x, k) in enumerate(guesses):
        lab = label if len(guesses) == 1 else f"{label}#{m + 1}"
        src = {"file": res.path, "branch": b.id, "index": int(k)}
        try:
            out.append(equilibrium_attractor(lab, g, x, names=tuple(ac.state_names), source=src))
        except TrimError as err:
            raise CaseError(f"no equilibrium of branch {b.id} near point {k} at the case's controls ({err})",
                            file=case.path, key=key) from None
    return out


def _cycle(ref, i: int, res, case: Case) -> Attractor:
    key = f"basins.attractors[{i}]"
    pb = _find(res.periodic, ref.branch, "periodic branch", case, f"{key}.periodic")
    if ref.index is not None:
        if not -pb.n_points <= ref.index < pb.n_points:
            raise CaseError(f"periodic branch {pb.id} has {pb.n_points} orbits", file=case.path,
                            key=f"{key}.index", value=ref.index)
        k = ref.index % pb.n_points
    else:
        v = _parameter_value(case, pb.parameter_name, pb.scale, f"{key}.periodic")
        k = int(np.argmin(np.abs(np.asarray(pb.parameter) - v)))
    return cycle_attractor(ref.label or pb.label or pb.id, pb.profiles[k], float(pb.period[k]),
                           stable=bool(pb.stable[k]),
                           source={"file": res.path, "periodic": pb.id, "index": k,
                                   "parameter": float(pb.parameter[k])})


def attractors_of(case: Case, ac, g) -> list[Attractor]:
    """The section's attractors: equilibria refined at the case's controls, orbits of periodic results."""
    files: dict[str, object] = {}
    out: list[Attractor] = []
    for i, ref in enumerate(case.basins.attractors):
        if ref.file not in files:
            files[ref.file] = read_results(ref.file)
        res = files[ref.file]
        out += _equilibria(ref, i, res, ac, g, case) if ref.kind == "equilibrium" else [_cycle(ref, i, res, case)]
    seen = set()
    for a in out:
        if a.label in seen:
            raise CaseError(f"two attractors are labelled {a.label!r}; give each a `label`", file=case.path,
                            key="basins.attractors")
        seen.add(a.label)
    return out


# ------------------------------------------------------------------ samples
def reference_state(case: Case, names, attractors: list[Attractor]) -> np.ndarray:
    sec = case.basins
    if sec.reference_attractor is not None:
        hits = [a for a in attractors if a.label == sec.reference_attractor]
        if not hits:
            raise CaseError(f"no attractor labelled {sec.reference_attractor!r}; have "
                            f"{', '.join(a.label for a in attractors) or 'none'}", file=case.path,
                            key="basins.reference.attractor")
        x = hits[0].state
    elif attractors:
        x = attractors[0].state
    else:
        missing = [n for n in names if n not in sec.reference_state]
        if missing:
            raise CaseError(f"with no attractors, the reference needs every state; missing {', '.join(missing)}",
                            file=case.path, key="basins.reference.state")
        x = np.zeros(len(names))
    return build.set_states(names, sec.reference_state, x, "basins.reference.state", case)


def _segment_ends(case: Case, attractors: list[Attractor]) -> tuple[Attractor, Attractor]:
    """The attractors at s = 0 and s = 1 of a `segment` section."""
    ends = []
    for key, label in zip(("from", "to"), case.basins.segment):
        hits = [a for a in attractors if a.label == label]
        if not hits:
            raise CaseError(f"no attractor labelled {label!r}; have {', '.join(a.label for a in attractors) or 'none'}",
                            file=case.path, key=f"basins.segment.{key}")
        ends.append(hits[0])
    return ends[0], ends[1]


def samples(case: Case, names, x_ref, ends: tuple[Attractor, Attractor] | None = None):
    """(X0, shape, coords): the initial conditions of the case's `basins` section; coords (N, k) are the
    samples' (s, offset) for a segment (between `ends`, from `_segment_ends`), else None."""
    sec = case.basins
    key = {"grid": "basins.grid", "sobol": "basins.sobol.box", "segment": "basins.segment"}[sec.mode]
    try:
        if sec.mode == "grid":
            return (*grid_samples(x_ref, names, sec.axes), None)
        if sec.mode == "segment":
            a, b = ends
            offset = {k: v for k, v in sec.axes.items() if k != "s"}
            X0, shape, coords = segment_samples(a.state, b.state, names, sec.axes["s"], offset)
            if offset:
                (k,) = offset
                coords[:, 1] = units.to_display(k, coords[:, 1])
            return X0, shape, coords
        return (*sobol_samples(x_ref, names, sec.axes, sec.n_sobol, sec.seed), None)
    except DataError as err:
        raise CaseError.wrap(err, file=case.path, prefix=key) from None


def _coord_names(sec) -> tuple[str, ...]:
    """Axis labels of segment samples: s with the two ends, then the offset state."""
    if sec.mode != "segment":
        return ()
    a, b = sec.segment
    out = [f"s (0: {a}, 1: {b})"]
    out += [f"{k} offset [{units.display_unit(k)}]" if units.display_unit(k) else f"{k} offset"
            for k in sec.axes if k != "s"]
    return tuple(out)


def _run_key(case: Case, settings, x0, attractors, chunk: int) -> str:
    h = hashlib.sha256()
    h.update(case.text.encode())
    h.update(repr(settings).encode())
    h.update(np.ascontiguousarray(x0).tobytes())
    for a in attractors:
        h.update(a.label.encode())
        h.update(np.ascontiguousarray(a.points).tobytes())
    h.update(str(chunk).encode())
    return h.hexdigest()


def _store(m: ChunkMeasures) -> dict:
    return m.as_dict()


def _restore(d: dict) -> ChunkMeasures:
    d = dict(d)
    d["stop_variable"] = np.asarray(d["stop_variable"], dtype=object)
    return ChunkMeasures(**d)


# ------------------------------------------------------------------ the run
def run_basins(case: Case, *, output: str | None = None, plots: bool = True, scheduler: str | None = None,
               workers: int | None = None, processes: bool = True, chunk: int | None = None,
               resume: bool = False, progress: Progress | None = None,
               count: Callable[[int], None] | None = None, timeout_s: float = 10.0, write: bool = True) -> BasinsResult:
    """Map the basins of the case's `basins` section; `count(k)` is called with the number of trajectories
    of every chunk that finishes (for a progress bar). Chunks are kept in `<output stem>.chunks/` until the
    result file is written; `resume=True` reuses those of the same run."""
    say = progress or say_nothing
    case.require("basins", "basins")
    sec = case.basins
    t_start = time.perf_counter()
    say("aircraft")
    ac = build.build_aircraft(case)
    names = tuple(ac.state_names)
    schedules = [s.bind(ac.state_names, ac.control_names) for s in build.build_schedules(case)]
    u0 = np.array([case.controls[c] for c in ac.control_names], float)
    feedback, actuators = ((feedback_from_data(case.simulate.feedback),
                            actuators_from_data(case.simulate.actuators))
                           if sec.feedback and case.simulate else ((), ()))
    say("attractors")
    g = _vector_field(ac, schedules, u0)
    attractors = attractors_of(case, ac, g)
    x_ref = reference_state(case, names, attractors)
    ends = _segment_ends(case, attractors) if sec.mode == "segment" else None
    X0, shape, coords = samples(case, names, x_ref, ends)
    try:
        settings = BasinSettings(t_span=(0.0, sec.t_end), scale=tuple(sec.scale.get(n, 1.0) for n in names),
                                 tail=sec.tail, sample_rate=sec.sample_rate, tol=sec.tol,
                                 period_tol=sec.period_tol, wrap=tuple(names.index(w) for w in WRAPPED if w in names),
                                 batch=sec.batch)
    except ValueError as err:
        raise CaseError(str(err), file=case.path, key="basins") from None
    size = int(chunk or sec.chunk)
    if size < 1:
        raise CaseError("must be at least 1", file=case.path, key="basins.chunk", value=size)
    cluster = Cluster(scheduler=scheduler or sec.scheduler, workers=workers or sec.workers, processes=processes,
                      timeout_s=timeout_s)
    h5 = output or case.output_h5
    starts = list(range(0, X0.shape[0], size))
    tasks = [(ac, X0[a:a + size], u0, settings, attractors, schedules, feedback, actuators) for a in starts]
    ckpt = Checkpoint(h5, _run_key(case, settings, X0, attractors, size), resume=resume)
    done = ckpt.done()
    if count and done:
        count(sum(tasks[i][1].shape[0] for i in done))
    say(f"trajectories ({cluster.describe()})")

    def keep(i: int, m: ChunkMeasures) -> None:
        ckpt.append(i, _store(m))
        if count:
            count(tasks[i][1].shape[0])

    try:
        map_chunks(_chunk, tasks, keep, cluster=cluster, done=done)
    except DataError as err:
        raise CaseError.wrap(err, file=case.path, prefix="basins") from None
    except KeyboardInterrupt:
        raise BasinsInterrupted(ckpt.dir, len(ckpt.done()), len(tasks)) from None
    measures = ChunkMeasures.concat([_restore(ckpt.load(i)) for i in range(len(tasks))])
    labels = assign_labels(measures, attractors, settings)
    runtime = time.perf_counter() - t_start
    out = BasinsResult(labels, measures, X0, shape, tuple(sec.axes), attractors, names, None, [], runtime,
                       len(done), cluster.describe(), coords, _coord_names(sec),
                       None if ends is None else np.array([a.state for a in ends]),
                       np.asarray(settings.scale, float))
    if not write:
        ckpt.remove()
        return out
    say("write")
    group = basins_group(out, settings, sec)
    write_results(h5, extra_groups={"basins": group}, case_text=case.text, settings=case.settings,
                  meta={"case_name": case.name, "command": "basins", "runtime_s": runtime})
    ckpt.remove()
    out.h5_path = h5
    if plots:
        say("plot")
        out.plot_paths = [save_basin_map(plot_file(h5, sec.plot, "basins"), basin_plot_data(out),
                                         title=sec.plot.get("title") or f"{case.name}: basins of attraction")]
    return out


def _chunk(ac, X0, u0, settings, attractors, schedules, feedback, actuators) -> ChunkMeasures:
    """One chunk of work (runs on a Dask worker or here)."""
    return measure_chunk(ac, X0, u0, settings, attractors, schedules=schedules, feedback=feedback,
                         actuators=actuators)


def _disp(names, a) -> np.ndarray:
    a = np.array(a, float, copy=True)
    for j, n in enumerate(names):
        a[..., j] = units.to_display(n, a[..., j])
    return a


def basins_group(r: BasinsResult, settings: BasinSettings, sec) -> dict:
    """The `basins` group of the result file (display units; see docs/basins.md)."""
    names = r.state_names
    L, m = r.labels, r.measures
    cols = {"order": list(names), "units": [units.display_unit(n) for n in names]}
    g = {
        "initial": {"values": (_disp(names, r.x0), "display units of each state (see order)"), "@attrs": cols},
        "final": {"values": (_disp(names, m.x_final), "display units of each state (see order)"), "@attrs": cols},
        "label": (L.code.astype(np.int32), "index into label_names"),
        "label_names": list(L.names),
        "label_kinds": list(L.kinds),
        "centres": {"values": (_disp(names, L.centres), "display units of each state (see order)"), "@attrs": cols},
        "distance": (L.distance, "in units of basins.scale (max over states)"),
        "settle_time": (L.settle_time, "s"),
        "t_final": (m.t_final, "s"),
        "status": (m.status.astype(np.int8), "0 ran to t_end, 1 left the tables"),
        "stop_variable": np.asarray(m.stop_variable, dtype=object),
        "fractions": (np.array([L.fractions()[n] for n in L.names]), "fraction of the samples, per label_names"),
        "attractors": {},
        "@attrs": {"mode": sec.mode, "segment": list(sec.segment or ()), "shape": list(r.shape), "axes": list(r.axes), "n": r.n,
                   "fractions": L.fractions(), "where": r.where, "chunks_resumed": r.chunks_resumed,
                   "settings": {"t_span": list(settings.t_span), "tail": settings.tail,
                                "sample_rate": settings.sample_rate, "tol": settings.tol,
                                "period_tol": settings.period_tol,
                                "scale": {n: float(units.to_display(n, s)) for n, s in zip(names, settings.scale)},
                                "batch": dict(settings.batch)}},
    }
    if r.coords is not None:
        g["coordinates"] = {"values": (np.asarray(r.coords, float), "s along the segment, then the offset "
                                       "(display units)"), "@attrs": {"order": list(r.coord_names)}}
    for i, a in enumerate(r.attractors):
        g["attractors"][f"{i:02d}"] = {
            "points": (_disp(names, a.points), "display units of each state"),
            "@attrs": {"label": a.label, "kind": a.kind, "stable": "unknown" if a.stable is None else bool(a.stable),
                       "period": a.period if math.isfinite(a.period) else -1.0, "source": a.source}}
    return g


def _segment_coords(r: BasinsResult, pts: np.ndarray) -> np.ndarray:
    """(s, offset) of states pts (P, n) (internal units) in the segment's coordinates: s the projection on the
    line in the basins' distance units (`basins.scale`), the offset that state's departure from the line
    (display units)."""
    a, b = r.segment_ends
    d = (b - a) / r.segment_scale
    s = ((pts - a) / r.segment_scale) @ d / (d @ d)
    out = [s]
    if r.coords.shape[1] > 1:
        k = next(n for n in r.axes if n != "s")
        j = list(r.state_names).index(k)
        out.append(units.to_display(k, pts[:, j] - (a[j] + s * (b[j] - a[j]))))
    return np.column_stack(out)


def basin_plot_data(r: BasinsResult) -> dict:
    """What `save_basin_map` draws, in display units."""
    names = list(r.state_names)
    segment = r.coords is not None
    if segment:
        axes = list(r.coord_names)
        xy = np.asarray(r.coords, float)
        if xy.shape[1] == 1:
            axes, xy = axes + axes, np.column_stack([xy[:, 0], xy[:, 0]])
        place = lambda pts: (_segment_coords(r, pts) if r.coords.shape[1] > 1  # noqa: E731
                             else np.repeat(_segment_coords(r, pts), 2, axis=1))
    else:
        axes = list(r.axes)[:2]
        if len(axes) == 1:
            axes = axes + [axes[0]]
        cols = [names.index(a) for a in axes]
        xy = _disp(r.state_names, r.x0)[:, cols]
        place = lambda pts: _disp(r.state_names, pts)[:, cols]  # noqa: E731
    marks = []
    for c, (name, kind) in enumerate(zip(r.labels.names, r.labels.kinds)):
        att = next((a for a in r.attractors if a.label == name), None)
        if att is not None:
            marks.append({"label": name, "kind": kind, "stable": att.stable, "points": place(att.points)})
        elif kind in ("new point", "new cycle"):
            marks.append({"label": name, "kind": kind, "stable": True,
                          "points": place(r.labels.centres[c:c + 1])})
    return {"axes": axes, "grid": r.shape if len(r.shape) == 2 else None, "xy": xy,
            "code": r.labels.code, "names": list(r.labels.names), "kinds": list(r.labels.kinds),
            "fractions": r.labels.fractions(), "marks": marks}
