"""Basin trajectories per second of the scheduled F-4 (cases/fig10_basins.yaml, a smaller grid) in this
process, and on a Dask LocalCluster of 1 and 2 worker processes; the scaling efficiency of 2 workers.

    PYTHONPATH=. python benchmarks/bench_basins.py [--n 48] [--chunk 8]
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from f4bif.io.case import load_case_text  # noqa: E402
from f4bif.runs.basins import run_basins  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=48, help="trajectories (a grid of n/6 alpha x 6 p)")
    ap.add_argument("--chunk", type=int, default=8)
    a = ap.parse_args(argv)
    path = ROOT / "cases" / "fig10_basins.yaml"
    text = path.read_text().replace("grid: {alpha: [30, 70, 10], p: [-60, 60, 9]}",
                                    f"grid: {{alpha: [30, 70, {max(a.n // 6, 1)}], p: [-60, 60, 6]}}")
    case = load_case_text(text, file=str(path), base_dir=str(path.parent))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        # one worker is this process (no Dask: `workers=1` runs here); two are a LocalCluster of processes
        for label, kw in (("1 worker", {}), ("2 workers", {"workers": 2})):
            t0 = time.perf_counter()
            out = run_basins(case, output=os.path.join(tmp, "b.h5"), plots=False, write=False, chunk=a.chunk, **kw)
            dt = time.perf_counter() - t0
            rows.append((label, out.n, dt, out.n / dt, out.labels.code.copy()))
    base = rows[0][3]
    load = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    for label, n, dt, rate, _ in rows:
        print(f"{label:14s} {n:4d} trajectories in {dt:7.2f} s: {rate:6.2f} trajectories/s")
    if len(rows) > 1:
        eff = rows[-1][3] / (2 * base)
        same = all((r[4] == rows[0][4]).all() for r in rows)
        print(f"scaling efficiency on 2 workers: {eff:.0%} (rate / (2 x one-process rate)); labels identical: {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
