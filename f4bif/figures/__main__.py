"""`python -m f4bif.figures [figN ...] [--jobs N]`: run the figure modules, collect their rows, write REPORT.md.

With `--jobs N` > 1 (by default one per CPU this process may use) the modules run in N
worker processes (forked from this one once the figure modules are imported), each module as soon as the
modules it reads from (`NEEDS`) have finished, the longest remaining chain first. Each module's rows are
kept in `<results>/.report/<module>.json` and REPORT.md is written from them in figure order, so it is
the same as that of a serial run (`--jobs 1`) except for the run times.

With numba's on-disk cache empty (a first run, or the cache cleared), a parallel run compiles the kernel
groups of `f4bif.runs.compile_pass` that the chosen modules use (`KERNELS`) in workers of their own while
the first module runs alone (it compiles the model's kernels, which every other module uses; a group
that evaluates the model, `AFTER_FIRST`, starts after it), and a module waits for the groups it uses; so the kernels are compiled once each, on all workers at the same
time. Processes of the run that write numba's cache take a lock on its folder first (`lock_numba_cache`).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import functools
import importlib
import json
import multiprocessing
import os
import pathlib
import pkgutil
import re
import sys
import time
import traceback

import f4bif.figures as pkg
from f4bif.io.hdf5 import git_commit
from f4bif.report import ReportRow, load_figure_rows, save_figure_rows, write_report
from f4bif.runs import compile_pass

_NAME = re.compile(r"^fig(\d+)_\w+$")

# The figure modules that read what another one writes into the results folder, and the modules they
# read from (the module runs after them when both are chosen): fig4 and fig5 read branch A of
# fig1_baseline.h5; fig8 and fig10 the schedule fig7 writes (fig7_tailor_schedule.csv), fig9 that
# schedule, fig8_scheduled.h5 and fig1_baseline.h5; fig11 (cases/fig10_basins.yaml) the schedule and
# fig10_scheduled_all.h5; fig12 the wing-rock family of fig2_wing_rock.h5.
NEEDS: dict[str, tuple[str, ...]] = {
    "fig4_eigenvalues": ("fig1_baseline",),
    "fig5_eigenvector": ("fig1_baseline",),
    "fig8_scheduled": ("fig7_tailor",),
    "fig9_time_history": ("fig1_baseline", "fig7_tailor", "fig8_scheduled"),
    "fig10_scheduled_all": ("fig7_tailor",),
    "fig11_basins": ("fig7_tailor", "fig10_scheduled_all"),
    "fig12_cycles2": ("fig2_wing_rock",),
}
# The kernel groups of `f4bif.runs.compile_pass` a module uses beyond the model's kernels (which every
# module but fig4 and fig5 compiles or loads). With numba's cache empty, a parallel run compiles each
# group chosen modules use first, in a worker of its own, and the modules wait for it.
KERNELS: dict[str, tuple[str, ...]] = {
    "fig2_wing_rock": ("periodic",),
    "fig9_time_history": ("simulate",),
    "fig11_basins": ("simulate",),
    "fig12_cycles2": ("periodic",),
}
# The groups that evaluate the model itself on the way (and so load its kernels): they start once the
# first module, which compiles those kernels, has finished.
AFTER_FIRST: frozenset[str] = frozenset({"simulate"})
GROUP = "kernels:"           # the prefix of a kernel group's task name in a parallel run
DEFAULT_SECONDS = 5.0        # the expected run time of a module that has no earlier run in the results folder


def discover() -> list[str]:
    """Figure module names (fig1_baseline, fig2_..., ...) in figure order."""
    names = [m.name for m in pkgutil.iter_modules(pkg.__path__) if _NAME.match(m.name)]
    return sorted(names, key=lambda n: (int(_NAME.match(n).group(1)), n))


def select(names: list[str], wanted: list[str]) -> list[str]:
    """Modules matching 'fig3' (by number) or a full module name; unknown requests raise SystemExit(2)."""
    if not wanted:
        return names
    out = []
    for w in wanted:
        m = re.fullmatch(r"fig(\d+)", w)
        hit = [n for n in names if (m and int(_NAME.match(n).group(1)) == int(m.group(1))) or n == w]
        if not hit:
            print(f"error: no figure module {w!r}; have: {', '.join(names) or 'none'}", file=sys.stderr)
            raise SystemExit(2)
        out += [h for h in hit if h not in out]
    return out


def _import(name: str, quiet: bool = False):
    """(module, None), or (None, 'Type: message') when importing the figure module raises."""
    try:
        return importlib.import_module(f"f4bif.figures.{name}"), None
    except Exception as err:  # a figure that raises is reported and makes the run fail
        if not quiet:
            traceback.print_exc()
        return None, f"{type(err).__name__}: {err}"


def run_module(name: str, results_dir: pathlib.Path) -> tuple[list[ReportRow], float, str | None]:
    t0 = time.perf_counter()
    mod, err = _import(name)
    if err:
        return [], time.perf_counter() - t0, err
    try:
        rows = list(mod.run(results_dir) or [])
        for r in rows:
            if not isinstance(r, ReportRow):
                raise TypeError(f"{name}.run returned a {type(r).__name__}, not a ReportRow")
        return rows, time.perf_counter() - t0, None
    except Exception as err:  # a figure that raises is reported and makes the run fail
        traceback.print_exc()
        return [], time.perf_counter() - t0, f"{type(err).__name__}: {err}"


def _run_and_save(name: str, results_dir: pathlib.Path) -> tuple[int, int, int, float, str | None]:
    """Run one module and keep its rows in the results folder -> (rows, passed, failed, seconds, error)."""
    rows, dt, err = run_module(name, results_dir)
    save_figure_rows(results_dir, name, rows, dt, err)
    verdicts = [r.passed for r in rows]
    return len(rows), verdicts.count(True), verdicts.count(False), dt, err


def _summary(name: str, outcome: tuple[int, int, int, float, str | None], prefix: str = "") -> str:
    n, n_pass, n_fail, dt, err = outcome
    return (f"   {prefix}{name}: {n} row(s), {n_pass} passed, {n_fail} failed, {dt:.1f} s"
            + (f"; RAISED {err}" if err else ""))


def needs(chosen: list[str]) -> dict[str, set[str]]:
    """For each chosen module, the chosen modules it must wait for (`NEEDS`, restricted to `chosen`)."""
    return {n: {d for d in NEEDS.get(n, ()) if d in chosen} for n in chosen}


def expected_seconds(results_dir: pathlib.Path, name: str) -> float:
    """The module's run time in the results folder's last run of it (DEFAULT_SECONDS when there is none)."""
    p = results_dir / ".report" / f"{name}.json"
    try:
        t = json.loads(p.read_text(encoding="utf-8")).get("runtime_s")
    except (OSError, ValueError):
        return DEFAULT_SECONDS
    return float(t) if isinstance(t, (int, float)) and t >= 0 else DEFAULT_SECONDS


def priorities(chosen: list[str], seconds: dict[str, float]) -> dict[str, float]:
    """Each module's expected seconds plus the longest expected chain of modules that wait for it."""
    wait = needs(chosen)
    after = {n: [m for m in chosen if n in wait[m]] for n in chosen}
    out: dict[str, float] = {}
    for n in reversed(chosen):            # NEEDS point to earlier figures, so dependents come first here
        out[n] = seconds[n] + max((out[m] for m in after[n] if m in out), default=0.0)
    return out


