"""Kernel groups compiled ahead of the runs that use them (`python -m f4bif.figures` with numba's cache empty).

`compile_group(name)` compiles one group's numba kernels -- or loads them from numba's on-disk cache --
for the argument types the runs use, by running a small representative problem through the same engine
code, and returns the seconds it took. Its kernels are then in the cache for every later process.

    periodic   the collocation kernels of `f4bif.periodic.kernels` (Newton and chord iterations,
               condensation, Floquet multipliers, mesh adaptation): a few orbits of the Hopf normal form
               x' = mu x - y - x r^2, y' = x + mu y - y r^2 from its Hopf point mu = 0, so that no kernel
               of an aircraft model is compiled with them.
    simulate   the F-4's compiled closed loop (`f4bif.simulate.compiled`) and the batch integrator's
               DOPRI5 kernel over it: a twentieth of a second of flight from a wings-level state, alone
               (`simulate`) and as a batch of two (`simulate_batch`). These runs evaluate the model's own
               kernels (point and batch f, Jacobian) too, so they compile or load those as well: the
               figure driver starts this group once its first module, which compiles them, has finished.
               Where the ahead-of-time module of `f4bif.model.aot` is built, these kernels come from it,
               and the group only loads that module.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from f4bif.continuation.system import ODESystem
from f4bif.model import Aircraft
from f4bif.periodic import HopfStart, PeriodicOptions, continue_periodic
from f4bif.simulate.integrate import control_names, simulate
from f4bif.simulate.integrate_batch import BatchOptions, simulate_batch
from f4bif.units import DEG


def _hopf_normal_form() -> ODESystem:
    def f(x, p):
        x = np.asarray(x)
        mu = p[..., 0]
        r2 = x[..., 0] ** 2 + x[..., 1] ** 2
        return np.stack([mu * x[..., 0] - x[..., 1] - x[..., 0] * r2,
                         x[..., 0] + mu * x[..., 1] - x[..., 1] * r2], axis=-1)
    return ODESystem(f, 2, 1, par_names=("mu",))


def compile_periodic() -> None:
    """A few orbits of the Hopf normal form: every step takes the Newton and chord iterations, the
    Floquet multipliers and (every second step) a mesh adaptation, as an aircraft's cycle family does."""
    opts = PeriodicOptions(ntst=8, ncol=4, ds=0.05, ds_max=0.1, max_steps=4, adapt_mesh=2, p_max=1.0,
                           check_jacobian=False)
    continue_periodic(_hopf_normal_form(), HopfStart(x=np.zeros(2), par=np.zeros(1), omega=1.0), "mu",
                      opts)


def compile_simulate() -> None:
    """A twentieth of a second of the F-4 (order 8, constant controls) from wings-level flight at alpha
    15 deg, alone and as a batch of two (DOPRI5)."""
    ac = Aircraft.from_config(order=8)
    level = {"delta_stab": -5 * DEG, "thrust": 60e3}
    controls = np.array([level.get(name, 0.0) for name in control_names(ac)])
    x0 = ac.default_state(alpha=15 * DEG)
    simulate(ac, x0, controls, (0.0, 0.05))
    simulate_batch(ac, np.stack([x0, x0]), controls, (0.0, 0.05), options=BatchOptions(method="dopri5"))


GROUPS: dict[str, Callable[[], None]] = {"periodic": compile_periodic, "simulate": compile_simulate}


def compile_group(name: str) -> float:
    """Compile (or load from numba's cache) the kernels of group `name` (see `GROUPS`) -> seconds taken."""
    t0 = time.perf_counter()
    GROUPS[name]()
    return time.perf_counter() - t0
