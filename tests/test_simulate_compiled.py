"""The compiled closed-loop right-hand side (`f4bif.simulate.compiled`) gives the Python chain's numbers to
the last bit: programs of every kind, a blended schedule, feedback, position- and rate-limited actuators,
clamping onto the table range; and a whole simulation is the same."""

import numpy as np
import pytest

from f4bif.model import Aircraft
from f4bif.model import fast
from f4bif.simulate import integrate as I
from f4bif.simulate import programs as P
from f4bif.simulate.feedback import Actuator, Condition, FeedbackLaw
from f4bif.tailoring.schedule import Schedule
from f4bif.units import DEG

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba not installed")


def _parts():
    ac = Aircraft.from_config(order=8)
    u0 = ac.controls({"delta_stab": -2 * DEG, "thrust": 60000.0})
    progs = P.ControlPrograms(tuple(ac.control_names), tuple(u0), {
        "delta_stab": P.Ramp(1.0, 21.0, -2 * DEG, -18 * DEG),
        "delta_a": P.Sum((P.Pulse(3.0, 1.0, 2 * DEG), P.Doublet(6.0, 0.5, 1 * DEG))),
        "delta_r": P.Sum((P.Step(2.0, 0.0, 1 * DEG),
                          P.Table((0.0, 4.0, 9.0, 15.0), (0.0, 0.5 * DEG, -0.5 * DEG, 0.0)))),
        "thrust": P.Table((0.0, 10.0, 20.0), (60000.0, 62000.0, 58000.0))})
    sched = Schedule("delta_tv", "alpha", np.linspace(15, 60, 10) * DEG, np.linspace(0, 10, 10) ** 0.5 * DEG,
                     kind="cubic", start=18 * DEG, blend=2 * DEG, state_names=tuple(ac.state_names),
                     control_names=tuple(ac.control_names))
    fb = (FeedbackLaw("delta_tv", "q", -16.0, when=Condition("alpha", ">=", 19 * DEG, latch=True)),
          FeedbackLaw("delta_a", "p", 0.1))
    acts = (Actuator("delta_tv", -22 * DEG, 22 * DEG, rate=60 * DEG, tau=0.05), Actuator("delta_stab", -21 * DEG, 9 * DEG))
    return ac, progs, [sched], fb, acts


def test_table_value_is_np_interp():
    from numba import njit

    @njit
    def value(t, cf, off, nb):
        return fast._table_value(t, cf, off, nb)

    rng = np.random.default_rng(5)
    for nb in (1, 2, 3, 7):
        times = np.cumsum(rng.uniform(0.1, 2.0, nb)) - 1.0
        values = rng.normal(0, 3, nb)
        values[nb // 2] = values[0]                   # a flat stretch
        cf = np.concatenate([rng.normal(size=3), times, values])
        ts = np.concatenate([times, np.nextafter(times, -np.inf), np.nextafter(times, np.inf),
                             rng.uniform(times[0] - 1, times[-1] + 1, 200), [-np.inf, np.inf, np.nan]])
        got = np.array([value(t, cf, 3, nb) for t in ts])
        assert np.array_equal(got, np.interp(ts, times, values), equal_nan=True), nb


def test_table_programs_run_compiled():
    from f4bif.simulate.compiled import closed_loop
    from f4bif.simulate.feedback import ControlSystem
    ac, progs, sched, fb, acts = _parts()
    cs = ControlSystem(progs, tuple(ac.state_names), sched, fb, acts)
    loop = closed_loop(ac, cs)
    assert loop is not None
    import pickle                                       # a loop sent to another process finds its kernels there
    again = pickle.loads(pickle.dumps(loop))
    y = np.append(ac.trim(ac.controls({"delta_stab": -2 * DEG})), 0.0)
    a, b = np.empty(y.size), np.empty(y.size)
    eng = np.zeros(2, bool)
    assert loop.rhs(3.5, y, eng, a) == again.rhs(3.5, y, eng, b) and np.array_equal(a, b)


def test_rhs_same_bits():
    ac, progs, sched, fb, acts = _parts()
    lo, hi = I.bound_arrays(I.model_bounds(ac, ac.state_names), ac.state_names)
    run = I._SingleRun(ac, ac.trim(ac.controls({"delta_stab": -2 * DEG})), progs, (0.0, 30.0), sched, fb, acts,
                       I.SimulationOptions())
    assert run.loop is not None
    loop, run.loop = run.loop, None
    rng = np.random.default_rng(1)
    x_trim = ac.trim(ac.controls({"delta_stab": -2 * DEG}))
    clamped = 0
    for k in range(300):
        y = np.append(x_trim + rng.normal(0, 0.2, x_trim.size) * (1 + 10 * (k % 7 == 0)), rng.normal(0, 0.1))
        y[ac.state_names.index("alpha")] = rng.uniform(lo[3] - 0.1, 70 * DEG)
        t = rng.uniform(0, 30)
        eng = rng.random(2) < 0.5
        out = np.empty(y.size)
        code = loop.rhs(t, y, eng, out)
        before = run.n_clamped
        ref = run.rhs(t, y, eng)
        assert code in (loop.OK, loop.CLAMPED)
        assert (code == loop.CLAMPED) == (run.n_clamped > before)
        clamped += code == loop.CLAMPED
        assert np.array_equal(out, ref), (k, out - ref)
    assert clamped > 0


def test_simulation_same_bits(monkeypatch):
    ac, progs, sched, fb, acts = _parts()
    x0 = ac.trim(ac.controls({"delta_stab": -2 * DEG}))
    opts = I.SimulationOptions(rtol=1e-8, atol=1e-10, sample_rate=10.0)
    a = I.simulate(ac, x0, progs, (0.0, 25.0), schedules=sched, feedback=fb, actuators=acts, options=opts)
    monkeypatch.setattr(I, "compiled_loop", lambda *args, **kw: None)
    b = I.simulate(ac, x0, progs, (0.0, 25.0), schedules=sched, feedback=fb, actuators=acts, options=opts)
    assert a.nfev == b.nfev and a.message == b.message
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u) and np.array_equal(a.t, b.t)