def _check_order(chosen: list[str]) -> None:
    """Every module of NEEDS names real modules that come earlier in figure order (no cycle possible)."""
    for n, ds in needs(chosen).items():
        late = [d for d in ds if chosen.index(d) > chosen.index(n)]
        if late:
            raise RuntimeError(f"f4bif.figures.NEEDS: {n} needs {', '.join(late)}, which come(s) after it")


def _workers(requested: int | None) -> int:
    """`requested`, or one worker per CPU this process may use. (The number does not follow the load
    average: that lags by a minute, so a run started just after other work would take fewer workers than
    the free CPUs. On a machine already busy, `--jobs 1` saves the CPU time of the second process.)"""
    if requested is not None:
        return max(1, requested)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:             # no sched_getaffinity (macOS, Windows)
        return max(1, os.cpu_count() or 1)


def run_serial(chosen: list[str], results: pathlib.Path) -> list[str]:
    failed = []
    for name in chosen:
        print(f"== {name}", file=sys.stderr, flush=True)
        outcome = _run_and_save(name, results)
        print(_summary(name, outcome), file=sys.stderr, flush=True)
        if outcome[-1]:
            failed.append(name)
    return failed


def _preload(chosen: list[str]) -> None:
    """Import the figure modules and the packages every worker uses, so that the forked workers share them
    (a module that fails to import is reported when its worker runs it)."""
    for name in chosen:
        _import(name, quiet=True)
    import matplotlib.pyplot  # noqa: F401  # deferred: only a parallel run preloads it for its workers
    import numba  # noqa: F401  # deferred: as matplotlib


