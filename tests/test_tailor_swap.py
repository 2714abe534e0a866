"""State–control swap, schedules and the scheduled system on a small generic system with a known schedule."""

import numpy as np
import pytest

from f4bif.continuation.system import ODESystem, complex_step_jacobian
from f4bif.io.schedule_files import read_schedule, write_schedule
from f4bif.tailoring.schedule import Schedule, ScheduleTravelError
from f4bif.tailoring.scheduled import scheduled_system
from f4bif.tailoring.swap import swap

P0 = -0.3   # fixed value of the original free parameter
W2 = -0.5   # w for which the schedule is monotonic on [0.5, 1.5]


def _f(x, par):
    a, y = x[0], x[1]
    p, u, w = par[0], par[1], par[2]
    return np.array([p + u - a ** 3 + a + w * y, -y + a * a])


SYS = ODESystem(_f, 2, 3, state_names=("a", "y"), par_names=("p", "u", "w"))


def exact_schedule(a, w=0.5):
    # equilibrium of f with p = P0: y = a^2, u = a^3 - a - P0 - w a^2
    return a ** 3 - a - P0 - w * a * a


def _newton(fun, jac, z, tol=1e-13, it=30):
    for _ in range(it):
        r = fun(z)
        if np.max(np.abs(r)) < tol:
            return z
        z = z - np.linalg.solve(jac(z), r)
    raise AssertionError(f"Newton failed, residual {np.max(np.abs(fun(z)))}")


def test_swap_maps_round_trip_and_names():
    s = swap(SYS, "a", "u")
    assert s.system.state_names == ("u", "y")
    assert s.system.par_names == ("a", "p", "w")
    x, par = np.array([0.7, 0.2]), np.array([P0, 0.1, 0.5])
    y, q = s.from_original(x, par)
    x2, par2 = s.to_original(y, q)
    np.testing.assert_array_equal(x2, x)
    np.testing.assert_array_equal(par2, par)
    with pytest.raises(ValueError, match="unknown state 'b'"):
        swap(SYS, "b", "u")
    with pytest.raises(ValueError, match="unknown control 'v'"):
        swap(SYS, "a", "v")


def test_swapped_equilibria_give_the_exact_schedule():
    s = swap(SYS, "a", "u")
    h = s.system
    for a in np.linspace(0.1, 1.5, 8):
        q = np.array([a, P0, 0.5])
        y = _newton(lambda z: h.f(z, q), lambda z: h.dfdx(z, q), np.array([0.0, 0.0]))
        assert y[0] == pytest.approx(exact_schedule(a), abs=1e-12)
        assert y[1] == pytest.approx(a * a, abs=1e-12)


def test_swapped_jacobians_match_finite_differences():
    s = swap(SYS, 0, 1)
    h = s.system
    y, q = np.array([0.3, 0.4]), np.array([0.8, P0, 0.5])
    Jfd = np.column_stack([(h.f(y + e, q) - h.f(y - e, q)) / 2e-6 for e in 1e-6 * np.eye(2)])
    np.testing.assert_allclose(h.dfdx(y, q), Jfd, rtol=1e-7, atol=1e-8)
    Pfd = np.column_stack([(h.f(y, q + e) - h.f(y, q - e)) / 2e-6 for e in 1e-6 * np.eye(3)])
    np.testing.assert_allclose(h.dfdp(y, q), Pfd, rtol=1e-7, atol=1e-8)


def test_swap_with_analytic_jacobians_uses_chain_rule():
    jx = lambda x, p: complex_step_jacobian(lambda z: _f(z, p.astype(complex)), x)
    jp = lambda x, p: complex_step_jacobian(lambda z: _f(x.astype(complex), z), p)
    sys2 = ODESystem(_f, 2, 3, jac_x=jx, jac_p=jp, state_names=("a", "y"), par_names=("p", "u", "w"))
    h1, h2 = swap(SYS, "a", "u").system, swap(sys2, "a", "u").system
    y, q = np.array([0.3, 0.4]), np.array([0.8, P0, 0.5])
    np.testing.assert_allclose(h2.dfdx(y, q), h1.dfdx(y, q), rtol=1e-13)
    np.testing.assert_allclose(h2.dfdp(y, q), h1.dfdp(y, q), rtol=1e-13)


def test_prescribed_parameter_as_function_of_state():
    # p prescribed as p = P0 + 0.2 a: the schedule shifts by -0.2 a
    s = swap(SYS, "a", "u", prescribed={"p": lambda x: P0 + 0.2 * x[0]})
    h = s.system
    a = 0.9
    q = np.array([a, 123.0, 0.5])   # q[1] (p) is ignored: prescribed
    y = _newton(lambda z: h.f(z, q), lambda z: h.dfdx(z, q), np.zeros(2))
    assert y[0] == pytest.approx(exact_schedule(a) - 0.2 * a, abs=1e-12)


