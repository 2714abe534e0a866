"""Batch time histories: trajectories per second over 60 s of flight (F-4 model), a method against a peer.

Run: OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/bench_batch_sim.py [--n 2000] [--t-end 60]
     [--method dop853|dopri5|rk4] [--baseline dopri5|dop853|rk4|none] [--pairs 5] [--rtol 1e-6] [--check 20]
Initial conditions scatter around the trim at delta_stab = -6 deg (p, q, r, alpha, beta perturbed); the
controls are held. On the compiled aircraft each trajectory runs on its own in compiled code
(`f4bif.model.fast.dop853_batch` / `dopri5_batch`). Both methods are first run on a few trajectories
(compiling or loading numba's cache, not timed), then timed side by side on the same initial conditions in
`--pairs` pairs (the order alternating); the speed-up is the peer's wall time over the method's (min /
median of the pairs). The first `--check` trajectories are re-run one by one with scipy's DOP853 (rtol 1e-9,
atol 1e-10) to give each method's error (max over the states and those trajectories of the final state's
difference). Prints a Markdown section.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from f4bif.model import Aircraft  # noqa: E402
from f4bif.simulate.integrate import SimulationOptions, simulate  # noqa: E402
from f4bif.simulate.integrate_batch import BATCH_METHODS, BatchOptions, simulate_batch  # noqa: E402
from f4bif.units import DEG  # noqa: E402

NAMES = {"rk4": "fixed-step RK4", "dopri5": "Dormand-Prince 5(4)", "dop853": "Dormand-Prince 8(5,3)"}


def initial_conditions(ac, x_trim, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    X0 = np.tile(x_trim, (n, 1))
    idx = {k: i for i, k in enumerate(ac.state_names)}
    X0[:, idx["p"]] += rng.uniform(-60, 60, n) * DEG
    X0[:, idx["q"]] += rng.uniform(-10, 10, n) * DEG
    X0[:, idx["r"]] += rng.uniform(-10, 10, n) * DEG
    X0[:, idx["alpha"]] += rng.uniform(-5, 10, n) * DEG
    X0[:, idx["beta"]] += rng.uniform(-8, 8, n) * DEG
    return X0


def _load() -> str:
    return ", ".join(f"{v:.2f}" for v in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=2000, help="trajectories per timed run")
    ap.add_argument("--t-end", type=float, default=60.0)
    ap.add_argument("--dt", type=float, default=0.02, help="rk4 step (s)")
    ap.add_argument("--method", choices=BATCH_METHODS, default="dop853")
    ap.add_argument("--baseline", choices=BATCH_METHODS + ("none",), default="dopri5",
                    help="the peer timed side by side")
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (atol = rtol/100)")
    ap.add_argument("--check", type=int, default=20, help="trajectories re-run with scipy's DOP853 for the error")
    a = ap.parse_args()
    ac = Aircraft.from_config(order=8)
    u = ac.controls({"delta_stab": -6 * DEG})
    x_trim = ac.trim(u, ac.default_state(alpha=12 * DEG))
    X0 = initial_conditions(ac, x_trim, a.n)
    methods = [a.method] + ([] if a.baseline in ("none", a.method) else [a.baseline])

    def run(method, X):
        opts = BatchOptions(method=method, dt=a.dt, rtol=a.rtol, atol=a.rtol / 100)
        t0 = time.perf_counter()
        res = simulate_batch(ac, X, u, (0.0, a.t_end), options=opts)
        return res, time.perf_counter() - t0

    for m in methods:                      # compile or load the kernels: not timed
        run(m, X0[:4])
    load0 = _load()
    walls: dict[str, list[float]] = {m: [] for m in methods}
    last = {}
    for p in range(a.pairs):
        for m in (methods if p % 2 == 0 else methods[::-1]):
            last[m], w = run(m, X0)
            walls[m].append(w)
    load1 = _load()
    ref, single = [], []
    for i in range(min(a.check, a.n)):
        s0 = time.perf_counter()
        r = simulate(ac, X0[i], u, (0.0, a.t_end),
                     options=SimulationOptions(rtol=1e-9, atol=1e-10, sample_rate=None))
        single.append(time.perf_counter() - s0)
        ref.append((i, r.x[-1] if r.status == 0 else None))

    def error(m):
        e = [float(np.max(np.abs(x - last[m].x_final[i]))) for i, x in ref
             if x is not None and last[m].status[i] == 0]
        return (max(e), float(np.median(e)), len(e)) if e else (float("nan"), float("nan"), 0)

    print("## Batch simulation (f4bif.simulate.integrate_batch)\n")
    print(f"{a.n} initial conditions x {a.t_end:g} s, a step per trajectory, rtol = {a.rtol:g}, "
          f"atol = {a.rtol / 100:g} (rk4: dt = {a.dt:g} s), one core; {a.pairs} timed runs of each method, "
          f"side by side. Load average {load0} before, {load1} after the timed runs (the machine is shared).\n")
    print("| method | trajectories/s (best / median) | steps, evaluations of f (the trajectory that needed "
          "the most) | stopped at the table range | max (median) state error vs DOP853 rtol 1e-9 |")
    print("| --- | --- | --- | --- | --- |")
    for m in methods:
        w = np.array(walls[m])
        emax, emed, ne = error(m)
        print(f"| {NAMES[m]} (`{m}`) | {a.n / w.min():.0f} / {a.n / np.median(w):.0f} | {last[m].n_steps}, "
              f"{last[m].n_rhs} | {int(np.sum(last[m].status != 0))} | {emax:.2e} ({emed:.1e}), "
              f"{ne} trajectories |")
    if single:
        print(f"\nOne scipy DOP853 run (rtol 1e-9) of one trajectory: {np.mean(single):.2f} s.")
    best = a.n / min(walls[a.method])
    emax = error(a.method)[0]
    if len(methods) == 2:
        ratios = np.array(walls[a.baseline]) / np.array(walls[a.method])
        print(f"\nSpeed-up of `{a.method}` over `{a.baseline}` (wall-time ratio of each pair): "
              f"min {ratios.min():.2f}, median {np.median(ratios):.2f}.")
    print(f"\n| goal: batch simulation, 60 s F-4 flights at rtol 1e-6, one core | {best:.0f} trajectories/s "
          f"(`{a.method}`, best of {a.pairs}, load {load1.split(',')[0]}; max state error {emax:.1e} vs DOP853 "
          f"rtol 1e-9) | >= 1000 | {'met' if best >= 1000 and a.t_end >= 60 and a.rtol >= 1e-6 else 'MISSED'} |")


if __name__ == "__main__":
    main()
