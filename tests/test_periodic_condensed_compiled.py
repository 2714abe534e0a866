"""The compiled condensation of the collocation system (`condensed.CompiledCondensedLU`) against the reference
path (`CondensedLU` on the numpy blocks, SuperLU on the condensed matrix): solutions, determinants, transfer
matrices, and whole families of orbits with their multipliers."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import splu
from support.periodic_problems import hopf_with_stable_modes, torus_problem

from f4bif.periodic import HopfStart, PeriodicOptions, continue_periodic, kernels
from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.collocation import Collocation, Mesh
from f4bif.periodic.condensed import CompiledCondensedLU, CondensedLU

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")


@pytest.mark.parametrize("ntst, ncol, scale", [(7, 3, 1.0), (31, 4, 1.0), (12, 5, 30.0)])
def test_compiled_condensation_matches_the_reference(ntst, ncol, scale):
    rng = np.random.default_rng(ntst)
    t = np.sort(np.concatenate([[0.0, 1.0], rng.random(ntst - 1)]))
    col = Collocation(BatchedRHS(hopf_with_stable_modes()), Mesh(t, ncol), 0)
    U = scale * rng.standard_normal((col.mesh.n_nodes, 8))        # large states: pivoting across the panels
    y = col.join(U, 1.3, 0.5)
    par = np.array([0.5])
    _, blk, cT, cp, g = col.linearise(y, par, 0.7 * U)
    ucol, _ = col.at_points(U)
    _, A, _ = col.rhs.f_jac(ucol.reshape(-1, 8), par, 0)
    arc = rng.standard_normal(col.size)
    nc = col.n_colloc
    rhs = rng.standard_normal(col.size)
    ref = CondensedLU(blk, cT, cp, g, arc, rc=rhs[:nc])
    new = CompiledCondensedLU(col.D, col.L, col.mesh.h, 1.3, A.reshape(ntst, ncol, 8, 8), cT, cp, g, arc,
                              rc=rhs[:nc])
    full = sp.vstack([col.sparse_jacobian(blk, cT, cp, g), sp.csr_matrix(arc[None, :])], format="csc")
    x_ref = splu(full).solve(rhs)
    e = np.zeros(col.size)
    e[-1] = 1.0
    for b in (rhs, e, rng.standard_normal(col.size)):            # the factorisation's rhs, the tangent's, another
        x_ref = splu(full).solve(b)
        tol = 1e-11 * np.abs(x_ref).max()
        np.testing.assert_allclose(new.solve(b), x_ref, rtol=0, atol=tol)
        np.testing.assert_allclose(new.solve(b), ref.solve(b), rtol=0, atol=tol)
    np.testing.assert_allclose(new.transfer, ref.transfer, rtol=0, atol=1e-12 * np.abs(ref.transfer).max())
    s_new, l_new = new.slogdet()
    s_ref, l_ref = ref.slogdet()
    assert s_new == s_ref
    assert l_new == pytest.approx(l_ref, rel=1e-12)
    # the arclength row negated: the determinant changes sign, not magnitude
    neg = CompiledCondensedLU(col.D, col.L, col.mesh.h, 1.3, A.reshape(ntst, ncol, 8, 8), cT, cp, g, -arc)
    assert neg.slogdet()[0] == -s_new
    assert neg.slogdet()[1] == pytest.approx(l_new, rel=1e-12)


def _families(system, start, opts, monkeypatch):
    fam = continue_periodic(system, start, "mu", opts)
    monkeypatch.setattr(kernels, "AVAILABLE", False)              # numpy blocks, SuperLU, numpy evaluation
    ref = continue_periodic(system, start, "mu", opts)
    monkeypatch.setattr(kernels, "AVAILABLE", True)
    return fam, ref


@pytest.mark.parametrize("which", ["stable_modes", "torus"])
def test_compiled_path_gives_the_same_family(which, monkeypatch):
    if which == "torus":
        system, start = torus_problem(), HopfStart(np.zeros(4), np.array([0.0]))
        opts = PeriodicOptions(ntst=40, ncol=4, ds=0.05, ds_max=0.2, max_steps=60, p_max=1.5, newton_tol=1e-11)
    else:
        system, start = hopf_with_stable_modes(8, 5.5), HopfStart(np.zeros(8), np.array([0.0]))
        opts = PeriodicOptions(ntst=30, ncol=4, ds=0.05, ds_max=0.2, max_steps=25, p_max=10.0, newton_tol=1e-11)
    # Newton converged far below the compared 1e-10 (at the default 1e-9 the two paths stop at different
    # iterates within that tolerance)
    fam, ref = _families(system, start, opts, monkeypatch)
    assert fam.n_points == ref.n_points
    np.testing.assert_allclose(fam.parameter, ref.parameter, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fam.period, ref.period, rtol=1e-10, atol=0)
    np.testing.assert_allclose(fam.multipliers, ref.multipliers, rtol=0, atol=1e-10)
    # node values to 2e-9 of their size: the adapted meshes (from the third step on) differ by ~1e-10 in
    # their node times, and the nodes' values with them (measured: up to 5e-10 on the torus problem)
    np.testing.assert_allclose(fam.profiles, ref.profiles, rtol=0, atol=2e-9 * np.abs(ref.profiles).max())
    np.testing.assert_allclose(fam.state_max, ref.state_max, rtol=0, atol=1e-10 * np.abs(ref.state_max).max())
    assert [sp.type for sp in fam.special_points] == [sp.type for sp in ref.special_points]
    for a, b in zip(fam.special_points, ref.special_points):
        assert a.parameter["mu"] == pytest.approx(b.parameter["mu"], abs=1e-10)
    if which == "torus":
        assert any(sp.type.value == "NS" for sp in fam.special_points)


def test_compiled_newton_of_a_compiled_system_gives_the_same_cycles(monkeypatch):
    """Lorenz cycles from the Hopf point on C+ (a `compiled_system`): the whole Newton loop compiled
    (`kernels._newton`) against the Python loop on the numpy reference path."""
    from support.auto_problems import LORENZ
    from support.compiled_problems import FUNCTIONS

    from f4bif.continuation.compiled_system import compiled_system
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.continuation.options import ContinuationOptions

    system = compiled_system(FUNCTIONS["lorenz"][0], LORENZ.n, len(LORENZ.par0), state_names=LORENZ.state_names,
                             par_names=LORENZ.par_names)
    x0, p0 = LORENZ.seeds[0]
    eq = continue_equilibrium(system, x0, p0, LORENZ.free,
                              ContinuationOptions(ds=0.05, ds_max=0.5, max_steps=400, p_min=10.0 - 1e-9, p_max=30.0,
                                                  newton_tol=1e-10), directions=(+1,))
    hb = [sp for sp in eq.special_points if sp.type.value == "HB"][0]
    # newton_tol 1e-10: near the rounding level of this problem (states ~10), where the two paths' rounding
    # decides how many iterations the first step from the Hopf point takes (at 1e-11: 9 against 3)
    opts = PeriodicOptions(ntst=20, ncol=4, ds=0.05, ds_max=0.5, max_steps=30, p_min=5.0, p_max=30.0,
                           newton_tol=1e-10, check_jacobian=False)
    fam = continue_periodic(system, hb, LORENZ.free, opts, par=p0)
    monkeypatch.setattr(kernels, "AVAILABLE", False)
    ref = continue_periodic(system, hb, LORENZ.free, opts, par=p0)
    assert fam.n_points == ref.n_points == 31
    assert fam.options["newton_iterations"] == ref.options["newton_iterations"]
    np.testing.assert_allclose(fam.parameter, ref.parameter, rtol=1e-10, atol=0)
    np.testing.assert_allclose(fam.period, ref.period, rtol=1e-10, atol=0)
    np.testing.assert_allclose(fam.multipliers, ref.multipliers, rtol=0, atol=1e-8 * np.abs(ref.multipliers).max())
    np.testing.assert_allclose(fam.profiles, ref.profiles, rtol=0, atol=2e-9 * np.abs(ref.profiles).max())
