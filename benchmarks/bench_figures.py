"""`make figures` cold and warm: every figure module in a fresh interpreter, into a scratch results folder.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_figures.py [--warm 1] [--keep-cache]
Cold: numba's on-disk cache (*.nbi, *.nbc under f4bif/ and in NUMBA_CACHE_DIR) cleared first, so the
kernels are compiled again; warm: the same run again with that cache filled (and the byte-code and file
cache warm). Prints the wall time of each run, the seconds of each figure module (its own report line)
and the load average before and after. Prints a Markdown section.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GOALS = {"cold": 40.0, "warm": 20.0}
_LINE = re.compile(r"^\s+(fig\w+): .* ([0-9.]+) s$")


def clear_numba_cache() -> int:
    """Remove numba's cache files of the package (every __pycache__ under f4bif, and NUMBA_CACHE_DIR)."""
    n = 0
    places = [ROOT / "f4bif"] + ([Path(os.environ["NUMBA_CACHE_DIR"])] if os.environ.get("NUMBA_CACHE_DIR") else [])
    for place in places:
        for pattern in ("*.nbi", "*.nbc"):
            for p in place.rglob(pattern):
                p.unlink()
                n += 1
    return n


def run_figures(results: str) -> tuple[float, dict[str, float]]:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "f4bif.figures", "--results", results], cwd=ROOT, env=env,
                          capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"f4bif.figures failed ({proc.returncode}): {proc.stderr[-2000:]}")
    per = {}
    for ln in (proc.stdout + proc.stderr).splitlines():      # the per-module lines go to stderr
        m = _LINE.match(ln)
        if m:
            per[m.group(1)] = float(m.group(2))
    return dt, per


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warm", type=int, default=1, help="warm runs after the cold one")
    ap.add_argument("--keep-cache", action="store_true", help="do not clear numba's cache (no cold run)")
    a = ap.parse_args()
    load0 = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    rows = []
    with tempfile.TemporaryDirectory(prefix="f4bif-figures-") as tmp:
        if not a.keep_cache:
            cleared = clear_numba_cache()
            rows.append(("cold", *run_figures(tmp), cleared))
        for _ in range(a.warm):
            rows.append(("warm", *run_figures(tmp), 0))
    load1 = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    print("## `make figures`, cold and warm (python -m f4bif.figures, fresh interpreter each)\n")
    print(f"Load average before {load0}, after {load1}.\n")
    print("| run | wall s | goal s | slowest modules (s) |")
    print("|---|---:|---:|---|")
    for kind, dt, per, cleared in rows:
        top = ", ".join(f"{k} {v:.1f}" for k, v in sorted(per.items(), key=lambda kv: -kv[1])[:4])
        note = f" ({cleared} cache files cleared)" if kind == "cold" else ""
        print(f"| {kind}{note} | {dt:.1f} | {GOALS[kind]:g} | {top} |")
    warm = [dt for kind, dt, _, _ in rows if kind == "warm"]
    if len(warm) > 1:
        print(f"\nWarm runs: min {min(warm):.1f} s, median {statistics.median(warm):.1f} s.")
    print()
    for kind in ("cold", "warm"):
        ts = [dt for k, dt, _, _ in rows if k == kind]
        if ts:
            best = min(ts)
            print(f"| goal: `make figures`, {kind} | {best:.1f} s | <= {GOALS[kind]:g} s | "
                  f"{'met' if best <= GOALS[kind] else 'MISSED'} |")


if __name__ == "__main__":
    main()
