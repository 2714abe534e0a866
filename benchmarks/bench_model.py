"""Timings of the aircraft model on both backends: one f, one exact Jacobian, batches; compile cost of the kernels.

Run: `.venv/bin/python benchmarks/bench_model.py [KIND ...] [--no-compile-cost]`. Times are the best mean
of several rounds (wall clock, one process). 'compiled' is the default backend (numba kernels of
`f4bif/model/fast.py`), 'numpy' the vectorised reference path. The compile cost is measured in fresh
processes: once with an empty numba cache (cold: every kernel compiled) and once with the cache filled
(warm: what a test run or a CLI call pays on its first model evaluation).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from f4bif.model import Aircraft

DEG = np.pi / 180

FIRST_CALL = """
import time
t0 = time.perf_counter()
import numpy as np
from f4bif.model import Aircraft
ac = Aircraft.from_config(order=8)
x, u = ac.default_state(0.2), ac.controls({"delta_stab": -0.1})
t1 = time.perf_counter()
ac.f(x, u); ac.f(x + 0j, u); ac.jac_x(x, u)
t2 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
"""


def best_of(fun, repeat: int, number: int) -> float:
    """Best mean time of `number` calls over `repeat` rounds, in seconds."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fun()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def first_call_cost(cache_dir: str | None) -> tuple[float, float]:
    """(import + model build, first f / complex f / jac_x) seconds in a fresh process."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, capture_output=True, text=True, check=True)
    a, b = out.stdout.split()
    return float(a), float(b)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kinds", nargs="*", default=["cubic"])
    ap.add_argument("--no-compile-cost", action="store_true")
    a = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    for kind in a.kinds:
        for order in (8, 10):
            for backend in ("compiled", "numpy"):
                ac = Aircraft.from_config(order=order, interpolation=kind, backend=backend)
                x = ac.default_state(15 * DEG)
                x[0], x[2], x[4] = 0.1, -0.05, 2 * DEG
                u = ac.controls({"delta_stab": -8 * DEG})
                ac.f(x, u), ac.jac_x(x, u), ac.f(x + 0j, u)          # compile / load outside the timings
                t_f = best_of(lambda: ac.f(x, u), 5, 200)
                t_j = best_of(lambda: ac.jac_x(x, u), 5, 200)
                t_ju = best_of(lambda: ac.jac_u(x, u), 5, 200)
                X = np.tile(x, (10_000, 1))
                X[:, 3] = rng.uniform(-80, 100, 10_000) * DEG
                X[:, 4] = rng.uniform(-25, 25, 10_000) * DEG
                t_b = best_of(lambda: ac.f(X, u), 3, 3)
                t_bj = best_of(lambda: ac.jac_x(X[:1000], u), 3, 1)
                print(f"{kind:6s} order {order:2d} {backend:8s}: f {t_f * 1e6:7.1f} us | jac_x {t_j * 1e6:7.1f} us | "
                      f"jac_u {t_ju * 1e6:7.1f} us | f on 10^4 states {t_b * 1e3:6.2f} ms "
                      f"({t_b / 1e4 * 1e9:5.0f} ns/state) | jac_x on 10^3 states {t_bj * 1e3:6.2f} ms")
    if not a.no_compile_cost:
        with tempfile.TemporaryDirectory() as d:
            cold = first_call_cost(d)
            warm = first_call_cost(d)
        print(f"first model evaluation in a fresh process (import + build {warm[0]:.2f} s): "
              f"cold numba cache {cold[1]:.2f} s (all kernels compiled), warm cache {warm[1]:.2f} s")


if __name__ == "__main__":
    main()
