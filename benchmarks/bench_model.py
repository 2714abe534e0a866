"""Timings of the aircraft model: one f evaluation, one exact Jacobian, a batch of 10^4 states (prints figures)."""

from __future__ import annotations

import sys
import time

import numpy as np

from f4bif.model import Aircraft

DEG = np.pi / 180


def best_of(fun, repeat: int, number: int) -> float:
    """Best mean time of `number` calls over `repeat` rounds, in seconds."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fun()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def main(argv: list[str]) -> None:
    kinds = argv or ["cubic"]
    rng = np.random.default_rng(0)
    for kind in kinds:
        for order in (8, 10):
            ac = Aircraft.from_config(order=order, interpolation=kind)
            x = ac.default_state(15 * DEG)
            x[0], x[2], x[4] = 0.1, -0.05, 2 * DEG
            u = ac.controls({"delta_stab": -8 * DEG})
            t_f = best_of(lambda: ac.f(x, u), 5, 200)
            t_j = best_of(lambda: ac.jac_x(x, u), 5, 200)
            t_ju = best_of(lambda: ac.jac_u(x, u), 5, 200)
            X = np.tile(x, (10_000, 1))
            X[:, 3] = rng.uniform(-80, 100, 10_000) * DEG
            X[:, 4] = rng.uniform(-25, 25, 10_000) * DEG
            t_b = best_of(lambda: ac.f(X, u), 3, 3)
            t_bj = best_of(lambda: ac.jac_x(X[:1000], u), 3, 1)
            print(f"{kind:6s} order {order:2d}: f {t_f * 1e6:7.1f} us | jac_x {t_j * 1e6:7.1f} us | "
                  f"jac_u {t_ju * 1e6:7.1f} us | f on 10^4 states {t_b * 1e3:6.2f} ms "
                  f"({t_b / 1e4 * 1e9:5.0f} ns/state) | jac_x on 10^3 states {t_bj * 1e3:6.1f} ms")


if __name__ == "__main__":
    main(sys.argv[1:])