@pytest.mark.parametrize("method", ["dopri5", "dop853"])
def test_batch_compiled_agrees_with_numpy_batch(monkeypatch, method):
    from f4bif.simulate import integrate_batch as IB
    ac, progs, sched, fb, acts = _parts()
    x0 = ac.trim(ac.controls({"delta_stab": -2 * DEG}))
    rng = np.random.default_rng(3)
    X0 = np.tile(x0, (8, 1))
    X0[:, 0] += rng.uniform(-0.2, 0.2, 8)                # p
    X0[:, 3] += rng.uniform(-5, 25, 8) * DEG
    X0[0, 3] = 200 * DEG                                 # outside the tables from the start
    opts = IB.BatchOptions(method=method, rtol=1e-8, atol=1e-10, sample_rate=4.0)
    a = IB.simulate_batch(ac, X0, progs, (0.0, 8.0), schedules=sched, feedback=fb, actuators=acts, options=opts)
    monkeypatch.setattr(IB, "compiled_loop", lambda *args, **kw: None)
    b = IB.simulate_batch(ac, X0, progs, (0.0, 8.0), schedules=sched, feedback=fb, actuators=acts, options=opts)
    assert np.array_equal(a.status, b.status) and list(a.stop_variable) == list(b.stop_variable)
    assert a.status[0] == 1
    assert np.allclose(a.t_final, b.t_final, rtol=0, atol=1e-9)
    # the same steps up to rounding (sums in another order): agreement far inside the tolerances (where
    # a rate limit and a feedback law chatter, a 1e-15 change of the initial state moves the result by
    # ~1e-4 in either path: such runs are not compared here)
    assert np.allclose(a.x_final, b.x_final, rtol=1e-6, atol=1e-7)
    # samples are linear inside a step: a step refused in one path and taken in the other (an error norm
    # within rounding of 1) moves them by up to the interpolation error
    assert np.allclose(a.x, b.x, rtol=1e-6, atol=1e-3)
    assert np.array_equal(a.engaged_final, b.engaged_final)


def test_batch_error_against_a_tight_reference():
    """dop853 and dopri5 at rtol 1e-6 on F-4 flights (the initial conditions of benchmarks/bench_batch_sim.py)
    against single runs by scipy's DOP853 at rtol 1e-12; the batch kernels' results converge as rtol drops."""
    from f4bif.simulate import integrate_batch as IB
    ac = Aircraft.from_config(order=8)
    u = ac.controls({"delta_stab": -6 * DEG})
    x_trim = ac.trim(u, ac.default_state(alpha=12 * DEG))
    rng = np.random.default_rng(0)
    X0 = np.tile(x_trim, (3, 1))
    for name, lo, hi in (("p", -60, 60), ("q", -10, 10), ("r", -10, 10), ("alpha", -5, 10), ("beta", -8, 8)):
        X0[:, ac.state_names.index(name)] += rng.uniform(lo, hi, 3) * DEG
    t_end = 20.0
    ref = np.array([I.simulate(ac, x, u, (0.0, t_end), options=I.SimulationOptions(rtol=1e-12, atol=1e-14,
                                                                                     sample_rate=None)).x[-1]
                    for x in X0])
    err = {}
    for method in ("dopri5", "dop853"):
        for rtol in (1e-6, 1e-8):
            b = IB.simulate_batch(ac, X0, u, (0.0, t_end), options=IB.BatchOptions(method=method, rtol=rtol,
                                                                                    atol=rtol / 100))
            assert np.all(b.status == 0)
            err[method, rtol] = np.max(np.abs(b.x_final - ref))
    # V (m/s, about 100) dominates: the local tolerance there is rtol * 100. Measured: rtol 1e-6: dopri5
    # 4.8e-5, dop853 3.1e-5; rtol 1e-8: 2.6e-7 and 2.5e-6
    for method in ("dopri5", "dop853"):
        assert err[method, 1e-6] < 1e-4
        assert err[method, 1e-8] < err[method, 1e-6] / 5
