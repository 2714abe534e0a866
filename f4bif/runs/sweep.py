"""`f4bif sweep`: one case repeated over values of one or more of its keys (a control, a model setting,
anything the case file holds), each run a continuation, periodic or basin run, gathered in one HDF5 with
a plot of how the special points move."""

from __future__ import annotations

import copy
import itertools
import os
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import yaml

from f4bif import units
from f4bif.basins.scaleout import Cluster, map_chunks
from f4bif.errors import CaseError, DataError
from f4bif.io.case import Case, load_case_text, parse_yaml
from f4bif.io.hdf5 import read_results, write_results
from f4bif.plot.basins import save_sweep_plot
from f4bif.results import Branch
from f4bif.runs.basins import run_basins
from f4bif.runs.common import Progress, ShortRepr, say_nothing
from f4bif.runs.continue_ import run_continue
from f4bif.runs.periodic import run_periodic

COMMANDS = ("continue", "periodic", "basins")


@dataclass(repr=False)
class SweepResult(ShortRepr):
    keys: tuple[str, ...]
    values: np.ndarray                     # (R, P) the swept values (as written in the case, display units)
    command: str
    runs: list[dict]                       # per run: h5, special points, fractions (basins)
    h5_path: str | None
    plot_paths: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    resumed: int = 0
    where: str = ""

    def _summary(self) -> str:
        return f"{len(self.runs)} {self.command} runs over {', '.join(self.keys)}, h5={self.h5_path!r}"


def parse_values(spec: str) -> list[float]:
    """'1,2,3' or 'lo:hi:n' (n evenly spaced values, both ends included) -> floats; bad text: ValueError."""
    spec = spec.strip()
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise ValueError(f"{spec!r}: a range is lo:hi:n")
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        if n < 1:
            raise ValueError(f"{spec!r}: needs at least one value")
        return [float(v) for v in np.linspace(lo, hi, n)]
    vals = [float(v) for v in spec.split(",") if v.strip()]
    if not vals:
        raise ValueError(f"{spec!r}: no values")
    return vals


def _set(data: dict, key: str, value: float, case: Case) -> None:
    parts = key.split(".")
    node = data
    for p in parts[:-1]:
        nxt = node.get(p) if isinstance(node, dict) else None
        if nxt is None:
            nxt = node[p] = {}
        if not isinstance(nxt, dict):
            raise CaseError(f"{p!r} is not a mapping in the case, cannot sweep {key!r}", file=case.path, key=key)
        node = nxt
    node[parts[-1]] = value


def variants(case: Case, params: dict[str, Sequence[float]], out_dir: str) -> list[tuple[tuple, str, str]]:
    """(values, case text, output file) of every combination (the last key varies fastest), each text
    validated here so that a bad key or value fails before anything runs."""
    data, _ = parse_yaml(case.text, case.path)
    combos = list(itertools.product(*params.values()))
    base_dir = os.path.dirname(os.path.abspath(case.path)) if case.path else "."
    out = []
    for i, vals in enumerate(combos):
        d = copy.deepcopy(data)
        for k, v in zip(params, vals):
            _set(d, k, v, case)
        h5 = os.path.abspath(os.path.join(out_dir, f"run_{i:03d}.h5"))
        d.setdefault("output", {})["h5"] = h5
        d["output"].pop("dir", None)
        text = yaml.safe_dump(d, sort_keys=False)
        load_case_text(text, file=case.path, base_dir=base_dir)        # CaseError names the key
        out.append((vals, text, h5))
    return out


def _summary_of(command: str, h5: str) -> dict:
    res = read_results(h5)
    pts = []
    for b in res.branches:
        for sp in b.special_points:
            pts.append({"branch": b.id, "label": b.label or "", "type": str(getattr(sp.type, "value", sp.type)),
                        "parameter": {k: float(units.to_display(k, v * (b.scale if k == b.parameter_name else 1)))
                                      for k, v in sp.parameter.items()},
                        "state": [float(units.to_display(n, x)) for n, x in zip(b.state_names, sp.state)]})
    out = {"h5": h5, "points": pts, "n_branches": len(res.branches), "n_periodic": len(res.periodic)}
    if command == "basins" and "basins" in res.extra:
        out["fractions"] = dict(res.extra["basins"]["@attrs"]["fractions"])
    return out


def _sweep_task(command: str, text: str, file: str | None, base_dir: str, h5: str) -> dict:
    """One run of the sweep (on a Dask worker or here): the case, its result file, its summary."""
    case = load_case_text(text, file=file, base_dir=base_dir)
    if command == "continue":
        run_continue(case, output=h5, plots=False)
    elif command == "periodic":
        run_periodic(case, output=h5, plots=False)
    else:
        run_basins(case, output=h5, plots=False)
    return _summary_of(command, h5)


def _done_before(text: str, h5: str) -> bool:
    if not os.path.isfile(h5):
        return False
    try:
        return read_results(h5).case_text == text
    except CaseError:
        return False


