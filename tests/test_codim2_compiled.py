"""The compiled fold and Hopf defining systems (`f4bif/continuation/codim2/compiled.py`) against the Python
problems of the same compiled system (`compiled_steps=False`): G, G_y, the test functions and the traced
curves with their codim-2 points agree to rounding."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.continuation.codim2 import compiled
from f4bif.continuation.codim2.curves import curve_from_point
from f4bif.continuation.codim2.fold import FoldProblem
from f4bif.continuation.codim2.hopf import HopfProblem
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from support.auto_problems import AB

pytest.importorskip("numba")
pytest.importorskip("sympy")

from f4bif.auto07p.runner import auto_available  # noqa: E402
from test_compiled_system import Compiled, built  # noqa: E402  (the compiled systems, built once per session)


def _python(system, make):
    """`make()` built on the Python path of `system` (its compiled calls, the Python problems)."""
    system.compiled_steps = False
    try:
        return make()
    finally:
        system.compiled_steps = True


def _ab_start(system, typ: str):
    opts = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=2000, p_min=-0.01, p_max=0.15, newton_tol=1e-11,
                               locate_tol=1e-10)
    br = continue_equilibrium(system, AB.x0, AB.par0, 0, opts)
    return br, [q for q in br.special_points if q.type.value == typ][0]


def _problem(system, typ):
    br, sp = _ab_start(system, typ)
    par = np.array(AB.par0, dtype=float)
    par[0] = sp.parameter["D"]
    if typ == "LP":
        return lambda: FoldProblem(system, sp.state, par, ("D", "beta"))
    return lambda: HopfProblem(system, sp.state, par, ("D", "beta"), omega0=sp.data.get("frequency"))


@pytest.mark.parametrize("kind", ["sympy", "njit"])
@pytest.mark.parametrize("typ", ["LP", "HB"])
def test_compiled_defining_system_equals_the_python_one(kind, typ):
    system = built(kind, "ab")
    make = _problem(system, typ)
    fast, slow = make(), _python(system, make)
    assert fast.kernels is not None and slow.kernels is None
    rng = np.random.default_rng(7)
    for _ in range(5):
        y = fast.y0 + 1e-3 * rng.standard_normal(fast.y0.size)
        G1, G0 = fast.G(y), slow.G(y)
        J1, J0 = fast.jac(y), slow.jac(y)
        assert np.max(np.abs(G1 - G0)) <= 1e-13 * (1 + np.max(np.abs(G0)))
        assert np.max(np.abs(J1 - J0)) <= 1e-12 * (1 + np.max(np.abs(J0)))
        for name, test in fast.tests().items():
            a, b = test(y), slow.tests()[name](y)
            assert abs(a - b) <= 1e-10 * (1 + abs(b)), (name, a, b)


@pytest.mark.parametrize("kind", ["sympy", "njit"])
def test_compiled_step_is_the_python_corrector_step(kind):
    """One corrector step of the compiled `step`, with and without chord iterations, lands where
    `curve.correct` lands, with the same iteration count."""
    from f4bif.continuation import curve
    system = built(kind, "ab")
    for typ in ("LP", "HB"):
        prob = _problem(system, typ)()
        y0 = prob.y0
        J0 = prob.jac(y0)
        t0 = curve.null_tangent(J0)
        step = compiled.step(prob, prob.kernels, 1.0, 1.0)
        for chord in (False, True):
            code, y1, t1, J1, it, res = step(y0, t0, J0, 0.01, 1e-10, 10, chord, np.cos(np.radians(30)))
            ok, y, it0, _ = curve.correct(prob.G, prob.jac, y0 + 0.01 * t0, t0, 1e-10, 10, chord=J0 if chord else None)
            assert code == curve.STEP_ACCEPTED and ok and it == it0, (typ, chord, code, it, it0)
            assert np.max(np.abs(y1 - y)) <= 1e-12
            assert np.max(np.abs(t1 - curve.null_tangent(prob.jac(y), t0))) <= 1e-10


O2 = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=400, p_min=0.0, p_max=0.2, newton_tol=1e-10,
                         locate_tol=1e-10, par_scale={"D": 0.5, "beta": 2.0})


@pytest.mark.parametrize("kind", ["sympy", "njit", "cd"])
def test_compiled_curves_are_the_python_curves(kind):
    """Fold and Hopf curves of 'ab' in (D, beta), both directions, with a step scale on both parameters:
    the same points to 1e-11 and the same CP, BT and GH points to 1e-11 (measured: 2e-13 and 1e-14); to
    1e-8 for the GH point of the `compiled_system` without exact second derivatives ('cd'), whose l1
    takes third derivatives from two central differences of the Jacobian (rounding ~eps / h^2 ~ 1e-8,
    differently rounded eigenvectors in the two paths; measured 3e-9)."""
    system = built(kind, "ab")
    o2 = O2
    for typ in ("LP", "HB"):
        br, sp = _ab_start(system, typ)
        fast = curve_from_point(system, AB.par0, br, sp, "beta", o2, p2_range=(0.0, 5.0))
        slow = _python(system, lambda: curve_from_point(system, AB.par0, br, sp, "beta", o2, p2_range=(0.0, 5.0)))
        assert fast.n_points == slow.n_points > 50, (typ, fast.n_points, slow.n_points)
        assert fast.stop_reason == slow.stop_reason
        assert np.max(np.abs(fast.states - slow.states)) <= 1e-11
        assert np.max(np.abs(fast.parameter - slow.parameter)) <= 1e-11
        assert np.max(np.abs(fast.extra["beta"] - slow.extra["beta"])) <= 1e-11
        got = [(q.type.value, q.parameter["D"], q.parameter["beta"]) for q in fast.special_points]
        want = [(q.type.value, q.parameter["D"], q.parameter["beta"]) for q in slow.special_points]
        assert [g[0] for g in got] == [w[0] for w in want] and len(got) >= 2, (got, want)
        for g, w in zip(got, want):
            tol = 1e-8 if (g[0] == "GH" and kind == "cd") else 1e-11
            assert abs(g[1] - w[1]) <= tol and abs(g[2] - w[2]) <= tol, (g, w)


def _curves(system):
    out = []
    for typ in ("LP", "HB"):
        br, sp = _ab_start(system, typ)
        out.append(curve_from_point(system, AB.par0, br, sp, "beta", O2, p2_range=(0.0, 5.0)))
    return out


@pytest.mark.parametrize("kind", ["njit", "jac", "cd"])
def test_curves_of_a_compiled_f_are_those_of_its_expressions(kind):
    """The fold and Hopf curves of 'ab' (compiled path) of `compiled_system` against those of the SymPy
    system of the same expressions: with the second derivatives from the trace of f ('njit') or from the
    complex step of the hand-written jac ('jac') the points and the CP, BT and GH points agree to 1e-12
    (measured 4e-14; 1e-10 for the GH point with jac, whose l1 takes third derivatives from one central
    difference of the exact second ones: measured 1.3e-11); with central differences ('cd', `trace=False`)
    to 1e-10 and 3e-8 for the GH point (measured 6e-12 and 9e-9)."""
    ours, ref = _curves(built(kind, "ab")), _curves(built("sympy", "ab"))
    assert built(kind, "ab").second_derivatives == ("central differences" if kind == "cd" else "exact")
    tol = 1e-10 if kind == "cd" else 1e-12
    for a, b in zip(ours, ref):
        assert a.n_points == b.n_points > 50 and a.stop_reason == b.stop_reason, (a.n_points, b.n_points)
        assert np.max(np.abs(a.states - b.states)) <= tol
        assert np.max(np.abs(a.parameter - b.parameter)) <= tol
        assert np.max(np.abs(a.extra["beta"] - b.extra["beta"])) <= tol
        assert [q.type.value for q in a.special_points] == [q.type.value for q in b.special_points]
        for q, r in zip(a.special_points, b.special_points):
            t = {"njit": 1e-12, "jac": 1e-10, "cd": 3e-8}[kind] if q.type.value == "GH" else tol
            assert abs(q.parameter["D"] - r.parameter["D"]) <= t, (kind, q.type.value)
            assert abs(q.parameter["beta"] - r.parameter["beta"]) <= t, (kind, q.type.value)


def test_compiled_tests_of_a_three_state_system():
    """Lorenz (n = 3): the zero-Hopf and double-Hopf tests from the compiled eigenvalues and l1 equal the
    Python ones on a Hopf curve's start point and near it."""
    from support.auto_problems import LORENZ
    system = built("sympy", "lorenz")
    x0, p0 = LORENZ.seeds[0]
    opts = ContinuationOptions(ds=0.05, ds_min=1e-5, ds_max=0.5, max_steps=400, p_min=10.0 - 1e-9, p_max=30.0,
                               newton_tol=1e-11)
    br = continue_equilibrium(system, x0, p0, LORENZ.free, opts, directions=(+1,))
    hb = [q for q in br.special_points if q.type.value == "HB"][0]
    par = np.array(p0, dtype=float)
    par[LORENZ.free] = next(iter(hb.parameter.values()))
    free = (LORENZ.free, (LORENZ.free + 1) % par.size)
    make = lambda: HopfProblem(system, hb.state, par, free, omega0=hb.data.get("frequency"))  # noqa: E731
    fast, slow = make(), _python(system, make)
    rng = np.random.default_rng(3)
    for k in range(3):
        y = fast.y0 + (1e-3 * rng.standard_normal(fast.y0.size) if k else 0.0)
        for name in ("ZH", "GH", "HH"):
            a, b = fast.tests()[name](y), slow.tests()[name](y)
            assert abs(a - b) <= 1e-10 * (1 + abs(b)), (name, a, b)


@pytest.mark.auto07p
@pytest.mark.skipif(not auto_available(),
                    reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")
@pytest.mark.parametrize("kind", ["njit", "jac"])
def test_auto07p_codim2_cross_check_compiled(kind, monkeypatch):
    """The AUTO-07p cross-check of the 'ab' fold and Hopf curves on the compiled path of `compiled_system`,
    f alone and with its jac (the SymPy system's is in test_compiled_system.py)."""
    import test_auto07p_codim2 as cross
    monkeypatch.setattr(cross, "AB", Compiled(cross.AB, built(kind, "ab")))
    cross.test_codim2_points_match_auto()
