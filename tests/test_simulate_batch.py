"""Batch simulation: RK4 and per-trajectory Dormand-Prince against closed forms, range stops, schedules."""

import numpy as np
import pytest

from f4bif.simulate.feedback import Condition, FeedbackLaw
from f4bif.simulate.integrate import SimulationOptions, simulate
from f4bif.simulate.integrate_batch import BatchOptions, VectorSchedule, simulate_batch
from f4bif.simulate.programs import ControlPrograms, Pulse, Step
from test_simulate_models import Integrator, Oscillator


def _ics(N, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1, 1, N), rng.uniform(-2, 2, N)])


def test_rk4_batch_matches_closed_form():
    m = Oscillator(w=2.0, zeta=0.1)
    X0 = _ics(200)
    res = simulate_batch(m, X0, [0.3], (0.0, 5.0), options=BatchOptions(method="rk4", dt=0.01, sample_rate=2.0))
    xe, ve = m.exact(5.0, X0[:, 0], X0[:, 1], 0.3)
    # RK4 global error ~ C (w dt)^4 w T: about 1e-8 here
    assert np.max(np.abs(res.x_final[:, 0] - xe)) < 1e-7
    assert np.max(np.abs(res.x_final[:, 1] - ve)) < 1e-7
    assert np.all(res.status == 0) and np.allclose(res.t_final, 5.0)
    assert res.n_steps == 500 and res.n_rhs == 2000
    assert res.x.shape == (11, 200, 2) and np.allclose(res.t, np.arange(11) * 0.5)
    xs, _ = m.exact(res.t[:, None], X0[None, :, 0], X0[None, :, 1], 0.3)
    # samples interpolate linearly inside one 0.01 s step: error <= max|x''| dt^2 / 8
    assert np.max(np.abs(res.x[:, :, 0] - xs)) < 4 * 2.5 * 0.01 ** 2 / 8 + 1e-7


def test_dopri5_batch_per_trajectory_steps():
    m = Oscillator(w=2.0, zeta=0.1)
    X0 = _ics(50, seed=1) * np.linspace(0.01, 10, 50)[:, None]   # amplitudes over three decades
    rtol, atol = 1e-8, 1e-10
    res = simulate_batch(m, X0, [0.0], (0.0, 5.0), options=BatchOptions(method="dopri5", rtol=rtol, atol=atol))
    xe, ve = m.exact(5.0, X0[:, 0], X0[:, 1], 0.0)
    err = np.abs(res.x_final[:, 0] - xe) / (atol + rtol * np.max(np.abs(X0), axis=1))
    assert np.max(err) < 100
    assert np.allclose(res.t_final, 5.0, atol=1e-12)


def test_batch_agrees_with_single_run_through_programs_and_feedback():
    m = Integrator()
    prog = ControlPrograms(("u",), (0.0,), {"u": Step(0.2, 0.0, 1.0)})
    law = FeedbackLaw("u", "x", gain=-3.0, when=Condition("x", ">=", 0.5))
    X0 = np.array([[0.0], [0.1], [0.3]])
    b = simulate_batch(m, X0, prog, (0.0, 2.0), feedback=[law], options=BatchOptions(method="rk4", dt=1e-3))
    for i in range(3):
        s = simulate(m, X0[i], prog, (0.0, 2.0), feedback=[law],
                     options=SimulationOptions(rtol=1e-10, atol=1e-12))
        # the batch decides engagement after each step: error of order gain * dt * x
        assert b.x_final[i, 0] == pytest.approx(s.x[-1, 0], abs=5e-3)
    assert b.engaged_final.all()


def test_pulse_in_batch_is_exact_at_its_edges():
    prog = ControlPrograms(("u",), (0.0,), {"u": Pulse(0.333, 0.5, 2.0)})
    b = simulate_batch(Integrator(), np.zeros((4, 1)), prog, (0.0, 2.0), options=BatchOptions(method="rk4", dt=0.1))
    assert np.allclose(b.x_final[:, 0], 1.0, atol=1e-12)


