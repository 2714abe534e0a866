"""The compiled corrector step of the aircraft (`fast.CompiledModel.point_functions`), one step per call or
several (`step.run`), gives the same branch, to the last bit, as the Python corrector on the same compiled
G and jac: with and without chord iterations, a parameter step scale, user points, the state bounds."""

import numpy as np
import pytest

import f4bif.continuation.equilibria as equilibria
from f4bif.continuation.options import ContinuationOptions
from f4bif.model import Aircraft
from f4bif.model import fast
from f4bif.units import DEG

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba not installed")


@pytest.mark.parametrize("order, chord, par_scale, users", [(8, True, 1.0, ()), (8, False, 0.3, ()),
                                                             (10, True, 0.3, (-5.0, -12.0))])
def test_compiled_step_same_branch(monkeypatch, order, chord, par_scale, users):
    ac = Aircraft.from_config(order=order)
    system = ac.as_system(free="delta_stab", controls={"delta_stab": -2.0 * DEG})
    x0 = ac.trim(ac.controls({"delta_stab": -2.0 * DEG}), ac.default_state(alpha=8 * DEG))
    par0 = system.meta["par0"]
    opts = ContinuationOptions(ds=0.01, ds_max=0.1, max_steps=400, p_min=-21 * DEG, p_max=9 * DEG, chord=chord,
                               par_scale=par_scale, user_points=tuple(v * DEG for v in users))
    assert equilibria.compiled_step(system, par0, 0) is not None
    compiled = equilibria.continue_equilibrium(system, x0, par0, "delta_stab", opts)
    step_only = equilibria.compiled_step

    def without_run(*a, **k):
        step = step_only(*a, **k)
        del step.run
        return step
    monkeypatch.setattr(equilibria, "compiled_step", without_run)
    stepwise = equilibria.continue_equilibrium(system, x0, par0, "delta_stab", opts)
    monkeypatch.setattr(equilibria, "compiled_step", lambda *a, **k: None)
    python = equilibria.continue_equilibrium(system, x0, par0, "delta_stab", opts)
    assert np.array_equal(stepwise.states, python.states) and stepwise.stop_reason == python.stop_reason
    assert compiled.n_points == python.n_points
    assert np.array_equal(compiled.states, python.states)
    assert np.array_equal(compiled.parameter, python.parameter)
    assert np.array_equal(compiled.extra["tangent"], python.extra["tangent"])
    assert compiled.stop_reason == python.stop_reason
    assert [(sp.type, sp.parameter) for sp in compiled.special_points] == \
        [(sp.type, sp.parameter) for sp in python.special_points]


def test_compiled_damped_newton_same_solutions(monkeypatch):
    import f4bif.continuation.discovery as discovery
    ac = Aircraft.from_config(order=8)
    system = ac.as_system(free="delta_stab", controls={"delta_stab": -2.0 * DEG})
    par = np.array(system.meta["par0"], float)
    xt = ac.trim(par, ac.default_state(alpha=8 * DEG))
    rng = np.random.default_rng(1)
    seeds = xt + rng.normal(0, 0.05, (24, xt.size)) * np.maximum(1, np.abs(xt))
    lo, hi = xt - 2 * np.maximum(1, np.abs(xt)), xt + 2 * np.maximum(1, np.abs(xt))
    args = [(x, (lo, hi) if k % 2 else (None, None)) for k, x in enumerate(seeds)]
    compiled = [discovery.damped_newton(system, x, par, 1e-10, 30, *b) for x, b in args]
    monkeypatch.setattr(discovery, "compiled_step", lambda *a, **k: None)
    python = [discovery.damped_newton(system, x, par, 1e-10, 30, *b) for x, b in args]
    assert sum(x is not None for x in python) >= 6
    for a, b in zip(compiled, python):
        assert (a is None and b is None) or np.array_equal(a, b)
