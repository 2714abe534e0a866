"""The scheduled system (paper §5 step 5): the original system with controls replaced by their schedules."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from f4bif.continuation.system import ODESystem

from .schedule import Schedule


def scheduled_system(system: ODESystem, schedules: Schedule | Sequence[Schedule]) -> ODESystem:
    """x' = f(x, par~) with par~ = par except scheduled controls, par~_k = S_k(x_i) where x_i ≥ start_k.

    Below a schedule's start the original system applies (its control keeps the value in `par`). The
    Jacobians are exact: f_x~ = f_x + f_{par_k} dS_k/dx_i e_i^T (dS/dx_i by complex step on the
    complex-safe interpolant), f_par~ = f_par with scheduled columns zeroed where the schedule acts.
    f itself stays complex-safe when the original is, so higher derivatives by complex step work too.
    """
    if isinstance(schedules, Schedule):
        schedules = [schedules]
    bound = [s.bind(system.state_names, system.par_names) for s in schedules]
    ks = [s.control_index for s in bound]
    if len(set(ks)) != len(ks):
        raise ValueError("two schedules drive the same control: "
                         f"{[s.control for s in bound]}")

    def tilde(x, par):
        out = np.asarray(par)
        for s in bound:
            out = s.apply(x, out)
        return out

    def f(x, par):
        return system.f(x, tilde(x, par))

    def jac_x(x, par):
        x = np.asarray(x, dtype=float)
        pt = tilde(x, np.asarray(par, dtype=float))
        J = np.array(system.dfdx(x, pt), dtype=float)
        fp = system.dfdp(x, pt)
        for s in bound:
            i, k = s.state_index, s.control_index
            if x[i] >= s.start:
                J[:, i] += fp[:, k] * s.derivative(x[i], float(np.asarray(par)[k]))
        return J

    def jac_p(x, par):
        x = np.asarray(x, dtype=float)
        par = np.asarray(par, dtype=float)
        pt = tilde(x, par)
        P = np.array(system.dfdp(x, pt), dtype=float)
        for s in bound:
            i, k = s.state_index, s.control_index
            if x[i] >= s.start:
                # d par~_k / d par_k: 1 - w over the blend, 0 where the schedule alone acts
                P[:, k] *= s.derivative_control(x[i], par[k])
        return P

    meta = {**system.meta, "schedules": [f"{s.control}({s.state})" for s in bound]}
    return ODESystem(f, system.n, system.npar, jac_x=jac_x, jac_p=jac_p,
                     state_names=tuple(system.state_names), par_names=tuple(system.par_names),
                     symmetry=system.symmetry, state_bounds=system.state_bounds, meta=meta,
                     display=system.display)