def test_range_stop_freezes_trajectory_and_names_state():
    m = Integrator(bounds={"x": (-1.0, 1.0)})
    X0 = np.array([[0.0], [0.5], [-0.5]])
    res = simulate_batch(m, X0, [1.0], (0.0, 2.0),
                         options=BatchOptions(method="rk4", dt=0.01, range_margin=0.1, sample_rate=10.0))
    assert res.status.tolist() == [1, 1, 1] and list(res.stop_variable) == ["x", "x", "x"]
    # each stops at its last state inside [-0.9, 0.9], within one step of where it crosses 0.9
    assert np.all(res.x_final[:, 0] <= 0.9) and np.allclose(res.x_final[:, 0], 0.9, atol=0.011)
    assert np.allclose(res.t_final, [0.9, 0.4, 1.4], atol=0.011)
    # frozen on the sample grid after the stop
    assert np.all(res.x[-5:, 0, 0] == res.x_final[0, 0])


def test_vector_schedule_equals_schedule_apply():
    from f4bif.tailoring.schedule import Schedule
    bp = np.radians(np.linspace(18.6, 42.0, 12))
    vals = np.radians(np.linspace(0.0, 20.0, 12) ** 1.2 / 20 ** 0.2)
    names = ("p", "q", "r", "alpha", "beta", "V", "phi", "theta")
    for blend in (0.0, np.radians(2.0)):
        s = Schedule("delta_tv", "alpha", bp, vals, kind="cubic", blend=blend)
        vs = VectorSchedule(s)
        rng = np.random.default_rng(3)
        X = np.zeros((400, 8))
        X[:, names.index("alpha")] = np.radians(rng.uniform(0.0, 60.0, 400))
        U = np.tile([0.1, 0.0, 0.0, 6e4, 0.05], (400, 1))
        ref = np.stack([s.apply(X[i], U[i]) for i in range(400)])
        assert np.allclose(vs.apply(X, U), ref, rtol=0, atol=1e-14)


def test_batch_bad_input():
    with pytest.raises(ValueError, match="batch method"):
        BatchOptions(method="euler")
    with pytest.raises(ValueError, match="X0 has shape"):
        simulate_batch(Oscillator(), np.zeros((3, 3)), [0.0], (0, 1))


class DoubleWell:
    """x'' = x - x^3 - c x': stable equilibria (+-1, 0), saddle at 0."""

    state_names = ("x", "v")
    control_names = ("u",)
    n = 2
    state_bounds = None

    def f(self, x, u):
        x = np.asarray(x)
        return np.stack([x[..., 1], x[..., 0] - x[..., 0] ** 3 - 0.5 * x[..., 1]], axis=-1)


def test_basin_map_of_a_double_well():
    from f4bif.simulate.basins import UNSETTLED, basin_map
    m = DoubleWell()
    att = {"right": np.array([1.0, 0.0]), "left": np.array([-1.0, 0.0])}
    bm = basin_map(m, [0.0, 0.0], {"x": (-1.35, 1.35, 10), "v": (-0.1, 0.1, 3)}, [0.0], (0.0, 40.0), att,
                   scale=[0.01, 0.01], options=BatchOptions(method="rk4", dt=0.02))
    g = bm.grid()
    assert g.shape == (10, 3)
    # below the saddle's energy (|x0| < sqrt(2), small v0) a trajectory stays in its own well
    xs = np.linspace(-1.35, 1.35, 10)
    assert all(g[i, j] == ("right" if xs[i] > 0 else "left") for i in range(10) for j in range(3))
    assert bm.fractions() == {"left": 0.5, "right": 0.5} and np.max(bm.distance) < 0.01
    # nothing is near an attractor that is not there
    from f4bif.simulate.basins import classify
    labels, _ = classify(bm.batch, {"far": np.array([5.0, 0.0])}, scale=[0.01, 0.01])
    assert set(labels) == {UNSETTLED}


def test_dopri5_is_the_default_and_handles_programs():
    # x' = u with a pulse: the adaptive steps stop at the program's corners, so the answer is exact
    prog = ControlPrograms(("u",), (0.0,), {"u": Pulse(0.333, 0.5, 2.0)})
    b = simulate_batch(Integrator(), np.zeros((3, 1)), prog, (0.0, 2.0))
    assert b.options["method"] == "dopri5" and np.allclose(b.x_final[:, 0], 1.0, atol=1e-12)


def test_dopri5_first_same_as_last_restarts_at_a_program_step():
    # six new stages per step attempt, plus one fresh first stage per program segment (two here):
    # a first stage carried over the step at t = 1.234 would be stale and cost rejected steps
    m = Oscillator(w=2.0, zeta=0.1)
    prog = ControlPrograms(("u",), (0.0,), {"u": Step(1.234, 0.0, 1.0)})
    b = simulate_batch(m, np.zeros((2, 2)), prog, (0.0, 3.0), options=BatchOptions(rtol=1e-8, atol=1e-10))
    assert b.n_rhs == 6 * b.n_steps + 2
    x_e, v_e = m.exact(3.0 - 1.234, 0.0, 0.0, 1.0)
    assert np.allclose(b.x_final, [[x_e, v_e]] * 2, atol=1e-7)