def run_sweep(case: Case, params: dict[str, Sequence[float]], *, command: str = "continue",
              output: str | None = None, plots: bool = True, scheduler: str | None = None,
              workers: int | None = None, processes: bool = True, resume: bool = False,
              progress: Progress | None = None, count: Callable[[int], None] | None = None, timeout_s: float = 10.0) -> SweepResult:
    """Run `command` for every combination of `params` (case key -> values in the case's units); each run
    writes `<output stem>_runs/run_NNN.h5` (kept: --resume skips runs whose file holds the same case);
    the gathered result goes to `output` (default `<case output stem>_sweep.h5`)."""
    say = progress or say_nothing
    if command not in COMMANDS:
        raise CaseError(f"unknown sweep command {command!r}; one of {', '.join(COMMANDS)}", file=case.path)
    if not params:
        raise CaseError("needs at least one --param KEY=VALUES", file=case.path)
    t0 = time.perf_counter()
    h5 = output or os.path.splitext(case.output_h5)[0] + "_sweep.h5"
    run_dir = os.path.splitext(h5)[0] + "_runs"
    say("cases")
    var = variants(case, params, run_dir)
    base_dir = os.path.dirname(os.path.abspath(case.path)) if case.path else "."
    tasks = [(command, text, case.path, base_dir, out) for _, text, out in var]
    done = [i for i, (_, text, out) in enumerate(var) if resume and _done_before(text, out)]
    summaries: dict[int, dict] = {i: _summary_of(command, var[i][2]) for i in done}
    if count and done:
        count(len(done))
    cluster = Cluster(scheduler=scheduler, workers=workers, processes=processes, timeout_s=timeout_s)
    say(f"runs ({cluster.describe()})")

    def keep(i: int, s: dict) -> None:
        summaries[i] = s
        if count:
            count(1)

    try:
        map_chunks(_sweep_task, tasks, keep, cluster=cluster, done=done)
    except DataError as err:
        raise CaseError.wrap(err, file=case.path, prefix="sweep") from None
    runs = [summaries[i] for i in range(len(var))]
    values = np.array([v for v, _, _ in var], float).reshape(len(var), len(params))
    out = SweepResult(tuple(params), values, command, runs, None, [], time.perf_counter() - t0, len(done),
                      cluster.describe())
    say("write")
    branches: list[Branch] = []
    for i, r in enumerate(runs):
        for b in read_results(r["h5"]).branches:
            b.id = f"{i:03d}:{b.id}"
            branches.append(b)
    write_results(h5, branches=branches, extra_groups={"sweep": sweep_group(out)}, case_text=case.text,
                  settings=case.settings, meta={"case_name": case.name, "command": "sweep",
                                                "runtime_s": out.runtime_s})
    out.h5_path = h5
    if plots:
        say("plot")
        out.plot_paths = [save_sweep_plot(f"{os.path.splitext(h5)[0]}.png", values[:, 0], sweep_points(out),
                                          out.keys[0].split(".")[-1], sweep_y(case, command),
                                          title=f"{case.name}: special points against {out.keys[0]}")]
    return out


def sweep_y(case: Case, command: str) -> str:
    """What the sweep plot's y axis shows: the free parameter at the special points (basins: fraction)."""
    if command == "basins":
        return "fraction"
    return case.free.name if case.free is not None else "parameter"


def sweep_points(r: SweepResult) -> list[dict]:
    """Rows {run, type, value} for the sweep plot (basins: each attractor's fraction as its own type)."""
    rows = []
    for i, run in enumerate(r.runs):
        if r.command == "basins":
            rows += [{"run": i, "type": k, "value": v} for k, v in run.get("fractions", {}).items()]
            continue
        for p in run["points"]:
            if p["parameter"]:
                rows.append({"run": i, "type": p["type"], "value": next(iter(p["parameter"].values()))})
    return rows


def sweep_group(r: SweepResult) -> dict:
    """The `sweep` group: the swept keys and values, each run's file, every special point."""
    rows = [(i, p) for i, run in enumerate(r.runs) for p in run["points"]]
    n = max((len(p["state"]) for _, p in rows), default=0)
    g = {
        "values": (r.values, "as written in the case (display units)"),
        "run_files": [run["h5"] for run in r.runs],
        "points": {
            "run": (np.array([i for i, _ in rows], np.int32), ""),
            "branch": [p["branch"] for _, p in rows] or [""],
            "type": [p["type"] for _, p in rows] or [""],
            "parameter": (np.array([next(iter(p["parameter"].values()), np.nan) for _, p in rows], float),
                          "display units of the free parameter"),
            "state": (np.array([p["state"] + [np.nan] * (n - len(p["state"])) for _, p in rows], float)
                      .reshape(len(rows), n), "display units"),
            "@attrs": {"count": len(rows)},
        },
        "@attrs": {"keys": list(r.keys), "command": r.command, "where": r.where, "resumed": r.resumed,
                   "fractions": [run.get("fractions", {}) for run in r.runs]},
    }
    return g
