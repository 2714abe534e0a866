"""The compiled model (`f4bif.model.fast`) against the numpy reference path: f, both Jacobians, every order
and interpolation kind, batch and single, complex input, out-of-range errors, the fused continuation
Jacobian, the backend switch, and the batched eigen tracking of the continuation."""

import math

import numpy as np
import pytest

from f4bif.model import Aircraft, OutOfTableRange, fast
from f4bif.model.interp import KINDS

DEG = math.pi / 180
RTOL = 1e-13

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")


def random_states(ac, rng, n):
    cols = {"p": (-1, 1), "q": (-0.5, 0.5), "r": (-0.8, 0.8), "alpha": (-89 * DEG, 109 * DEG),
            "beta": (-29 * DEG, 29 * DEG), "V": (60, 250), "phi": (-1.2, 1.2), "theta": (-1.0, 1.0),
            "r_washout": (-0.5, 0.5), "delta_r_act": (-0.2, 0.2)}
    return np.stack([rng.uniform(*cols[s], n) for s in ac.state_names], axis=-1)


def pair(order, kind, tables):
    """The same aircraft on the compiled and on the numpy backend."""
    kw = dict(order=order, interpolation=kind, aero_tables=tables,
              fixed_states={"V": 131.0, "phi": 0.0, "theta": 0.05} if order in (5, 7) else None,
              sas={"yaw_rate_gain": 0.8} if order == 10 else None)
    fast_ac = Aircraft.from_config(**kw, backend="compiled")
    ref_ac = Aircraft.from_config(**kw, backend="numpy")
    assert fast_ac.compiled() is not None and ref_ac.compiled() is None
    return fast_ac, ref_ac


def close(got, ref, rtol=RTOL):
    """Agreement entry by entry to rtol relative, with a floor of rtol * 1e-3 times the largest entry of its
    row (for entries that cancel to nearly zero, e.g. a derivative that vanishes)."""
    got, ref = np.asarray(got), np.asarray(ref)
    assert got.shape == ref.shape
    floor = 1e-3 * np.max(np.abs(ref), axis=-1, keepdims=True) if ref.ndim else np.abs(ref)
    err = np.abs(got - ref)
    bound = rtol * np.maximum(np.abs(ref), floor)
    worst = np.unravel_index(np.argmax(err - bound), err.shape) if err.size else ()
    assert np.all(err <= bound), f"at {worst}: {got[worst]!r} vs {ref[worst]!r}"


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("order", [5, 7, 8, 10])
def test_compiled_matches_reference(tables, order, kind, random_controls):
    fa, ra = pair(order, kind, tables)
    rng = np.random.default_rng(100 * order + KINDS.index(kind))
    X, U = random_states(fa, rng, 7), random_controls(rng, 7)
    # batch
    close(fa.f(X, U), ra.f(X, U))
    close(fa.jac_x(X, U), ra.jac_x(X, U))
    close(fa.jac_u(X, U), ra.jac_u(X, U))
    # single states, and single equal to the batch rows bit for bit
    Fb, Jb = fa.f(X, U), fa.jac_x(X, U)
    for k in (0, 3):
        close(fa.f(X[k], U[k]), ra.f(X[k], U[k]))
        close(fa.jac_x(X[k], U[k]), ra.jac_x(X[k], U[k]))
        close(fa.jac_u(X[k], U[k]), ra.jac_u(X[k], U[k]))
        np.testing.assert_array_equal(fa.f(X[k], U[k]), Fb[k])
        np.testing.assert_array_equal(fa.jac_x(X[k], U[k]), Jb[k])
    # complex input (a complex step taken outside): real and imaginary parts
    h = 1e-30
    for j in (0, fa.state_names.index("alpha"), fa.n - 1):
        Xc = X.astype(complex)
        Xc[:, j] += 1j * h
        got, ref = fa.f(Xc, U), ra.f(Xc, U)
        assert got.dtype == complex
        close(got.real, ref.real)
        close(got.imag / h, ref.imag / h)
    Uc = U.astype(complex)
    Uc[:, 0] += 1j * h
    close(fa.f(X, Uc).imag / h, ra.f(X, Uc).imag / h)


def test_jacobian_is_the_complex_step_of_f(tables, random_controls):
    """The compiled Jacobian columns are exactly the complex steps of the compiled f."""
    fa, _ = pair(8, "cubic", tables)
    rng = np.random.default_rng(7)
    x, u = random_states(fa, rng, 1)[0], random_controls(rng, 1)[0]
    J = fa.jac_x(x, u)
    for j in range(fa.n):
        xc = x.astype(complex)
        xc[j] += 1e-30j
        np.testing.assert_array_equal(J[:, j], fa.f(xc, u).imag / 1e-30)