def compiled_cache_empty() -> bool:
    """True when numba's on-disk cache holds no compiled kernel yet (a first run, or the cache cleared):
    no index file (*.nbi) in $NUMBA_CACHE_DIR, or, without it, in the `__pycache__` folders of f4bif."""
    root = os.environ.get("NUMBA_CACHE_DIR")
    place = pathlib.Path(root) if root else pathlib.Path(pkg.__file__).resolve().parents[1]
    return next(place.rglob("*.nbi"), None) is None


LOCK_NAME = "f4bif-numba.lock"


def lock_numba_cache() -> bool:
    """Make numba's on-disk cache safe for processes that compile the same function at the same time.

    numba keeps one index file per function (signature -> data file) and, to add an entry, reads the
    index, picks the first free data-file number and writes both back (each file atomically): two
    processes adding different signatures of one function at once can give both the same number, and
    the index then names a data file that holds the other signature's code. From this call on, this
    process and those forked from it write an entry holding an exclusive `flock` on LOCK_NAME in the
    index's folder, and read one holding a shared lock, so an entry is always read and written whole.
    Returns False (and changes nothing) where numba's cache has not the expected form."""
    import fcntl  # deferred: POSIX only, as the forked workers are
    from numba.core import caching  # deferred: numba, only for a parallel run

    cls = getattr(caching, "IndexDataCacheFile", None)
    if cls is None or not all(callable(getattr(cls, a, None)) for a in ("save", "load")):
        return False
    if getattr(cls.save, "f4bif_locked", False):
        return True

    def locked(fn, mode, make):
        @functools.wraps(fn)
        def wrapper(self, *args, **kwargs):
            folder = getattr(self, "_cache_path", None)
            if not isinstance(folder, str) or not (make or os.path.isdir(folder)):
                return fn(self, *args, **kwargs)
            try:
                os.makedirs(folder, exist_ok=True)
                fh = open(os.path.join(folder, LOCK_NAME), "ab")
            except OSError:                             # a folder numba may read but not write: no lock
                return fn(self, *args, **kwargs)
            with fh:
                fcntl.flock(fh.fileno(), mode)          # released when the file is closed
                return fn(self, *args, **kwargs)
        wrapper.f4bif_locked = True
        return wrapper

    cls.save = locked(cls.save, fcntl.LOCK_EX, True)
    cls.load = locked(cls.load, fcntl.LOCK_SH, False)
    return True


def _compile_and_time(group: str) -> tuple[int, int, int, float, str | None]:
    """Compile one kernel group (`compile_pass.compile_group`) -> (0, 0, 0, seconds, error)."""
    t0 = time.perf_counter()
    try:
        return 0, 0, 0, compile_pass.compile_group(group), None
    except Exception as err:  # reported; the modules that use the group then compile its kernels themselves
        traceback.print_exc()
        return 0, 0, 0, time.perf_counter() - t0, f"{type(err).__name__}: {err}"


def groups_for(chosen: list[str]) -> list[str]:
    """The kernel groups (`KERNELS`) the chosen modules use, in the order first used."""
    return list(dict.fromkeys(g for n in chosen for g in KERNELS.get(n, ())))


