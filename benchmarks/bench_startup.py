"""Start-up time of the command line: `f4bif --version` and `f4bif check CASE`, next to the floor (Python
importing numpy, yaml and click, which every command needs).

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_startup.py [--repeat 9] [--case cases/fig1_baseline.yaml]
Each measurement is a fresh interpreter (wall time of the whole process, and its CPU time, user + system,
which other processes on a loaded machine inflate less), run in turns with the others so that the
machine's load falls on all of them alike; min and median of the repeats. Also lists the heavy
packages `f4bif check` loads (none of scipy, numba, h5py, matplotlib should be among them). Prints a
Markdown section. Byte-code is cached (in a private folder under the temporary directory) as for any installed
package, whatever PYTHONDONTWRITEBYTECODE says; one further row shows `check` with the cache off, where
every start also compiles f4bif's modules from source.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CLI = "import sys; sys.argv[0] = 'f4bif'; from f4bif.cli import main; main()"
HEAVY = ("scipy", "numba", "h5py", "matplotlib", "llvmlite", "dask")
GOALS = {"--version": 0.15, "check": 0.4}


PYCACHE = Path(tempfile.gettempdir()) / "f4bif-bench-pycache"


def _env(bytecode: bool = True) -> dict:
    """The environment of every measured process. With `bytecode` (the default) Python may write and read
    compiled byte-code (in a private cache folder), as any installed package has it; an environment that sets
    PYTHONDONTWRITEBYTECODE would otherwise make each start compile every module of f4bif from source."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(PYCACHE)
    else:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        env.pop("PYTHONPYCACHEPREFIX", None)
    return env


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def wall(args: list[str], bytecode: bool = True) -> tuple[float, float]:
    """(wall s, CPU s) of one process."""
    c0, t0 = _cpu_children(), time.perf_counter()
    proc = subprocess.run([sys.executable, *args], cwd=ROOT, env=_env(bytecode), capture_output=True, text=True)
    dt, cpu = time.perf_counter() - t0, _cpu_children() - c0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed ({proc.returncode}): {proc.stderr[-2000:]}")
    return dt, cpu


def heavy_modules(case: str) -> list[str]:
    code = (CLI.replace("main()", "") + "\nimport sys\ntry:\n    main()\nexcept SystemExit:\n    pass\n"
            f"print('HEAVY:', ' '.join(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))")
    proc = subprocess.run([sys.executable, "-c", code, "check", case], cwd=ROOT, env=_env(), capture_output=True,
                          text=True)
    line = [ln for ln in proc.stdout.splitlines() if ln.startswith("HEAVY:")]
    return line[-1].split()[1:] if line else ["(not measured: " + " ".join(proc.stderr.split()[-8:]) + ")"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--case", default="cases/fig1_baseline.yaml")
    a = ap.parse_args()
    runs = {
        "python -c 'import numpy, yaml, click' (floor)": ["-c", "import numpy, yaml, click"],
        "f4bif --version": ["-c", CLI, "--version"],
        f"f4bif check {a.case}": ["-c", CLI, "check", a.case],
    }
    no_cache = f"f4bif check {a.case}, no byte-code cache (every module compiled from source)"
    times: dict[str, list[float]] = {k: [] for k in [*runs, no_cache]}
    cpus: dict[str, list[float]] = {k: [] for k in [*runs, no_cache]}
    for k, args in runs.items():        # warm the file cache and the byte-code once
        wall(args)
    for _ in range(a.repeat):
        for k, args in runs.items():
            dt, cpu = wall(args)
            times[k].append(dt)
            cpus[k].append(cpu)
        dt, cpu = wall(runs[f"f4bif check {a.case}"], bytecode=False)
        times[no_cache].append(dt)
        cpus[no_cache].append(cpu)
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    print("## Start-up (fresh interpreter per run)\n")
    print(f"{a.repeat} runs each, taken in turns; load average {load}.\n")
    print("| command | min s | median s | CPU min s | CPU median s | goal s |")
    print("|---|---:|---:|---:|---:|---:|")
    for k, ts in times.items():
        goal = "" if k == no_cache else next((f"{g:g}" for key, g in GOALS.items() if key in k), "")
        print(f"| `{k}` | {min(ts):.3f} | {statistics.median(ts):.3f} | {min(cpus[k]):.3f} | "
              f"{statistics.median(cpus[k]):.3f} | {goal} |")
    print()
    for k, ts in times.items():
        goal = None if k == no_cache else next((g for key, g in GOALS.items() if key in k), None)
        if goal is not None:
            med = statistics.median(ts)
            print(f"| goal: start-up, `{k}` | {min(ts):.3f} / {med:.3f} s (min / median) | <= {goal:g} s | "
                  f"{'met' if med <= goal else 'MISSED'} |")
    heavy = heavy_modules(a.case)
    print(f"\nHeavy packages loaded by `f4bif check`: {', '.join(heavy) if heavy else 'none'}.")


if __name__ == "__main__":
    main()