def _schedule(kind="cubic", n=41, **kw):
    a = np.linspace(0.2, 1.4, n)
    return Schedule("u", "a", a, exact_schedule(a), kind=kind, state_names=("a", "y"),
                    control_names=("p", "u", "w"), **kw)


def test_schedule_apply_below_inside_beyond():
    S = _schedule()
    u = np.array([P0, 0.05, 0.5])
    np.testing.assert_array_equal(S.apply(np.array([0.1, 0.0]), u), u)         # original below start
    assert S.apply(np.array([0.77, 0.0]), u)[1] == pytest.approx(exact_schedule(0.77), abs=1e-6)
    assert S.apply(np.array([2.0, 0.0]), u)[1] == pytest.approx(exact_schedule(1.4), abs=1e-14)  # held
    batch = S.apply(np.array([[0.1, 0], [0.77, 0]]), u)
    assert batch.shape == (2, 3) and batch[0, 1] == 0.05
    assert S.derivative(0.77) == pytest.approx(3 * 0.77 ** 2 - 1 - 2 * 0.5 * 0.77, abs=1e-4)


def test_scheduled_system_has_a_vertical_segment_at_the_fixed_parameter():
    """The schedule from the swap puts equilibria at p = P0 for every a on [start, end]."""
    a_s = np.linspace(0.5, 1.5, 81)
    S = Schedule("u", "a", a_s, exact_schedule(a_s, W2), state_names=("a", "y"), control_names=("p", "u", "w"))
    F = scheduled_system(SYS, S)
    h = swap(SYS, "a", "u").system
    for a in np.linspace(0.55, 1.45, 10):
        x = np.array([a, a * a])
        par = np.array([P0, 0.0, W2])
        assert np.max(np.abs(F.f(x, par))) < 2e-6        # interpolation error of the schedule only
        # the Jacobian of the scheduled system is then singular: the segment is a curve at fixed p
        ev = np.linalg.eigvals(F.dfdx(x, par))
        assert np.min(np.abs(ev)) < 1e-3
        # the original system (control frozen at S(a)) is not: det f_x = -S'(a) det h_y
        u = S.apply(x, par)
        y, q = np.array([u[1], a * a]), np.array([a, P0, W2])
        lhs = np.linalg.det(SYS.dfdx(x, u))
        rhs = -S.derivative(a) * np.linalg.det(h.dfdx(y, q))
        assert lhs == pytest.approx(rhs, rel=1e-3) and abs(lhs) > 0.2


def test_scheduled_jacobians_are_exact_and_include_dS_dx():
    S = _schedule()
    F = scheduled_system(SYS, S)
    x, par = np.array([0.83, 0.3]), np.array([P0, 0.0, 0.5])
    Jfd = np.column_stack([(F.f(x + e, par) - F.f(x - e, par)) / 2e-6 for e in 1e-6 * np.eye(2)])
    np.testing.assert_allclose(F.dfdx(x, par), Jfd, rtol=1e-7, atol=1e-8)
    Pfd = np.column_stack([(F.f(x, par + e) - F.f(x, par - e)) / 2e-6 for e in 1e-6 * np.eye(3)])
    np.testing.assert_allclose(F.dfdp(x, par), Pfd, rtol=1e-7, atol=1e-8)
    assert F.dfdp(x, par)[0, 1] == 0.0                 # the scheduled control no longer acts directly
    xb = np.array([0.1, 0.3])                          # below start: original Jacobians
    np.testing.assert_allclose(F.dfdx(xb, par), SYS.dfdx(xb, par), rtol=1e-14)


def test_blend_is_c1_at_start():
    S = _schedule(blend=0.1, start=0.3)
    uk = 0.0
    assert S.derivative(0.3 + 1e-12, uk) == pytest.approx(0.0, abs=1e-9)
    assert S.control_value(0.4 + 1e-12, uk) == pytest.approx(S.value(0.4 + 1e-12), abs=1e-10)
    F = scheduled_system(SYS, S)
    x, par = np.array([0.33, 0.3]), np.array([P0, 0.0, 0.5])
    Jfd = np.column_stack([(F.f(x + e, par) - F.f(x - e, par)) / 2e-6 for e in 1e-6 * np.eye(2)])
    np.testing.assert_allclose(F.dfdx(x, par), Jfd, rtol=1e-7, atol=1e-8)
    Pfd = np.column_stack([(F.f(x, par + e) - F.f(x, par - e)) / 2e-6 for e in 1e-6 * np.eye(3)])
    np.testing.assert_allclose(F.dfdp(x, par), Pfd, rtol=1e-7, atol=1e-8)


