"""Eigen data along branches: ordering by continuity, figure-4 indicators, exact sensitivities vs finite differences."""

import numpy as np
import pytest

from f4bif.continuation.eigen import (eig_normalised, eigen_sensitivities, figure4_indicators,
                                      left_eigenvectors, track_eigen)
from f4bif.continuation.equilibria import continue_equilibrium, newton_fixed_par
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem


def coupled(x, p):
    return np.array([-x[0] + p[0] * x[1] + 0.2 * x[0] * x[2] + p[1] + 0.1 * np.sin(x[1]),
                     -p[0] * x[0] - 0.5 * x[1] + 0.1 * x[0] ** 2 + 0.05 * p[1] * x[2],
                     -(1 + p[1] ** 2) * x[2] + x[0] * x[1] + 0.3 * p[0]])


SYS = ODESystem(coupled, 3, 2, par_names=("a", "b"))


def eq_at(par, x_guess):
    ok, x = newton_fixed_par(SYS, x_guess, np.asarray(par, float), 1e-13, 50)
    assert ok
    return x


def match(w_ref, w):
    return np.array([w[np.argmin(np.abs(w - l))] for l in w_ref])


def test_sensitivities_match_finite_differences():
    par = np.array([1.3, 0.4])
    x = eq_at(par, np.zeros(3))
    A = SYS.dfdx(x, par)
    w, V = eig_normalised(A)
    assert np.iscomplexobj(w) and np.any(np.abs(w.imag) > 0.1)    # a complex pair is included
    total, partial = eigen_sensitivities(SYS, x, par, V, A)
    h = 1e-5
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        # total: the equilibrium re-solved at par +- h
        wp = match(w, np.linalg.eigvals(SYS.dfdx(eq_at(par + e, x), par + e)))
        wm = match(w, np.linalg.eigvals(SYS.dfdx(eq_at(par - e, x), par - e)))
        fd_total = (wp - wm) / (2 * h)
        # partial: state held fixed
        wp = match(w, np.linalg.eigvals(SYS.dfdx(x, par + e)))
        wm = match(w, np.linalg.eigvals(SYS.dfdx(x, par - e)))
        fd_partial = (wp - wm) / (2 * h)
        assert np.allclose(total[:, j], fd_total, rtol=1e-6, atol=1e-8)
        assert np.allclose(partial[:, j], fd_partial, rtol=1e-6, atol=1e-8)
        assert np.max(np.abs(total[:, j] - partial[:, j])) > 1e-3      # the equilibrium shift matters


def test_left_eigenvectors_biorthonormal():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(5, 5))
    w, V = eig_normalised(A)
    W = left_eigenvectors(V)
    assert np.allclose(W.conj().T @ V, np.eye(5), atol=1e-12)
    assert np.allclose(W.conj().T @ A, np.diag(w) @ W.conj().T, atol=1e-10)
    assert np.allclose(np.linalg.norm(V, axis=0), 1.0)


def test_ordering_follows_eigenvectors_through_a_crossing():
    # eigenvalues p (vector e1 + 0.1 e2) and -p (vector e2): sorting by value would swap them at p = 0 (not sampled: there A = 0)
    P = np.array([[1.0, 0.0], [0.1, 1.0]])
    mats = np.array([P @ np.diag([p, -p]) @ np.linalg.inv(P) for p in np.linspace(-1, 1, 40)])
    w, V = track_eigen(mats)
    ps = np.linspace(-1, 1, 40)
    col = 0 if abs(w[0, 0] - (-1)) < 1e-12 else 1
    assert np.allclose(w[:, col].real, ps, atol=1e-12)
    assert np.allclose(w[:, 1 - col].real, -ps, atol=1e-12)
    # eigenvector phases are continuous: consecutive overlaps real and near 1
    ov = np.einsum("kij,kij->kj", V[:-1].conj(), V[1:])
    assert np.all(ov.real > 0.999) and np.max(np.abs(ov.imag)) < 1e-12


def test_branch_eigen_data_and_figure4_indicators():
    o = ContinuationOptions(ds=0.05, ds_max=0.1, p_min=0.5, p_max=2.0, eigenvectors=True, sensitivities=True)
    b = continue_equilibrium(SYS, eq_at([1.0, 0.4], np.zeros(3)), [1.0, 0.4], "a", o)
    N = b.n_points
    assert b.eigenvectors.shape == (N, 3, 3) and b.sensitivities.shape == (N, 3, 2)
    assert b.sensitivity_names == ("a", "b")
    for k in (0, N // 2, N - 1):
        A = SYS.dfdx(b.states[k], np.array([b.parameter[k], 0.4]))
        assert np.allclose(A @ b.eigenvectors[k], b.eigenvectors[k] * b.eigenvalues[k], atol=1e-10)
    # columns vary continuously along the branch
    assert np.max(np.abs(np.diff(b.eigenvalues, axis=0))) < 0.2
    # along the branch, the total sensitivity to the free parameter is the derivative along the branch
    dl = np.gradient(b.eigenvalues, b.parameter, axis=0)
    k = N // 2
    assert np.allclose(b.sensitivities[k, :, 0], dl[k], rtol=1e-2, atol=1e-3)
    ind = figure4_indicators(b.eigenvalues)
    for key in ("lambda_real_min", "lambda_complex_re", "lambda_complex_im"):
        assert np.array_equal(b.extra[key], ind[key], equal_nan=True)
    ir, ic = b.extra["lambda_real_min_index"], b.extra["lambda_complex_index"]
    rows = np.arange(N)
    assert np.array_equal(b.eigenvalues[rows[ir >= 0], ir[ir >= 0]].real, b.extra["lambda_real_min"][ir >= 0])
    assert np.array_equal(b.eigenvalues[rows[ic >= 0], ic[ic >= 0]].imag, b.extra["lambda_complex_im"][ic >= 0])
    real = np.abs(b.eigenvalues.imag) < 1e-12
    for k in range(N):
        r = b.eigenvalues[k, real[k]].real
        if r.size:
            assert b.extra["lambda_real_min"][k] == r[np.argmin(np.abs(r))]
        c = b.eigenvalues[k, b.eigenvalues[k].imag > 1e-12]
        if c.size:
            assert b.extra["lambda_complex_re"][k] == c[np.argmin(np.abs(c.real))].real


def test_assignment_is_minimum_cost():
    """The assignment that orders eigenvalues along a branch has the least cost of all assignments (scipy's
    `linear_sum_assignment` as the oracle), including costs with ties and zeros."""
    from scipy.optimize import linear_sum_assignment

    from f4bif.continuation.eigen import _assignment

    rng = np.random.default_rng(3)
    for trial in range(400):
        n = int(rng.integers(1, 11))
        c = rng.uniform(0.0, 3.0, (n, n))
        if trial % 4 == 0:
            c = np.round(c)
        col = _assignment(c)
        r, ref = linear_sum_assignment(c)
        assert sorted(col.tolist()) == list(range(n))
        assert c[np.arange(n), col].sum() == pytest.approx(c[r, ref].sum(), abs=1e-12)
