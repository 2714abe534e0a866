"""`make figures` cold and warm: every figure module in a fresh interpreter, into a scratch results folder.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_figures.py [--warm 1] [--keep-cache] [--jobs N]
     [--pairs 0] [--baseline DIR --rounds K]
Cold: numba's on-disk cache (*.nbi, *.nbc under f4bif/ and in NUMBA_CACHE_DIR) cleared first, so the
kernels are compiled again, into a fresh results folder (as a first run); warm: the same run again with that
cache filled (and the byte-code and file cache warm). `--jobs` is passed to `python -m f4bif.figures`
(default: its own, one worker per CPU). `--pairs K` adds K warm runs with one worker and K with `--jobs`,
taken in turns, for their ratio on the same machine at the same load. `--baseline DIR` (a checkout of
another revision, e.g. `git worktree add DIR main`) instead runs K rounds (`--rounds`) of a cold and a warm
run of DIR's driver and of this one, in turns (which goes first alternates), the cache cleared before
each cold run, and prints min and median of each and the ratios baseline / this of the runs taken side by
side. Prints the wall time and the CPU time (user + system, all processes of the run) of each run, the
seconds of each figure module (its own report line) and the load average before and after. Prints a
Markdown section.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GOALS = {"cold": 40.0, "warm": 20.0}
_LINE = re.compile(r"^\s+(?:\[\d+/\d+\] )?(fig\w+): .* ([0-9.]+) s$")


def clear_numba_cache(roots: tuple[Path, ...] = (ROOT,)) -> int:
    """Remove numba's cache files of the package (every __pycache__ under each root's f4bif, and
    NUMBA_CACHE_DIR)."""
    n = 0
    places = [r / "f4bif" for r in roots]
    places += [Path(os.environ["NUMBA_CACHE_DIR"])] if os.environ.get("NUMBA_CACHE_DIR") else []
    for place in places:
        for pattern in ("*.nbi", "*.nbc"):
            for p in place.rglob(pattern):
                p.unlink()
                n += 1
    return n


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_figures(results: str, jobs: int | None = None, root: Path = ROOT) -> tuple[float, float, dict[str, float]]:
    """(wall s, CPU s of the run's processes, module -> its seconds) of one `python -m f4bif.figures` of
    the source tree `root`."""
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "f4bif.figures", "--results", results]
    cmd += [] if jobs is None else ["--jobs", str(jobs)]
    c0, t0 = _cpu_children(), time.perf_counter()
    proc = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True)
    dt, cpu = time.perf_counter() - t0, _cpu_children() - c0
    if proc.returncode != 0:
        raise SystemExit(f"f4bif.figures failed ({proc.returncode}): {proc.stderr[-2000:]}")
    per = {}
    for ln in (proc.stdout + proc.stderr).splitlines():      # the per-module lines go to stderr
        m = _LINE.match(ln)
        if m:
            per[m.group(1)] = float(m.group(2))
    return dt, cpu, per


def _stats(xs: list[float]) -> str:
    return f"{min(xs):.1f} / {statistics.median(xs):.1f}"


def side_by_side(baseline: Path, rounds: int, jobs: int | None) -> None:
    """K rounds of (cold, warm) of the baseline's driver and of this one, in turns; prints the table."""
    load0 = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    trees = {"baseline": baseline.resolve(), "this": ROOT}
    runs: dict[tuple[str, str], list[tuple[float, float, dict]]] = {}
    with tempfile.TemporaryDirectory(prefix="f4bif-figures-") as tmp:
        for k in range(rounds):
            order = ["baseline", "this"] if k % 2 == 0 else ["this", "baseline"]
            for name in order:
                results = str(Path(tmp) / f"{name}-{k}")
                clear_numba_cache(tuple(trees.values()))
                runs.setdefault((name, "cold"), []).append(run_figures(results, jobs, trees[name]))
                runs.setdefault((name, "warm"), []).append(run_figures(results, jobs, trees[name]))
                print(f"round {k + 1}/{rounds} {name}: cold {runs[(name, 'cold')][-1][0]:.1f} s, "
                      f"warm {runs[(name, 'warm')][-1][0]:.1f} s", file=sys.stderr, flush=True)
    load1 = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    print(f"## `make figures`: {baseline} (baseline) and this tree side by side, {rounds} round(s)\n")
    print(f"Load average before {load0}, after {load1}; {os.cpu_count()} CPUs; jobs "
          f"{'default' if jobs is None else jobs}.\n")
    print("| tree | run | wall s min / median | CPU s min / median | slowest modules, last run (s) |")
    print("|---|---|---:|---:|---|")
    for kind in ("cold", "warm"):
        for name in trees:
            rs = runs[(name, kind)]
            top = ", ".join(f"{m} {v:.1f}" for m, v in sorted(rs[-1][2].items(), key=lambda kv: -kv[1])[:4])
            print(f"| {name} | {kind} | {_stats([r[0] for r in rs])} | {_stats([r[1] for r in rs])} | {top} |")
    print()
    for kind in ("cold", "warm"):
        wall = [b[0] / t[0] for b, t in zip(runs[("baseline", kind)], runs[("this", kind)])]
        cpu = [b[1] / t[1] for b, t in zip(runs[("baseline", kind)], runs[("this", kind)])]
        print(f"{kind}: wall baseline / this min {min(wall):.2f}, median {statistics.median(wall):.2f}; "
              f"CPU baseline / this min {min(cpu):.2f}, median {statistics.median(cpu):.2f}.")
    print()
    for kind in ("cold", "warm"):
        best = min(r[0] for r in runs[("this", kind)])
        print(f"| goal: `make figures`, {kind} | {best:.1f} s | <= {GOALS[kind]:g} s | "
              f"{'met' if best <= GOALS[kind] else 'MISSED'} (at this load) |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warm", type=int, default=1, help="warm runs after the cold one")
    ap.add_argument("--keep-cache", action="store_true", help="do not clear numba's cache (no cold run)")
    ap.add_argument("--jobs", type=int, default=None, help="worker processes (default: the driver's)")
    ap.add_argument("--pairs", type=int, default=0, help="warm runs with 1 worker and with --jobs, in turns")
    ap.add_argument("--baseline", type=Path, default=None,
                    help="a checkout of another revision: its driver and this one side by side")
    ap.add_argument("--rounds", type=int, default=3, help="with --baseline: rounds of (cold, warm) each")
    a = ap.parse_args()
    if a.baseline is not None:
        if not (a.baseline / "f4bif" / "figures" / "__main__.py").is_file():
            print(f"error: --baseline {a.baseline}: not a source tree of f4bif (no f4bif/figures/__main__.py)",
                  file=sys.stderr)
            raise SystemExit(2)
        side_by_side(a.baseline, max(1, a.rounds), a.jobs)
        return
    load0 = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    jobs = "default" if a.jobs is None else str(a.jobs)
    rows = []
    with tempfile.TemporaryDirectory(prefix="f4bif-figures-") as tmp:
        if not a.keep_cache:
            cleared = clear_numba_cache()
            rows.append(("cold", jobs, *run_figures(tmp, a.jobs), cleared))
        for _ in range(a.warm):
            rows.append(("warm", jobs, *run_figures(tmp, a.jobs), 0))
        for _ in range(a.pairs):
            rows.append(("warm", "1", *run_figures(tmp, 1), 0))
            rows.append(("warm", jobs, *run_figures(tmp, a.jobs), 0))
    load1 = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    print("## `make figures`, cold and warm (python -m f4bif.figures, fresh interpreter each)\n")
    print(f"Load average before {load0}, after {load1}; {os.cpu_count()} CPUs.\n")
    print("| run | jobs | wall s | CPU s | goal s | slowest modules (s) |")
    print("|---|---:|---:|---:|---:|---|")
    for kind, j, dt, cpu, per, cleared in rows:
        top = ", ".join(f"{k} {v:.1f}" for k, v in sorted(per.items(), key=lambda kv: -kv[1])[:4])
        note = f" ({cleared} cache files cleared)" if kind == "cold" else ""
        print(f"| {kind}{note} | {j} | {dt:.1f} | {cpu:.1f} | {GOALS[kind]:g} | {top} |")
    for j in sorted({j for kind, j, *_ in rows if kind == "warm"}):
        warm = [dt for kind, jj, dt, *_ in rows if kind == "warm" and jj == j]
        if len(warm) > 1:
            print(f"\nWarm runs, jobs {j}: min {min(warm):.1f} s, median {statistics.median(warm):.1f} s.")
    if a.pairs:
        serial = [dt for kind, j, dt, *_ in rows[-2 * a.pairs::2]]
        par = [dt for kind, j, dt, *_ in rows[-2 * a.pairs + 1::2]]
        ratios = [s_ / p for s_, p in zip(serial, par)]
        print(f"\nWall ratio 1 worker / jobs {jobs} over {a.pairs} pair(s): min {min(ratios):.2f}, "
              f"median {statistics.median(ratios):.2f}.")
    print()
    for kind in ("cold", "warm"):
        ts = [dt for k, j, dt, *_ in rows if k == kind and j == jobs]
        if ts:
            best = min(ts)
            print(f"| goal: `make figures`, {kind} | {best:.1f} s | <= {GOALS[kind]:g} s | "
                  f"{'met' if best <= GOALS[kind] else 'MISSED'} |")


if __name__ == "__main__":
    main()