def test_travel_check_names_where_it_is_exceeded():
    S = _schedule()
    with pytest.raises(ScheduleTravelError, match=r"exceeds its travel.*for a from"):
        S.check_travel(0.5)
    with pytest.warns(UserWarning, match="exceeds its travel"):
        bad = S.check_travel(0.5, action="warn")
    assert min(bad) > 0.2 and all(abs(exact_schedule(b)) > 0.5 - 1e-6 for b in bad)
    assert S.check_travel(10.0) == []


def test_bad_schedules_raise_clear_errors():
    with pytest.raises(ValueError, match="breakpoints must increase"):
        Schedule("delta_tv", "alpha", [0.1, 0.3, 0.2], [0, 1, 2])
    with pytest.raises(ValueError, match="kind 'spline'"):
        Schedule("delta_tv", "alpha", [0.1, 0.3], [0, 1], kind="spline")
    with pytest.raises(ValueError, match="state 'gamma'"):
        Schedule("delta_tv", "gamma", [0.1, 0.3], [0, 1])


@pytest.mark.parametrize("suffix", [".csv", ".h5"])
def test_schedule_file_round_trip(tmp_path, suffix):
    deg = np.pi / 180
    S = Schedule("delta_tv", "alpha", np.linspace(18.6, 41, 12) * deg, np.linspace(0, 18, 12) * deg,
                 kind="pchip", blend=0.5 * deg, meta={"delta_stab_deg": -8.0})
    path = write_schedule(S, tmp_path / f"sched{suffix}")
    T = read_schedule(path)
    assert (T.state, T.control, T.kind) == ("alpha", "delta_tv", "pchip")
    np.testing.assert_allclose(T.breakpoints, S.breakpoints, rtol=1e-15)
    np.testing.assert_allclose(T.values, S.values, rtol=1e-15)
    assert T.start == pytest.approx(S.start, rel=1e-15) and T.blend == pytest.approx(S.blend, rel=1e-15)
    x = np.zeros(8); x[3] = 30 * deg
    u = np.array([-8 * deg, 0, 0, 60e3, 0.0])
    assert T.apply(x, u)[4] == pytest.approx(S.apply(x, u)[4], rel=1e-14)
    if suffix == ".csv":
        head = [l for l in path.read_text().splitlines() if not l.startswith("#")][:2]
        assert head[0] == "alpha,delta_tv" and float(head[1].split(",")[0]) == pytest.approx(18.6)


def test_tailor_with_prescribed_stabilator_blend(tmp_path):
    """delta_stab prescribed as a function of alpha: the swap reproduces it in the resulting equilibria."""
    from f4bif.io.case import load_case_text
    from f4bif.model import Aircraft
    from f4bif.runs.tailor import run_tailor
    deg = np.pi / 180
    blend = Schedule("delta_stab", "alpha", np.array([10, 25, 40]) * deg, np.array([-8, -8.5, -9]) * deg,
                     kind="linear")
    write_schedule(blend, tmp_path / "stab.csv")
    text = f"""
name: t
model: {{order: 8}}
controls: {{delta_stab: -8, thrust: 60000}}
start: {{trim: {{alpha_guess_deg: 18}}}}
tailor: {{state: alpha, control: delta_tv, min: 18, max: 24,
         prescribed: [{{control: delta_stab, table: {tmp_path / 'stab.csv'}}}]}}
continuation: {{ds: 0.1, ds_max: 0.5, max_steps: 200, detect: []}}
"""
    case = load_case_text(text, file="t.yaml", base_dir=str(tmp_path))
    res = run_tailor(case, output=str(tmp_path / "t.h5"), plots=False)
    ac = Aircraft.from_config(order=8)
    for y, a in zip(res.branch.states[::4], res.branch.parameter[::4]):
        x = y.copy()
        x[3] = a
        u = ac.controls({"delta_stab": float(np.real(blend.value(a))), "delta_tv": y[3]})
        assert np.max(np.abs(ac.f(x, u))) < 1e-8


def test_batch_apply_equals_pointwise_apply():
    S = _schedule(blend=0.1, start=0.3)
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(0.0, 1.8, 200), rng.normal(size=200)])
    U = np.column_stack([np.full(200, P0), rng.normal(size=200), np.full(200, 0.5)])
    B = S.apply(X, U)
    for x, u, b in zip(X, U, B):
        np.testing.assert_allclose(S.apply(x, u), b, rtol=0, atol=1e-14)
    assert S.apply(X[:3], U[0]).shape == (3, 3)       # one control vector for all rows


def test_csv_with_unit_suffixed_columns(tmp_path):
    p = tmp_path / "s.csv"
    p.write_text("alpha_deg,delta_tv_deg\n18.6,0\n30,10\n40,17.84\n")
    S = read_schedule(p)
    assert (S.state, S.control) == ("alpha", "delta_tv")
    assert float(np.real(S.value(40 * np.pi / 180))) == pytest.approx(17.84 * np.pi / 180, rel=1e-12)