def test_dop853_batch_against_the_closed_form_and_dopri5():
    m = Oscillator(w=2.0, zeta=0.1)
    X0 = _ics(50, seed=1) * np.linspace(0.01, 10, 50)[:, None]   # amplitudes over three decades
    rtol, atol = 1e-8, 1e-10
    res = simulate_batch(m, X0, [0.0], (0.0, 5.0), options=BatchOptions(method="dop853", rtol=rtol, atol=atol))
    xe, ve = m.exact(5.0, X0[:, 0], X0[:, 1], 0.0)
    err = np.abs(res.x_final[:, 0] - xe) / (atol + rtol * np.max(np.abs(X0), axis=1))
    assert np.max(err) < 100
    assert np.allclose(res.t_final, 5.0, atol=1e-12) and res.options["method"] == "dop853"
    # twelve evaluations per accepted step (the 13th is the next step's first), eleven per refused one,
    # one first stage: at most 12 per attempt
    assert res.n_rhs <= 12 * res.n_steps + 1
    d5 = simulate_batch(m, X0, [0.0], (0.0, 5.0), options=BatchOptions(method="dopri5", rtol=rtol, atol=atol))
    # the 8th-order pair needs far fewer steps and evaluations at this tolerance
    assert res.n_steps < d5.n_steps / 3 and res.n_rhs < d5.n_rhs / 1.5


def test_dop853_samples_are_cubic_hermite_inside_a_step():
    m = Oscillator(w=2.0, zeta=0.1)
    X0 = _ics(20, seed=2)
    err = {}
    for method in ("dop853", "dopri5"):
        res = simulate_batch(m, X0, [0.3], (0.0, 5.0),
                             options=BatchOptions(method=method, rtol=1e-9, atol=1e-11, sample_rate=20.0))
        xs, _ = m.exact(res.t[:, None], X0[None, :, 0], X0[None, :, 1], 0.3)
        err[method] = np.max(np.abs(res.x[:, :, 0] - xs))
        assert np.allclose(res.x[0], X0) and np.allclose(res.x[-1], res.x_final, atol=1e-12)
        if method == "dop853":
            # cubic Hermite: error <= h^4 / 384 max|x|, |x| <= w^4 |x - u| (amplitude below 2.5);
            # h: 1.5 times the mean step (about 0.17 s: 6.6e-5 measured against a bound of 4e-4)
            h = 1.5 * 5.0 / res.n_steps
            assert err[method] < h ** 4 / 384 * 2.0 ** 4 * 2.5
    # dopri5 interpolates linearly inside its (seven times shorter) steps: several times the error
    assert err["dop853"] < err["dopri5"] / 3


def test_largest_step_defaults_by_method():
    assert BatchOptions().step_max == 0.1 and BatchOptions(method="dop853").step_max == 1.0
    assert BatchOptions(method="dop853", h_max=0.25).step_max == 0.25
    with pytest.raises(ValueError, match="h_max"):
        BatchOptions(h_max=0.0)
    with pytest.raises(ValueError, match="dop853"):
        BatchOptions(method="dop54")


@pytest.mark.parametrize("method", ["dopri5", "dop853"])
def test_batch_with_feedback_agrees_with_single_run(method):
    m = Oscillator(w=2.0, zeta=0.1)
    law = FeedbackLaw("u", "v", gain=-0.5, when=Condition("x", ">=", 0.4, latch=True))
    X0 = np.array([[0.0, 0.0], [0.1, -0.2], [-0.3, 0.5]])
    prog = ControlPrograms(("u",), (0.0,), {"u": Step(1.234, 0.0, 1.0)})
    b = simulate_batch(m, X0, prog, (0.0, 6.0), feedback=[law],
                       options=BatchOptions(method=method, rtol=1e-10, atol=1e-12, h_max=0.002))
    for i in range(3):
        s = simulate(m, X0[i], prog, (0.0, 6.0), feedback=[law], options=SimulationOptions(rtol=1e-11, atol=1e-13))
        # engagement decided after each step of at most 2 ms: error ~ gain * h * |v|
        assert np.max(np.abs(b.x_final[i] - s.x[-1])) < 2e-4
    assert b.engaged_final[1:].all()
