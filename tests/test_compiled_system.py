"""Compiled user systems (`f4bif/continuation/compiled_system.py`): the same branches, special points and
Jacobians as the Python `ODESystem`, and the AUTO-07p cross-checks pass for them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from f4bif.continuation.compiled_system import CompiledSystem, compiled_system, system_from_expressions
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.auto07p.runner import auto_available
from support.auto_problems import AB, LORENZ, ROSSLER
from support.compiled_problems import EXPRESSIONS, FUNCTIONS, JACOBIANS
from support.compiled_problems import ab as _ab

sympy = pytest.importorskip("sympy")


_BUILT: dict = {}


def built(kind: str, name: str) -> CompiledSystem:
    """The compiled or SymPy ('sympy') system of a standard problem, built once per session: 'njit' the
    `compiled_system` of f (second derivatives from its SymPy trace), 'cd' the same with `trace=False`
    (central differences), 'jac' with the hand-written Jacobian."""
    key = (kind, name)
    if key not in _BUILT:
        if kind in ("njit", "cd", "jac"):
            f, pb = FUNCTIONS[name]
            _BUILT[key] = compiled_system(f, pb.n, len(pb.par0), state_names=pb.state_names, par_names=pb.par_names,
                                          jac=JACOBIANS[name] if kind == "jac" else None, trace=kind != "cd")
        else:
            exprs, pb = EXPRESSIONS[name]
            _BUILT[key] = system_from_expressions(exprs, pb.state_names, pb.par_names)
    return _BUILT[key]


class Compiled:
    """A standard problem whose `system()` is a compiled one (everything else the problem's own)."""

    def __init__(self, pb, system):
        self._pb, self._system = pb, system

    def system(self):
        return self._system

    def __getattr__(self, name):
        return getattr(self._pb, name)


def _points(system, pb):
    lo, hi = pb.window
    opts = ContinuationOptions(ds=0.01, ds_min=1e-7, ds_max=0.05, max_steps=2000, p_min=lo, p_max=hi,
                               newton_tol=1e-11, locate_tol=1e-10)
    out = []
    for x0, p0 in pb.start_points():
        br = continue_equilibrium(system, x0, p0, pb.free, opts)
        out.append((br, [(sp.type.value, next(iter(sp.parameter.values())), sp.state) for sp in br.special_points]))
    return out


@pytest.mark.parametrize("kind, name", [("njit", "ab"), ("sympy", "ab"), ("njit", "lorenz")])
def test_same_branch_and_special_points(kind, name):
    pb = FUNCTIONS[name][1]
    ref = _points(pb.system(), pb)
    ours = _points(built(kind, name), pb)
    for (bref, sref), (b, s) in zip(ref, ours):
        assert b.n_points == bref.n_points
        assert np.allclose(b.states, bref.states, rtol=0, atol=1e-10)
        assert np.allclose(b.parameter, bref.parameter, rtol=0, atol=1e-10)
        assert [t for t, *_ in s] == [t for t, *_ in sref]
        for (t, p, x), (_, pr, xr) in zip(s, sref):
            assert abs(p - pr) <= 1e-10 and np.allclose(x, xr, rtol=0, atol=1e-10), (t, p, pr)


def test_compiled_calls_without_the_compiled_step_give_the_same_bits():
    """G and jac as compiled calls, the Python corrector: the arithmetic of the Python complex step."""
    c = compiled_system(_ab, 2, 3, state_names=AB.state_names, par_names=AB.par_names, compiled_steps=False)
    assert len(c.point_functions(AB.par0, 0)) == 2
    (bref, _), = _points(AB.system(), AB)
    (b, _), = _points(c, AB)
    assert np.array_equal(b.parameter, bref.parameter) and np.array_equal(b.states, bref.states)


@pytest.mark.parametrize("kind", ["njit", "sympy"])
@pytest.mark.parametrize("name", ["ab", "lorenz", "rossler"])
def test_jacobians_match_the_complex_step(kind, name):
    pb = FUNCTIONS[name][1]
    py, c = pb.system(), built(kind, name)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = rng.uniform(-1.0, 1.0, pb.n)
        par = np.asarray(pb.par0, float) * rng.uniform(0.5, 1.5, len(pb.par0)) + 0.01
        assert np.allclose(c.rhs(x, par), py.rhs(x, par), rtol=1e-14, atol=1e-14)
        for mine, ref in ((c.dfdx(x, par), py.dfdx(x, par)), (c.dfdp(x, par), py.dfdp(x, par)),
                          (c.dfdxp(x, par, [pb.free]), py.dfdxp(x, par, [pb.free]))):
            assert np.allclose(mine, ref, rtol=1e-13, atol=1e-13 * max(1.0, np.abs(ref).max()))
        X = rng.uniform(-1.0, 1.0, (4, pb.n))
        F, A, B = c.f_jac_batch(X, par, pb.free)
        assert np.allclose(F, [py.rhs(xx, par) for xx in X], rtol=1e-14, atol=1e-14)
        assert np.allclose(A, [py.dfdx(xx, par) for xx in X], rtol=1e-13, atol=1e-13)
        assert np.allclose(B, [py.dfdp(xx, par)[:, pb.free] for xx in X], rtol=1e-13, atol=1e-13)
        assert np.allclose(c.rhs(X.astype(complex) + 1e-3j, par), [py.rhs(xx + 1e-3j, par) for xx in X])
    c.check_jacobians(x, par)


def test_exact_second_derivatives_of_expressions():
    from f4bif.continuation.codim2.common import dir_jacobians
    c = built("sympy", "ab")
    py = AB.system()
    x, par, v = np.array([0.2, 0.7]), np.array([0.1, 14.0, 2.0]), np.array([0.3, -1.1])
    Dx, Dp = c.dir_jacobians(x, par, v)
    Dx_fd, Dp_fd = dir_jacobians(py, x, par, v)        # central differences of the exact Jacobians
    assert np.allclose(Dx, Dx_fd, rtol=1e-6, atol=1e-6) and np.allclose(Dp, Dp_fd, rtol=1e-6, atol=1e-6)
    # by hand: d(f_x v)/dx of f_0 = -u1 + D (1 - u1) e^u2 is D e^u2 [-v1, -v0 + (1 - u1) v1]
    e = par[0] * np.exp(x[1])
    assert np.allclose(Dx[0], [-e * v[1], e * (-v[0] + (1 - x[0]) * v[1])], rtol=1e-15, atol=1e-15)


def test_exact_third_derivatives_of_expressions():
    from f4bif.continuation.lyapunov import Derivatives
    x, par = np.array([0.2, 0.7]), np.array([0.1, 14.0, 2.0])
    v, w = np.array([0.3, -1.1]), np.array([0.5, 0.8])
    exact, fd = Derivatives(built("sympy", "ab"), x, par), Derivatives(AB.system(), x, par)
    assert np.allclose(exact._d2j(v, w), fd._d2j(v, w), rtol=1e-7, atol=1e-7)
    assert np.allclose(exact._dj(v), fd._dj(v), rtol=1e-9, atol=1e-9)
    # f_0 = -u1 + D (1 - u1) e^u2: d^2(f_x)/dx^2 [v, w] row 0 = D e^u2 [-v1 w1, -v0 w1 - v1 w0 + (1 - u1) v1 w1]
    e = par[0] * np.exp(x[1])
    row = [-e * v[1] * w[1], e * (-v[0] * w[1] - v[1] * w[0] + (1 - x[0]) * v[1] * w[1])]
    assert np.allclose(exact._d2j(v, w)[0], row, rtol=1e-14, atol=1e-15)


def _ab_second(x, par, v, w):
    """d(f_x v)/dx, d(f_x v)/dpar and d^2(f_x)/dx^2 [v, w] of 'ab' by hand: with e = D exp(u2),
    (f_x v)_0 = e (-v0 + (1 - u1) v1) and (f_x v)_1 = B (f_x v)_0 - (1 + beta) v1."""
    u1, u2 = x
    D, B, _ = par
    e = D * math.exp(u2)
    r = np.array([-v[1], -v[0] + (1 - u1) * v[1]])
    Dx = np.array([e * r, B * e * r])
    g = math.exp(u2) * (-v[0] + (1 - u1) * v[1])           # d/dD of (f_x v)_0
    Dp = np.array([[g, 0.0, 0.0], [B * g, D * g, -v[1]]])
    row = e * np.array([-v[1] * w[1], -v[0] * w[1] - v[1] * w[0] + (1 - u1) * v[1] * w[1]])
    return Dx, Dp, np.array([row, B * row])


def _relerr(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("kind", ["njit", "jac"])
def test_exact_second_derivatives_of_a_compiled_f(kind):
    """A `compiled_system`'s second derivatives: from the SymPy trace of f (third derivatives exact too)
    or from the complex step of a given jac (third derivatives one central difference of those), against
    'ab' by hand, at 1e-12 relative (1e-9 for the jac's third derivatives)."""
    c = built(kind, "ab")
    assert c.second_derivatives == "exact"
    assert ("traced" if kind == "njit" else "jac") in c.second_derivatives_note
    rng = np.random.default_rng(11)
    for _ in range(5):
        x, par = rng.uniform(-1.0, 1.0, 2), np.array([0.1, 14.0, 2.0]) * rng.uniform(0.5, 1.5, 3)
        v, w = rng.standard_normal(2), rng.standard_normal(2)
        Dx, Dp, D2 = _ab_second(x, par, v, w)
        mx, mp = c.dir_jacobians(x, par, v)
        assert _relerr(mx, Dx) <= 1e-12 and _relerr(mp, Dp) <= 1e-12, (kind, _relerr(mx, Dx), _relerr(mp, Dp))
        assert _relerr(c.dir2_jacobian(x, par, v, w), D2) <= (1e-12 if kind == "njit" else 1e-9)
        # f and its Jacobians stay f's own: the compiled f, its complex step (or the jac) as before
        py = AB.system()
        assert np.array_equal(c.rhs(x, par), built("cd", "ab").rhs(x, par))
        assert np.allclose(c.dfdxp(x, par, [0, 2]), py.dfdxp(x, par, [0, 2]), rtol=1e-14, atol=1e-14)


def _no_sympy():
    raise ImportError("no SymPy here")


def test_second_derivatives_fall_back_to_central_differences_and_say_why(monkeypatch):
    """Where f cannot be traced (a branch on a value, a function SymPy has no stand-in for, `trace=False`,
    no SymPy), the system says 'central differences' and why, and the engines take central differences
    of the exact Jacobian (`codim2.common.dir_jacobians`)."""
    from f4bif.continuation import compiled_system as cs
    from f4bif.continuation.codim2.common import dir_jacobians

    def branch(x, p, out):
        out[0] = p[0] * x[0] ** 3 if x[0] > 0 else 0.0
        out[1] = -x[1]

    def floor(x, p, out):
        out[0] = p[0] * x[0] ** 3 + math.floor(p[0])
        out[1] = -x[1]

    def cube(x, p, out):
        out[0] = p[0] * x[0] ** 3
        out[1] = -x[1]
    cases = [(branch, {}, "cannot be traced with SymPy (TypeError"), (floor, {}, "cannot be traced with SymPy"),
             (cube, {"trace": False}, "trace=False")]
    for f, kw, why in cases:
        c = compiled_system(f, 2, 1, **kw)
        assert c.second_derivatives == "central differences" and why in c.second_derivatives_note, \
            c.second_derivatives_note
        assert c.dir_jacobians(np.array([0.5, 0.1]), np.array([2.0]), np.array([1.0, 0.0])) is None
        assert c.dir2_jacobian(np.array([0.5, 0.1]), np.array([2.0]), np.ones(2), np.ones(2)) is None
    Dx, Dp = dir_jacobians(c, np.array([0.5, 0.1]), np.array([2.0]), np.array([1.0, 0.0]))
    assert abs(Dx[0, 0] - 6 * 2.0 * 0.5) <= 1e-8 and abs(Dp[0, 0] - 3 * 0.25) <= 1e-8     # 6 p x v, 3 x^2 v
    monkeypatch.setattr(cs, "_sympy", _no_sympy)
    c = compiled_system(cube, 2, 1)
    assert c.second_derivatives == "central differences" and "SymPy is not installed" in c.second_derivatives_note
    monkeypatch.undo()
    c = compiled_system(cube, 2, 1)
    assert c.second_derivatives == "exact"
    Dx, Dp = c.dir_jacobians(np.array([0.5, 0.1]), np.array([2.0]), np.array([1.0, 0.0]))
    assert Dx[0, 0] == 6 * 2.0 * 0.5 and Dp[0, 0] == 3 * 0.25


def test_bad_jac_says_why():
    def wrong(x, p, Jx, Jp):                   # 'ab' with f_x[1, 0] off by 0.1 %
        e = math.exp(x[1])
        Jx[0, 0] = -1 - p[0] * e
        Jx[0, 1] = p[0] * (1 - x[0]) * e
        Jx[1, 0] = -1.001 * p[0] * p[1] * e
        Jx[1, 1] = -1 + p[0] * p[1] * (1 - x[0]) * e - p[2]
        Jp[0, 0] = (1 - x[0]) * e
        Jp[1, 0] = p[1] * (1 - x[0]) * e
        Jp[1, 1] = p[0] * (1 - x[0]) * e
        Jp[1, 2] = -x[1]

    def returns(x, p):
        return np.zeros((2, 2))

    def returns4(x, p, Jx, Jp):
        return np.zeros((2, 2))

    def outside(x, p, Jx, Jp):
        Jx[0, 0] = -1.0
        Jp[1, 3] = 0.0

    def not_complex_safe(x, p, Jx, Jp):        # the right f_x of f0 = x0^3 / 3, but abs() loses the complex step
        Jx[0, 0] = abs(x[0]) ** 2
        Jx[1, 1] = -1.0

    def cube(x, p, out):
        out[0] = x[0] ** 3 / 3
        out[1] = -x[1]
    with pytest.raises(TypeError, match="jac must be a Python function or a numba-compiled one.*got ndarray"):
        compiled_system(_ab, 2, 3, jac=np.eye(2))
    with pytest.raises(TypeError, match=r"jac must take four arguments \(x, par, Jx, Jp\).*returns\(x, p\)"):
        compiled_system(_ab, 2, 3, jac=returns)
    with pytest.raises(TypeError, match=r"return nothing; it returned ndarray of shape \(2, 2\)"):
        compiled_system(_ab, 2, 3, jac=returns4)
    with pytest.raises(ValueError, match=r"jac writes outside Jx \(2, 2\) or Jp \(2, 3\)"):
        compiled_system(_ab, 2, 3, jac=outside)
    with pytest.raises(ValueError, match=r"jac disagrees with the Jacobian of f \(complex step and central "
                                         r"differences\) at .*: Jx\[1, 0\] = .* from jac, .* \(complex step\), "
                                         r".* \(central differences\) from f"):
        compiled_system(_ab, 2, 3, jac=wrong)
    # a jac whose values are right but whose complex step is not: second derivatives by central differences
    c = compiled_system(cube, 2, 1, jac=not_complex_safe)
    assert c.second_derivatives == "central differences" and "jac is not complex-step safe" in \
        c.second_derivatives_note and c.dir_jacobians(np.ones(2), np.ones(1), np.ones(2)) is None


def test_jac_of_an_f_that_is_not_complex_step_safe():
    """f with abs() of a parameter: its complex step is wrong in par, the jac right; jac is checked
    against central differences of f there, and gives f_par and the second derivatives exactly."""
    def f(x, p, out):
        out[0] = x[0] ** 2 * abs(p[0])
        out[1] = -x[1]

    def jac(x, p, Jx, Jp):
        Jx[0, 0] = 2 * x[0] * abs(p[0])
        Jx[1, 1] = -1.0
        Jp[0, 0] = x[0] ** 2 * p[0] / abs(p[0])
    c = compiled_system(f, 2, 1, jac=jac)
    x, par, v = np.array([0.5, 0.2]), np.array([-2.0]), np.array([0.3, 1.0])
    assert c.dfdp(x, par)[0, 0] == -0.25
    assert c.second_derivatives == "exact"
    Dx, Dp = c.dir_jacobians(x, par, v)
    assert Dx[0, 0] == 2 * 0.3 * 2.0 and Dp[0, 0] == -2 * 0.5 * 0.3
    with pytest.raises(ValueError, match=r"jac disagrees with the Jacobian of f \(complex step and central "
                                         r"differences\) at .*: Jx\[0, 0\] = 0.0 from jac"):
        compiled_system(f, 2, 1, jac=lambda x, p, Jx, Jp: None)

    def g(x, p, out):                          # numba has no arctan2 of complex numbers: no complex step
        out[0] = math.atan2(x[0], p[0])
        out[1] = -x[1]

    def g_jac(x, p, Jx, Jp):
        r = x[0] ** 2 + p[0] ** 2
        Jx[0, 0] = p[0] / r + 0.0 * math.atan2(x[0], 1.0)
        Jx[1, 1] = -1.0
        Jp[0, 0] = -x[0] / r
    c = compiled_system(g, 2, 1, jac=g_jac)
    assert c.dfdx(x, np.array([2.0]))[0, 0] == 2.0 / 4.25
    assert c.second_derivatives == "central differences"
    assert "jac cannot be compiled for complex numbers (No implementation of function" in c.second_derivatives_note


def test_jac_of_an_f_finite_at_no_sample_point_is_checked_at_the_start_point():
    """f = sqrt(x0 - 100) is NaN at every sample point: jac is checked at the first start point instead."""
    def f(x, p, out):
        out[0] = p[0] * math.sqrt(x[0] - 100.0)
        out[1] = -x[1]

    def good(x, p, Jx, Jp):
        Jx[0, 0] = 0.5 * p[0] / math.sqrt(x[0] - 100.0)
        Jx[1, 1] = -1.0
        Jp[0, 0] = math.sqrt(x[0] - 100.0)

    def bad(x, p, Jx, Jp):
        Jx[0, 0] = p[0] / math.sqrt(x[0] - 100.0)
        Jx[1, 1] = -1.0
        Jp[0, 0] = math.sqrt(x[0] - 100.0)
    x, par = np.array([104.0, 0.5]), np.array([2.0])
    ok, wrong = compiled_system(f, 2, 1, jac=good), compiled_system(f, 2, 1, jac=bad)
    assert ok.jac_pending is not None and wrong.jac_pending is not None
    ok.check_jacobians(x, par)
    assert ok.jac_pending is None
    with pytest.raises(ValueError, match=r"jac disagrees with the Jacobian of f \(complex step and central "
                                         r"differences\) at x = \[104.0, 0.5\]"):
        wrong.check_jacobians(x, par)


def test_bad_expressions_say_why():
    with pytest.raises(ValueError, match=r"neither states nor parameters: \['k'\]"):
        system_from_expressions(["-x + k"], ["x"], ["a"])
    with pytest.raises(ValueError, match="2 expressions for 1 states"):
        system_from_expressions(["-x", "a"], ["x"], ["a"])
    with pytest.raises(ValueError, match="used twice"):
        system_from_expressions(["-x"], ["x"], ["x"])


def test_periodic_orbits_of_a_compiled_system():
    from f4bif.periodic.continue_ import continue_periodic
    from f4bif.periodic.options import PeriodicOptions
    pb = ROSSLER
    fams = []
    for sysm in (pb.system(), built("njit", "rossler")):
        eq = continue_equilibrium(sysm, pb.x0, pb.par0, pb.free,
                                  ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=500, p_min=0.0, p_max=0.4))
        hb = [sp for sp in eq.special_points if sp.type.value == "HB"][0]
        opts = PeriodicOptions(ntst=30, ncol=4, ds=0.01, ds_max=0.1, max_steps=40, p_min=0.0, p_max=0.4)
        fams.append(continue_periodic(sysm, hb, pb.free, opts, par=pb.par0))
    ref, ours = fams
    assert ours.n_points == ref.n_points
    assert np.allclose(ours.period, ref.period, rtol=1e-10)
    assert np.allclose(ours.parameter, ref.parameter, rtol=0, atol=1e-10)


needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")


@needs_auto
@pytest.mark.auto07p
@pytest.mark.parametrize("name", ["ab", "lorenz"])
def test_auto07p_equilibria_cross_check_compiled(name, monkeypatch):
    import test_auto07p_equilibria as cross
    monkeypatch.setitem(cross.PROBLEMS, name, Compiled(cross.PROBLEMS[name], built("njit", name)))
    cross.test_special_points_match_auto(name)


@needs_auto
@pytest.mark.auto07p
def test_auto07p_codim2_cross_check_sympy(monkeypatch):
    import test_auto07p_codim2 as cross
    monkeypatch.setattr(cross, "AB", Compiled(cross.AB, built("sympy", "ab")))
    cross.test_codim2_points_match_auto()


@needs_auto
@pytest.mark.auto07p
def test_auto07p_cycles_cross_check_compiled(monkeypatch):
    import test_auto07p_periodic as cross
    monkeypatch.setitem(cross.CYCLE_PROBLEMS, "rossler", Compiled(cross.CYCLE_PROBLEMS["rossler"],
                                                                  built("njit", "rossler")))
    cross.test_cycles_match_auto("rossler")
