"""Batch time histories: trajectories per second for 10^4 initial conditions over 60 s of flight (F-4 model).

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_batch_sim.py [--n 10000] [--t-end 60] [--dt 0.02]
     [--method dopri5|rk4] [--rtol 1e-6]
Initial conditions scatter around the trim at delta_stab = -6 deg (p, q, r, alpha, beta perturbed); the
controls are held. On the compiled aircraft Dormand-Prince runs each trajectory in compiled code
(`f4bif.simulate.compiled.dopri5_batch`). A few trajectories are re-run one by one with DOP853 (rtol 1e-9) to give the batch's
error. Prints a Markdown section.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from f4bif.model import Aircraft  # noqa: E402
from f4bif.simulate.integrate import SimulationOptions, simulate  # noqa: E402
from f4bif.simulate.integrate_batch import BatchOptions, simulate_batch  # noqa: E402
from f4bif.units import DEG  # noqa: E402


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--t-end", type=float, default=60.0)
    ap.add_argument("--dt", type=float, default=0.02)
    ap.add_argument("--method", choices=("rk4", "dopri5"), default="dopri5")
    ap.add_argument("--rtol", type=float, default=1e-6, help="dopri5 relative tolerance (atol = rtol/100)")
    ap.add_argument("--check", type=int, default=4, help="trajectories re-run with DOP853 for the error")
    a = ap.parse_args()
    ac = Aircraft.from_config(order=8)
    u = ac.controls({"delta_stab": -6 * DEG})
    x_trim = ac.trim(u, ac.default_state(alpha=12 * DEG))
    X0 = initial_conditions(ac, x_trim, a.n)
    t0 = time.perf_counter()
    res = simulate_batch(ac, X0, u, (0.0, a.t_end),
                         options=BatchOptions(method=a.method, dt=a.dt, rtol=a.rtol, atol=a.rtol / 100))
    wall = time.perf_counter() - t0
    errs, single = [], []
    for i in range(min(a.check, a.n)):
        if res.status[i] != 0:
            continue
        s0 = time.perf_counter()
        r = simulate(ac, X0[i], u, (0.0, a.t_end),
                     options=SimulationOptions(rtol=1e-9, atol=1e-10, sample_rate=None))
        single.append(time.perf_counter() - s0)
        if r.status == 0:
            errs.append(float(np.max(np.abs(r.x[-1] - res.x_final[i]))))
    n_stop = int(np.sum(res.status != 0))
    print("## Batch simulation (f4bif.simulate.integrate_batch)\n")
    how = (f"fixed-step RK4 dt = {a.dt:g} s" if a.method == "rk4" else
           f"Dormand-Prince 5(4), a step per trajectory, rtol = {a.rtol:g}, atol = {a.rtol / 100:g}")
    print(f"{a.n} initial conditions x {a.t_end:g} s, {how} "
          f"({res.n_steps} steps, {res.n_rhs} batched evaluations of f on ({a.n}, 8)), one core.\n")
    print("| quantity | value |\n| --- | --- |")
    print(f"| wall time | {wall:.1f} s |")
    print(f"| trajectories per second | {a.n / wall:.1f} |")
    print(f"| time per batched f evaluation | {1e3 * wall / max(res.n_rhs, 1):.2f} ms |")
    print(f"| trajectories stopped at the table range | {n_stop} |")
    if errs:
        print(f"| max state error vs DOP853 (rtol 1e-9), {len(errs)} trajectories | {max(errs):.2e} |")
        print(f"| one DOP853 run of the same trajectory | {np.mean(single):.2f} s "
              f"({1 / np.mean(single):.2f} trajectories per second) |")
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    print(f"\nLoad average at the end {load} (the machine is shared).\n")
    print(f"| goal: batch simulation, 60 s F-4 flights at rtol 1e-6, one core | {a.n / wall:.0f} trajectories/s "
          f"(max state error {max(errs) if errs else float('nan'):.1e} vs DOP853 rtol 1e-9) | >= 1000 | "
          f"{'met' if a.n / wall >= 1000 and a.t_end >= 60 and a.rtol >= 1e-6 else 'MISSED'} |")


if __name__ == "__main__":
    main()