def run_parallel(chosen: list[str], results: pathlib.Path, jobs: int) -> list[str]:
    """Run the chosen modules in `jobs` forked worker processes; returns the modules that raised.

    With numba's cache empty the first module runs alone: it compiles (and caches) the kernels that
    every module uses, which the workers would otherwise each compile at the same time; beside it the
    other workers compile the kernel groups the chosen modules use (`KERNELS`; those of AFTER_FIRST once
    it has finished), each module waiting for its groups."""
    wait = needs(chosen)
    prio = priorities(chosen, {n: expected_seconds(results, n) for n in chosen})
    order = {n: i for i, n in enumerate(chosen)}
    cold = compiled_cache_empty()
    groups = [GROUP + g for g in groups_for(chosen)] if cold else []
    for n in chosen:
        wait[n] |= {GROUP + g for g in KERNELS.get(n, ()) if GROUP + g in groups}
    for i, g in enumerate(groups):                # before every module, in the order they are first used
        wait[g], prio[g], order[g] = set(), float("inf"), i - len(groups)
    if cold:
        print("numba's cache is empty: the first figure module compiles the shared kernels alone"
              + (f", beside it the kernel group(s) {', '.join(g[len(GROUP):] for g in groups)}" if groups else ""),
              file=sys.stderr, flush=True)
    lock_numba_cache()
    _preload(chosen)
    pending, running, done, failed = list(groups) + list(chosen), {}, set(), []
    suspects: set[str] = set()       # were running when a worker died: each runs again, alone
    ctx = multiprocessing.get_context("fork")
    pool = cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)
    modules = set(chosen)

    def finish(name: str, outcome) -> None:
        done.add(name)
        if name in modules:
            print(_summary(name, outcome, f"[{len(done & modules)}/{len(chosen)}] "), file=sys.stderr, flush=True)
            if outcome[-1]:
                failed.append(name)
        else:
            print(f"   kernels {name[len(GROUP):]}: {outcome[3]:.1f} s"
                  + (f"; RAISED {outcome[-1]} (its modules compile them)" if outcome[-1] else ""),
                  file=sys.stderr, flush=True)

    def startable(name: str) -> bool:
        """With the cache empty, a module starts only when no other module runs or one has finished, and a
        group of AFTER_FIRST only when a module has finished."""
        if not cold or done & modules:
            return True
        if name not in modules:
            return name[len(GROUP):] not in AFTER_FIRST
        return not any(r in modules for r in running.values())

    try:
        while pending or running:
            ready = sorted((n for n in pending if wait[n] <= done),
                           key=lambda n: (n not in suspects, -prio[n], order[n]))
            limit = 1 if suspects else jobs
            for name in ready:
                if len(running) >= limit:
                    break
                if not startable(name):
                    continue
                pending.remove(name)
                if name in modules:
                    print(f"== {name} (started; {len(done & modules)}/{len(chosen)} done)", file=sys.stderr,
                          flush=True)
                    running[pool.submit(_run_and_save, name, results)] = name
                else:
                    print(f"== kernels {name[len(GROUP):]} (compiling)", file=sys.stderr, flush=True)
                    running[pool.submit(_compile_and_time, name[len(GROUP):])] = name
            finished, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            broken = False
            for fut in finished:
                try:
                    outcome = fut.result()
                except cf.process.BrokenProcessPool:        # a worker died (killed, crashed)
                    broken = True
                    continue
                except OSError as err:                      # the module's rows could not be kept
                    outcome = (0, 0, 0, float("nan"), f"{type(err).__name__}: {err}")
                finish(running.pop(fut), outcome)
            if broken:
                lost = list(running.values())
                running.clear()
                pool.shutdown(wait=True, cancel_futures=True)       # every worker gone (and reaped)
                if len(lost) == 1:                                  # it ran alone: it is the one that died
                    outcome = (0, 0, 0, float("nan"), "worker process died")
                    if lost[0] in modules:
                        save_figure_rows(results, lost[0], [], outcome[3], outcome[4])
                    suspects.discard(lost[0])
                    finish(lost[0], outcome)
                else:
                    suspects.update(lost)
                    pending.extend(lost)
                pool = cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)
            suspects -= done
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return sorted(failed, key=order.get)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m f4bif.figures", description=__doc__.splitlines()[0])
    ap.add_argument("figures", nargs="*", help="figN or module names (default: all)")
    ap.add_argument("--results", default="results", help="output directory (default: results)")
    ap.add_argument("--jobs", "-j", type=int, default=None,
                    help="worker processes (default: one per CPU this process may use; 1: run in this process)")
    ap.add_argument("--list", action="store_true", help="list the figure modules and exit")
    a = ap.parse_args(argv)
    names = discover()
    if a.list:
        print("\n".join(names))
        return 0
    if a.jobs is not None and a.jobs < 1:
        print(f"error: --jobs {a.jobs}: must be at least 1", file=sys.stderr)
        return 2
    chosen = select(names, a.figures)
    _check_order(chosen)
    results = pathlib.Path(a.results)
    results.mkdir(parents=True, exist_ok=True)
    jobs = min(_workers(a.jobs), len(chosen))
    t0 = time.perf_counter()
    failed = run_parallel(chosen, results, jobs) if jobs > 1 else run_serial(chosen, results)
    path = write_report(results / "REPORT.md", load_figure_rows(results, names), commit=git_commit())
    print(f"wrote {path} ({len(chosen)} module(s), {jobs} worker(s), {time.perf_counter() - t0:.1f} s)",
          file=sys.stderr)
    if failed:
        print(f"error: figure module(s) raised: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
