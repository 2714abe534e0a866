"""Periodic-orbit continuation on problems with analytic answers: amplitude, period, multipliers, LPC, NS."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.results import PointStatus, PointType
from f4bif.periodic import HopfStart, PeriodicOptions, continue_periodic
from f4bif.periodic.collocation import Mesh, reference_basis
from f4bif.periodic.mesh import adapted_mesh, remesh
from support.periodic_problems import OMEGA, SQ2, hopf_normal_form, quintic_hopf, torus_problem


def test_reference_basis_is_exact_for_polynomials():
    z, w, L, D, node_w, dn = reference_basis(4)
    tau = np.arange(5) / 4
    g = tau ** 4 - 2 * tau ** 3 + tau
    np.testing.assert_allclose(L @ g, z ** 4 - 2 * z ** 3 + z, rtol=0, atol=1e-13)
    np.testing.assert_allclose(D @ g, 4 * z ** 3 - 6 * z ** 2 + 1, rtol=0, atol=1e-12)
    assert node_w.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.dot(dn, g) == pytest.approx(24.0, rel=1e-12)      # 4th derivative of tau^4


@pytest.fixture(scope="module")
def hopf_branch():
    opts = PeriodicOptions(ntst=20, ncol=4, ds=0.05, ds_max=0.2, max_steps=40, p_max=1.0)
    return continue_periodic(hopf_normal_form(), HopfStart(np.zeros(2), np.array([0.0])), "mu", opts)


def test_hopf_normal_form_amplitude_period_multipliers(hopf_branch):
    b = hopf_branch
    assert b.n_points > 8 and "parameter left" in b.stop_reason
    mu = b.parameter
    assert mu[-1] == pytest.approx(1.0, abs=1e-7)                 # the branch ends on p_max
    r = 0.5 * (b.state_max[:, 0] - b.state_min[:, 0])
    np.testing.assert_allclose(r, np.sqrt(np.maximum(mu, 0)), rtol=0, atol=1e-6)
    np.testing.assert_allclose(b.period, 2 * np.pi / OMEGA, rtol=1e-9)
    assert np.max(b.trivial_multiplier_error) < 1e-6
    # non-trivial multiplier exp(-2 mu T)
    np.testing.assert_allclose(np.abs(b.multipliers[1:, 1]), np.exp(-2 * mu[1:] * 2 * np.pi / OMEGA),
                               rtol=1e-6, atol=1e-9)
    assert b.stable[1:].all()
    assert b.special_points == []
    # profiles lie on the circle
    rad = np.hypot(b.profiles[-1, :, 0], b.profiles[-1, :, 1])
    np.testing.assert_allclose(rad, np.sqrt(mu[-1]), rtol=1e-6)


def test_fold_of_cycles_located_at_quarter():
    opts = PeriodicOptions(ntst=20, ds=0.05, ds_max=0.2, max_steps=40, p_max=0.5)
    b = continue_periodic(quintic_hopf(), HopfStart(np.zeros(2), np.array([0.0])), "mu", opts)
    lpc = [s for s in b.special_points if s.type == PointType.LPC]
    assert len(lpc) == 1 and len(b.special_points) == 1
    s = lpc[0]
    assert s.status == PointStatus.LOCATED
    assert s.parameter["mu"] == pytest.approx(-0.25, abs=1e-6)
    assert 0.5 * (s.data["state_max"][0] - s.data["state_min"][0]) == pytest.approx(np.sqrt(0.5), abs=1e-4)
    # at a fold of cycles a second multiplier reaches +1
    assert abs(s.data["multipliers"][1] - 1.0) < 1e-3
    # unstable small cycles (subcritical), stable large ones beyond the fold
    assert not b.stable[1:s.index + 1].any() and b.stable[s.index + 2:].all()


def test_torus_bifurcation_located_with_angle():
    opts = PeriodicOptions(ntst=20, ds=0.05, ds_max=0.2, max_steps=40, p_max=1.5)
    b = continue_periodic(torus_problem(), HopfStart(np.zeros(4), np.array([0.0])), "mu", opts)
    ns = [s for s in b.special_points if s.type == PointType.NS]
    assert len(ns) == 1
    s = ns[0]
    assert s.status == PointStatus.LOCATED
    assert s.parameter["mu"] == pytest.approx(1.0, abs=1e-6)
    assert s.data["ns_angle"] == pytest.approx(2 * np.pi * (SQ2 - 1), abs=1e-6)
    assert b.stable[b.parameter < 0.99].sum() >= 3
    assert not b.stable[b.parameter > 1.01].any()


def test_adapted_mesh_concentrates_where_derivatives_are_large():
    mesh = Mesh(np.linspace(0, 1, 41), 4)
    t = mesh.node_times()
    U = np.stack([np.exp(np.cos(2 * np.pi * t) * 3), np.sin(2 * np.pi * t)], axis=1)
    new = adapted_mesh(mesh, U)
    h = new.h
    assert h.min() < 0.7 / 40 and h.max() > 1.3 / 40     # non-uniform
    U2 = remesh(mesh, U, new)
    tt = new.node_times()
    np.testing.assert_allclose(U2[:, 1], np.sin(2 * np.pi * tt), atol=1e-6)


def test_bad_input_raises():
    with pytest.raises(ValueError, match="ntst"):
        PeriodicOptions(ntst=1)
    with pytest.raises(ValueError, match="ds_max"):
        PeriodicOptions(ds=1.0, ds_max=0.5)
    with pytest.raises(ValueError, match="detect"):
        PeriodicOptions(detect={"HB"})
    with pytest.raises(ValueError, match="unknown key"):
        PeriodicOptions.from_dict({"nstt": 3})
    with pytest.raises(KeyError, match="nu"):
        continue_periodic(hopf_normal_form(), HopfStart(np.zeros(2), np.array([0.0])), "nu")


def test_condensed_solve_matches_sparse_lu():
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    from f4bif.periodic.batched_rhs import BatchedRHS
    from f4bif.periodic.collocation import Collocation
    from f4bif.periodic.condensed import CondensedLU
    from support.periodic_problems import hopf_with_stable_modes

    rng = np.random.default_rng(1)
    t = np.sort(np.concatenate([[0.0, 1.0], rng.random(29)]))
    col = Collocation(BatchedRHS(hopf_with_stable_modes()), Mesh(t, 4), 0)
    U = rng.random((col.mesh.n_nodes, 8))
    y = col.join(U, 1.3, 0.5)
    r, blk, cT, cp, g = col.linearise(y, np.array([0.5]), 0.7 * U)
    arc = rng.random(col.size)
    full = sp.vstack([col.sparse_jacobian(blk, cT, cp, g), sp.csr_matrix(arc[None, :])], format="csc")
    rhs = rng.random(col.size)
    x_ref = splu(full).solve(rhs)
    x = CondensedLU(blk, cT, cp, g, arc).solve(rhs)
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-11 * np.abs(x_ref).max())
    nc = col.n_colloc
    lu = CondensedLU(blk, cT, cp, g, arc, rc=rhs[:nc])          # right-hand side solved with the factors
    np.testing.assert_allclose(lu.solve(rhs), x_ref, rtol=0, atol=1e-11 * np.abs(x_ref).max())
    e = np.zeros(col.size)
    e[-1] = 1.0                                                 # the tangent's right-hand side
    t_ref = splu(full).solve(e)
    np.testing.assert_allclose(lu.solve(e), t_ref, rtol=0, atol=1e-11 * np.abs(t_ref).max())


def test_point_by_point_model_gives_the_same_family(hopf_branch):
    from f4bif.continuation.system import ODESystem

    def f_scalar(x, p):          # indexes x[0], x[1]: not batch-capable, so evaluated per point
        r2 = x[0] ** 2 + x[1] ** 2
        return np.array([p[0] * x[0] - OMEGA * x[1] - x[0] * r2, OMEGA * x[0] + p[0] * x[1] - x[1] * r2])

    opts = PeriodicOptions(ntst=20, ncol=4, ds=0.05, ds_max=0.2, max_steps=40, p_max=1.0)
    b = continue_periodic(ODESystem(f_scalar, 2, 1, par_names=("mu",)), HopfStart(np.zeros(2), np.array([0.0])),
                          "mu", opts)
    assert b.n_points == hopf_branch.n_points
    np.testing.assert_allclose(b.parameter, hopf_branch.parameter, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.state_max, hopf_branch.state_max, rtol=0, atol=1e-12)


def test_hopf_start_shape_is_checked():
    with pytest.raises(ValueError, match="shape"):
        continue_periodic(hopf_normal_form(), HopfStart(np.zeros(3), np.array([0.0])), "mu")
    with pytest.raises(ValueError, match="npar"):
        continue_periodic(hopf_normal_form(), HopfStart(np.zeros(2), np.array([0.0, 1.0])), "mu")


def test_test_functions_change_sign_at_crossings_without_overflow():
    from f4bif.periodic.detect import psi_ns, psi_pd

    big = [1.0, 1e12, 3e11, 1e10, 5e9, 2e9, 1e9]                  # strongly unstable multipliers
    for r in (0.99, 1.01):
        mu = np.array(big + [r * np.exp(0.7j), r * np.exp(-0.7j)])
        assert np.isfinite(psi_ns(mu))
    lo = psi_ns(np.array(big + [0.99 * np.exp(0.7j), 0.99 * np.exp(-0.7j)]))
    hi = psi_ns(np.array(big + [1.01 * np.exp(0.7j), 1.01 * np.exp(-0.7j)]))
    assert lo * hi < 0
    assert psi_pd(np.array(big + [-0.99])) * psi_pd(np.array(big + [-1.01])) < 0


def test_collocation_jacobian_matches_finite_differences_of_the_residual():
    from f4bif.periodic.batched_rhs import BatchedRHS
    from f4bif.periodic.collocation import Collocation
    from support.periodic_problems import torus_problem

    rng = np.random.default_rng(3)
    t = np.sort(np.concatenate([[0.0, 1.0], rng.random(7)]))
    col = Collocation(BatchedRHS(torus_problem()), Mesh(t, 3), 0)
    U = rng.normal(size=(col.mesh.n_nodes, 4))
    Uref = rng.normal(size=U.shape)
    y = col.join(U, 2.1, 0.4)
    par0 = np.array([0.0])
    r, J, _ = col.jacobian(y, par0, Uref)
    np.testing.assert_allclose(r, col.residual(y, par0, Uref), rtol=0, atol=1e-13)
    J = J.toarray()
    h = 1e-6
    for j in rng.choice(col.size, 25, replace=False).tolist() + [col.size - 2, col.size - 1]:
        e = np.zeros(col.size)
        e[j] = h
        fd = (col.residual(y + e, par0, Uref) - col.residual(y - e, par0, Uref)) / (2 * h)
        np.testing.assert_allclose(J[:, j], fd, rtol=0, atol=1e-6 * max(1.0, np.abs(fd).max()))


def test_user_points_are_orbits_at_exactly_those_parameter_values():
    opts = PeriodicOptions(ntst=20, ds=0.05, ds_max=0.2, max_steps=40, p_max=0.5,
                           user_points=(-0.1, -0.2, 0.3))
    b = continue_periodic(quintic_hopf(), HopfStart(np.zeros(2), np.array([0.0])), "mu", opts)
    idx = b.options["user_point_indices"]
    vals = b.parameter[idx]
    # -0.1 and -0.2 are met twice (before and after the fold at -1/4), 0.3 once
    assert sorted(np.round(vals, 12).tolist()) == [-0.2, -0.2, -0.1, -0.1, 0.3]
    for k in idx:         # on the analytic family: mu = r^4 - r^2
        r = 0.5 * (b.state_max[k, 0] - b.state_min[k, 0])
        assert b.parameter[k] == pytest.approx(r ** 4 - r ** 2, abs=1e-7)
    lpc = [s for s in b.special_points if s.type == PointType.LPC][0]
    assert b.parameter[lpc.index] >= lpc.parameter["mu"] - 1e-12       # index: the orbit just before it
    assert np.all(np.diff(b.arclength) > 0)