def test_broadcasting_and_shapes(tables, random_controls):
    fa, ra = pair(8, "cubic", tables)
    rng = np.random.default_rng(8)
    X, U = random_states(fa, rng, 6).reshape(2, 3, 8), random_controls(rng, 1)[0]
    assert fa.f(X, U).shape == (2, 3, 8) and fa.jac_x(X, U).shape == (2, 3, 8, 8)
    assert fa.jac_u(X, U).shape == (2, 3, 8, 5)
    close(fa.f(X, U), ra.f(X, U))
    assert fa.f(X[0, 0], np.tile(U, (4, 1))).shape == (4, 8)
    close(fa.jac_u(X[:, :1], U[None, None]), ra.jac_u(X[:, :1], U[None, None]))
    with pytest.raises(ValueError, match="components"):
        fa.f(X[..., :7], U)
    with pytest.raises(ValueError, match="controls"):
        fa.f(X, U[:4])
    # lists and integers are accepted like the numpy path
    close(fa.f(list(X[0, 0]), list(U)), ra.f(X[0, 0], U))


def test_out_of_range_raises_like_the_reference(tables):
    fa, ra = pair(8, "cubic", tables)
    x = fa.default_state(10 * DEG)
    u = fa.controls()
    X = np.tile(x, (4, 1))
    X[1, 4] = -31 * DEG       # a beta outside ...
    X[2, 3] = 111 * DEG       # ... and an alpha outside: alpha is named, as on the numpy path
    for fun in (fa.f, fa.jac_x, fa.jac_u):
        with pytest.raises(OutOfTableRange) as e:
            fun(X, u)
        assert e.value.variable == "alpha" and e.value.value == pytest.approx(111 * DEG)
    X[2, 3] = 0.0
    with pytest.raises(OutOfTableRange, match="beta = -31 deg"):
        fa.f(X, u)
    with pytest.raises(OutOfTableRange, match="beta"):
        fa.jac_x(X[1], u)
    X[3, 3] = np.nan
    with pytest.raises(OutOfTableRange):
        fa.f(X[3], u)
    # the ends of the tables are inside
    X[0, 3], X[0, 4] = 110 * DEG, 30 * DEG
    close(fa.f(X[0], u), ra.f(X[0], u))


def test_fused_continuation_jacobian(tables):
    """`as_system(...).dfdxp` on the compiled path: [f_x, f_p[:, cols]] with the scaled free control."""
    fa, ra = pair(8, "cubic", tables)
    sf = fa.as_system(free="delta_stab", controls={"delta_stab": -3 * DEG}, scale=4.0)
    sr = ra.as_system(free="delta_stab", controls={"delta_stab": -3 * DEG}, scale=4.0)
    rng = np.random.default_rng(9)
    x, par = random_states(fa, rng, 1)[0], np.array(sf.meta["par0"])
    for cols in ([0], [0, 4], []):
        close(sf.dfdxp(x, par, cols), sr.dfdxp(x, par, cols))
    close(sf.dfdp(x, par), sr.dfdp(x, par))
    close(sf.rhs(x, par), sr.rhs(x, par))


def test_backend_switch(tables, monkeypatch):
    ac = Aircraft.from_config(order=8, aero_tables=tables)
    assert ac.backend == "compiled"
    ac.backend = "numpy"
    assert ac.compiled() is None
    with pytest.raises(Exception, match="compiled"):
        ac.backend = "fortran"
    monkeypatch.setenv("F4BIF_MODEL_BACKEND", "numpy")
    assert Aircraft.from_config(order=8, aero_tables=tables).backend == "numpy"


def test_replaced_params_rebuild_the_kernel_data(tables):
    import dataclasses
    ac = Aircraft.from_config(order=8, aero_tables=tables)
    x, u = ac.default_state(12 * DEG), ac.controls({"delta_stab": -4 * DEG})
    f0 = ac.f(x, u)
    ac.params = dataclasses.replace(ac.params, mass=2 * ac.params.mass)
    ref = ac.f_reference(x, u)
    close(ac.f(x, u), ref)
    assert not np.allclose(f0, ref)


def test_subclass_with_its_own_rhs_keeps_the_numpy_path(tables):
    class Modified(Aircraft):
        def _f8(self, x8, u):
            return 2.0 * super()._f8(x8, u)

    base = Aircraft.from_config(order=8, aero_tables=tables)
    mod = Modified(base.params, 8)
    x, u = base.default_state(12 * DEG), base.controls({"delta_stab": -4 * DEG})
    assert mod.compiled() is None
    np.testing.assert_allclose(mod.f(x, u), 2.0 * base.f(x, u), rtol=1e-14)


def test_batched_eigen_tracking_equals_point_by_point():
    """track_eigen (batched overlaps, phase chain) against eig_normalised + match_order point after point."""
    from f4bif.continuation.eigen import eig_normalised, match_order, track_eigen
    rng = np.random.default_rng(11)
    B, C = rng.normal(size=(6, 6)), rng.normal(size=(6, 6))
    ts = np.linspace(0.15, 0.6, 80)           # no complex pair turns real here (that would be a tie)
    mats = np.array([B + t * C + 0.3 * np.sin(3 * t) * np.diag(np.arange(6)) for t in ts])
    W, VV = track_eigen(mats)
    w, V = eig_normalised(mats[0])
    order = np.lexsort((-w.imag, -w.real))
    w, V = w[order], V[:, order]
    for k in range(len(ts)):
        if k:
            w, V = match_order(w, V, *eig_normalised(mats[k]))
        np.testing.assert_allclose(W[k], w, rtol=0, atol=1e-13)
        np.testing.assert_allclose(VV[k], V, rtol=0, atol=1e-12)
