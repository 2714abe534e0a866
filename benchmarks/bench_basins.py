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
        out0 = os.path.join(tmp, "b.h5")
        t0 = time.perf_counter()                          # this process, no Dask
        res = run_basins(case, output=out0, plots=False, write=False, chunk=a.chunk)
        dt = time.perf_counter() - t0
        rows.append(("this process", res.n, dt, res.n / dt, res.labels.code.copy()))
        # A running cluster of k single-threaded worker processes, each warmed by one small run first (its
        # interpreter start and its compiled-model cache load are a cost per worker, not per trajectory).
        from dask.distributed import LocalCluster  # deferred: dask only for this part of the benchmark
        small = load_case_text(text.replace(f"grid: {{alpha: [30, 70, {max(a.n // 6, 1)}], p: [-60, 60, 6]}}",
                                            "grid: {alpha: [40, 50, 2], p: [-10, 10, 2]}"),
                               file=str(path), base_dir=str(path.parent))
        for k in (1, 2):
            with LocalCluster(n_workers=k, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
                t_start = time.perf_counter()
                run_basins(small, output=out0, plots=False, write=False, chunk=1, scheduler=lc.scheduler_address)
                warm = time.perf_counter() - t_start
                t0 = time.perf_counter()
                res = run_basins(case, output=out0, plots=False, write=False, chunk=a.chunk,
                                 scheduler=lc.scheduler_address)
                dt = time.perf_counter() - t0
                rows.append((f"{k} worker(s)", res.n, dt, res.n / dt, res.labels.code.copy()))
                print(f"({k} worker(s): start and warm-up {warm:.2f} s, not counted)")
    base = rows[0][3]
    load = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    for label, n, dt, rate, _ in rows:
        print(f"{label:14s} {n:4d} trajectories in {dt:7.2f} s: {rate:6.2f} trajectories/s")
    if len(rows) > 2:
        eff = rows[2][3] / (2 * rows[1][3])
        same = all((r[4] == rows[0][4]).all() for r in rows)
        per = 1.0 / rows[0][3]
        print(f"scaling efficiency from 1 to 2 workers: {eff:.0%}; labels identical in all runs: {same}")
        print(f"per trajectory in this process: {per * 1e3:.0f} ms; projection to 64 single-core workers at the "
              f"measured efficiency: 64 x {rows[1][3]:.1f} x {eff:.2f} = {64 * rows[1][3] * eff:.0f} trajectories/s "
              "(chunks are independent; on a machine shared with other work the efficiency measured here is a floor)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
