"""Single-run engine against analytic solutions: programs, feedback engagement, actuators, range events."""

import numpy as np
import pytest

from f4bif.simulate.derived import G0, derived_quantities
from f4bif.simulate.feedback import Actuator, Condition, FeedbackLaw
from f4bif.simulate.programs import (Constant, ControlPrograms, Doublet, Pulse, Ramp, Step, Sum,
                                     Table)
from f4bif.simulate.integrate import SimulationOptions, simulate
from test_simulate_models import FirstOrder, Integrator, Oscillator, Stiff


def _scaled_error(num, exact, rtol, atol):
    """Max error over the run in units of the tolerance at the solution's scale."""
    return np.max(np.abs(num - exact)) / (atol + rtol * np.max(np.abs(exact)))


@pytest.mark.parametrize("method", ["DOP853", "RK45", "Radau", "BDF"])
def test_oscillator_matches_closed_form(method):
    m = Oscillator(w=2.0, zeta=0.1)
    rtol, atol = 1e-7, 1e-9
    res = simulate(m, [1.0, 0.0], [0.3], (0.0, 10.0),
                   options=SimulationOptions(method=method, rtol=rtol, atol=atol, sample_rate=20.0))
    assert res.success and res.status == 0
    assert res.t[0] == 0.0 and res.t[-1] == pytest.approx(10.0) and res.t.size == 201
    xe, ve = m.exact(res.t, 1.0, 0.0, 0.3)
    # global error within a modest multiple of the requested local tolerance (as in scipy's tests);
    # BDF (variable order <= 5, error accumulating over 3 periods) gets a wider factor
    factor = 200 if method == "BDF" else 50
    assert _scaled_error(res.state("x"), xe, rtol, atol) < factor
    assert _scaled_error(res.state("v"), ve, rtol, atol) < factor


def test_program_shapes_and_breakpoints():
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0])
    assert np.allclose(Step(1.0, 2.0, 5.0)(t), [2, 2, 5, 5, 5, 5, 5, 5])
    assert np.allclose(Ramp(1.0, 3.0, 0.0, 4.0)(t), [0, 0, 0, 1, 2, 3, 4, 4])
    assert np.allclose(Pulse(1.0, 1.0, 3.0, base=1.0)(t), [1, 1, 4, 4, 1, 1, 1, 1])
    assert np.allclose(Doublet(1.0, 1.0, 2.0)(t), [0, 0, 2, 2, -2, -2, 0, 0])
    assert np.allclose(Table((0.0, 2.0, 4.0), (0.0, 2.0, -2.0))(t), [0, .5, 1, 1.5, 2, 1, 0, -2])
    assert np.allclose(Constant(7.0)(t), 7.0)
    s = Sum((Ramp(1.0, 3.0, 0.0, 4.0), Pulse(2.0, 0.5, 1.0)))
    assert s.breakpoints() == (1.0, 2.0, 2.5, 3.0)
    with pytest.raises(ValueError, match="times must increase"):
        Table((0.0, 2.0, 1.0), (0, 0, 0))
    with pytest.raises(ValueError, match="t1"):
        Ramp(2.0, 1.0, 0, 1)
    cp = ControlPrograms(("a", "b"), (1.0, 2.0), {"b": Step(1.0, 2.0, 3.0)})
    assert np.allclose(cp(0.5), [1, 2]) and np.allclose(cp(1.5), [1, 3])
    assert cp.sample(np.array([0.5, 1.5])).shape == (2, 2)
    with pytest.raises(KeyError, match="'c'"):
        ControlPrograms(("a", "b"), (1.0, 2.0), {"c": Constant(0.0)})


def test_ramp_into_first_order_lag():
    # tau x' = u - x with u a ramp of slope s from t0: x = s((t-t0) - tau(1 - exp(-(t-t0)/tau))) after t0
    tau, s, t0 = 0.5, 2.0, 1.0
    prog = ControlPrograms(("u",), (0.0,), {"u": Ramp(t0, 6.0, 0.0, s * 5.0)})
    res = simulate(FirstOrder(tau), [0.0], prog, (0.0, 5.0),
                   options=SimulationOptions(rtol=1e-9, atol=1e-11, sample_rate=10.0))
    tt = np.clip(res.t - t0, 0.0, None)
    exact = s * (tt - tau * (1 - np.exp(-tt / tau)))
    assert _scaled_error(res.state("x"), exact, 1e-9, 1e-11) < 50
    assert np.allclose(res.control("u"), prog.sample(res.t)[:, 0])


def test_pulse_response_exact_on_both_edges():
    # x' = u with a pulse of height 2 over [1, 1.5): x(t) = 2 * overlap
    prog = ControlPrograms(("u",), (0.0,), {"u": Pulse(1.0, 0.5, 2.0)})
    res = simulate(Integrator(), [0.0], prog, (0.0, 3.0), options=SimulationOptions(sample_rate=4.0))
    exact = 2.0 * np.clip(res.t - 1.0, 0.0, 0.5)
    assert np.max(np.abs(res.state("x") - exact)) < 1e-9


def test_latched_feedback_engages_on_condition():
    # x' = 1 - k x once x >= 1 (latched): engagement at t = 1, then x = 1/k + (1 - 1/k) exp(-k (t - 1))
    k = 3.0
    law = FeedbackLaw("u", "x", gain=-k, when=Condition("x", ">=", 1.0))
    res = simulate(Integrator(), [0.0], [1.0], (0.0, 4.0), feedback=[law],
                   options=SimulationOptions(rtol=1e-10, atol=1e-12, sample_rate=20.0))
    (ev,) = res.events
    assert ev.kind == "engage" and ev.t == pytest.approx(1.0, abs=1e-9)
    after = res.t >= 1.0
    exact = np.where(after, 1 / k + (1 - 1 / k) * np.exp(-k * (res.t - 1.0)), res.t)
    assert np.max(np.abs(res.state("x") - exact)) < 1e-8
    assert not res.engaged[res.t < 0.99, 0].any() and res.engaged[after, 0].all()
    # latched: x falls back below 1 but the law stays on
    assert res.state("x")[-1] < 0.5 and res.engaged[-1, 0]


def test_unlatched_feedback_follows_condition():
    # x' = -1 + x/4 while x >= 1 (unlatched), x' = -1 below: from x = 2, x = 4 - 2 exp(t/4) until
    # x = 1 at t = 4 ln 1.5, then x = 1 - (t - 4 ln 1.5)
    law = FeedbackLaw("u", "x", gain=0.25, when=Condition("x", ">=", 1.0, latch=False))
    res = simulate(Integrator(), [2.0], [-1.0], (0.0, 3.0), feedback=[law],
                   options=SimulationOptions(rtol=1e-10, atol=1e-12))
    ts = 4 * np.log(1.5)
    (ev,) = res.events
    assert ev.kind == "disengage" and ev.t == pytest.approx(ts, abs=1e-8)
    exact = np.where(res.t < ts, 4 - 2 * np.exp(res.t / 4), 1 - (res.t - ts))
    assert np.max(np.abs(res.state("x") - exact)) < 1e-8
    assert res.engaged[res.t < ts - 1e-6, 0].all() and not res.engaged[res.t > ts + 1e-6, 0].any()


def test_chattering_feedback_is_stopped_with_a_message():
    # x' = 1 - 2x on x >= 1, x' = 1 below: the state slides on x = 1 (a Zeno sequence of switches)
    law = FeedbackLaw("u", "x", gain=-2.0, when=Condition("x", ">=", 1.0, latch=False))
    res = simulate(Integrator(), [2.0], [1.0], (0.0, 3.0), feedback=[law],
                   options=SimulationOptions(max_switches=50))
    assert res.status == -1 and not res.success and "chattering on x" in res.message
    assert len(res.events) == 50 and res.state("x")[-1] == pytest.approx(1.0, abs=1e-6)


def test_rate_limited_actuator():
    # plant x' = u with a unit step command; actuator slews at 0.5/s (tau 0.01 s) so u = 0.5 t up to u ~ 1
    act = Actuator("u", lo=-1.0, hi=0.8, rate=0.5, tau=0.01)
    prog = ControlPrograms(("u",), (0.0,), {"u": Step(0.5, 0.0, 1.0)})
    res = simulate(Integrator(), [0.0], prog, (0.0, 3.0), actuators=[act],
                   options=SimulationOptions(rtol=1e-9, atol=1e-12, sample_rate=10.0))
    assert res.actuator_names == ("actuator_u",)
    early = res.t <= 2.0   # still slewing toward the 0.8 position limit (reached at t = 2.1)
    s = np.clip(res.t[early] - 0.5, 0, None)
    assert np.allclose(res.control("u")[early], 0.5 * s, atol=1e-9)
    assert np.allclose(res.state("x")[early], 0.25 * s ** 2, atol=1e-9)
    assert res.control("u")[-1] == pytest.approx(0.8, abs=1e-9)   # position limit holds
    assert np.max(np.abs(np.diff(res.control("u")) / np.diff(res.t))) <= 0.5 + 1e-9


def test_algebraic_position_limit():
    act = Actuator("u", lo=-0.25, hi=0.25)
    res = simulate(Integrator(), [0.0], [1.0], (0.0, 2.0), actuators=[act])
    assert res.actuator_names == () and np.allclose(res.control("u"), 0.25)
    assert res.state("x")[-1] == pytest.approx(0.5)


def test_range_event_stops_before_table_limit():
    m = Integrator(bounds={"x": (-1.0, 2.0)})
    opts = SimulationOptions(range_margin=1e-3, sample_rate=10.0)
    res = simulate(m, [0.0], [1.0], (0.0, 10.0), options=opts)
    assert res.status == 1 and res.success
    assert res.t[-1] == pytest.approx(2.0 - 1e-3, abs=1e-9)
    assert res.state("x")[-1] == pytest.approx(2.0 - 1e-3, abs=1e-9)
    assert "x = 1.999" in res.message and "upper limit" in res.message
    assert res.events[-1].kind == "range" and res.events[-1].name == "x"
    with pytest.raises(ValueError, match="outside the table range"):
        simulate(m, [3.0], [1.0], (0.0, 1.0))


def test_range_message_in_display_units():
    # a state called alpha: the message speaks degrees
    class A(Integrator):
        state_names = ("alpha",)
    m = A(bounds={"alpha": (np.radians(-90), np.radians(110))})
    res = simulate(m, [0.0], [1.0], (0.0, 10.0), options=SimulationOptions(range_margin=np.radians(0.5)))
    assert res.status == 1 and "alpha = 109.5 deg" in res.message and "110 deg" in res.message


def test_stiff_method_with_exact_jacobian():
    # a' = -1000 (a - cos t), b' = -b + a: compare Radau to a tight DOP853 reference
    prog = ControlPrograms(("u",), (0.0,), {"u": Table(tuple(np.linspace(0, 2, 21)),
                                                      tuple(np.cos(np.linspace(0, 2, 21))))})
    r1 = simulate(Stiff(), [0.0, 0.0], prog, (0.0, 2.0),
                  options=SimulationOptions(method="Radau", rtol=1e-6, atol=1e-9, sample_rate=10.0))
    assert r1.options["jacobian"] == "complex step" and r1.success
    r2 = simulate(Stiff(), [0.0, 0.0], prog, (0.0, 2.0),
                  options=SimulationOptions(method="DOP853", rtol=1e-11, atol=1e-13, sample_rate=10.0))
    assert np.max(np.abs(r1.x - r2.x)) < 1e-5
    assert r1.nfev < r2.nfev


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="method"):
        SimulationOptions(method="Euler")
    with pytest.raises(ValueError, match="x0 has shape"):
        simulate(Oscillator(), [0.0], [0.0], (0, 1))
    with pytest.raises(ValueError, match="t_span"):
        simulate(Oscillator(), [0.0, 0.0], [0.0], (1, 0))
    with pytest.raises(KeyError, match="'y'"):
        simulate(Oscillator(), [0.0, 0.0], [0.0], (0, 1), feedback=[FeedbackLaw("u", "y", 1.0)])


def test_derived_quantities_level_climb_and_turn():
    names = ("p", "q", "r", "alpha", "beta", "V", "phi", "theta")
    V, a = 150.0, 0.2
    # steady level flight at alpha: theta = alpha, n_z = cos(theta) in body axes, gamma = 0
    x = np.array([0, 0, 0, a, 0, V, 0, a])
    d = derived_quantities(names, x, np.zeros(8))
    assert d["gamma"] == pytest.approx(0.0, abs=1e-15) and d["h_dot"] == pytest.approx(0.0, abs=1e-12)
    assert d["n_z"] == pytest.approx(np.cos(a)) and d["n_x"] == pytest.approx(np.sin(a))
    # steady straight climb: gamma = theta - alpha
    x = np.array([0, 0, 0, 0.1, 0, V, 0, 0.3])
    d = derived_quantities(names, x, np.zeros(8))
    assert d["gamma"] == pytest.approx(0.2) and d["h_dot"] == pytest.approx(V * np.sin(0.2))
    # level coordinated turn at bank phi, alpha = beta = theta = 0: n_z = 1/cos(phi), n_y = 0
    phi = np.radians(60)
    om = G0 * np.tan(phi) / V
    x = np.array([0, om * np.sin(phi), om * np.cos(phi), 0, 0, V, phi, 0])
    d = derived_quantities(names, x, np.zeros(8))
    assert d["n_z"] == pytest.approx(2.0) and d["n_y"] == pytest.approx(0.0, abs=1e-12)
    # held states come from `fixed`; missing ones give no derived quantities
    d = derived_quantities(names[:5], x[:5], np.zeros(5), {"V": V, "phi": phi, "theta": 0.0})
    assert d["n_z"] == pytest.approx(2.0)
    assert derived_quantities(names[:5], x[:5], np.zeros(5)) == {}


def test_derived_from_pitch_up_kinematics():
    # pure pull-up: alpha' at fixed V in level attitude adds V alpha'/g to n_z (w-dot term)
    names = ("p", "q", "r", "alpha", "beta", "V", "phi", "theta")
    V = 100.0
    x = np.array([0, 0, 0, 0, 0, V, 0, 0])
    xd = np.array([0, 0, 0, -0.5, 0, 0, 0, 0])
    d = derived_quantities(names, x, xd)
    assert d["n_z"] == pytest.approx(1.0 + 0.5 * V / G0)


def test_model_range_error_becomes_a_stop():
    # a model that only says so by raising (no state_bounds): the run ends cleanly, naming the state
    from f4bif.model import OutOfTableRange

    class Raising(Integrator):
        def f(self, x, u):
            if np.real(np.asarray(x)[..., 0]).max() > 2.0:
                raise OutOfTableRange("x", float(np.real(np.asarray(x)[..., 0]).max()), -1.0, 2.0)
            return super().f(x, u)
    res = simulate(Raising(), [0.0], [1.0], (0.0, 10.0), options=SimulationOptions(sample_rate=10.0))
    assert res.status == 1 and res.success and res.events[-1].kind == "model-range"
    assert "left its table range in x" in res.message
    assert res.t[-1] <= 2.0 + 1e-9 and res.state("x")[-1] == pytest.approx(res.t[-1])


def test_stiff_method_falls_back_when_a_schedule_is_not_complex_safe():
    class RealOnly:
        def apply(self, x, u):
            x = np.asarray(x)
            if np.iscomplexobj(x):
                raise TypeError("real input only")
            u = np.array(u, dtype=float, copy=True)
            u[..., 0] = 1.0
            return u
    res = simulate(Integrator(), [0.0], [0.0], (0.0, 1.0), schedules=[RealOnly()],
                   options=SimulationOptions(method="Radau", rtol=1e-8, atol=1e-10))
    assert res.options["jacobian"].startswith("finite differences")
    assert res.state("x")[-1] == pytest.approx(1.0, abs=1e-7)


def test_transition_and_departure_measures_on_constructed_histories():
    from f4bif.simulate.integrate import SimulationResult
    from f4bif.simulate.metrics import departure, transition
    names = ("p", "q", "r", "alpha", "beta", "V", "phi", "theta")
    t = np.linspace(0, 60, 601)
    x = np.zeros((t.size, 8))
    D = np.pi / 180
    # alpha rises to 45 deg and rings down from a 55 deg peak; V falls from 130 to 80 m/s
    x[:, 3] = np.where(t < 10, 10 * D, (45 + 10 * np.exp(-(t - 10) / 3) * np.cos((t - 10) / 3)) * D)
    x[:, 5] = 80 + 50 * np.exp(-t / 5)
    res = SimulationResult(t=t, x=x, u=np.zeros((t.size, 5)), state_names=names, control_names=("a",) * 5)
    tr = transition(res, alpha_min=40 * D)
    assert tr.reached and tr.symmetric and tr.t_cross == pytest.approx(10.0)
    assert np.degrees(tr.alpha_max) == pytest.approx(55.0) and np.degrees(tr.alpha_final) == pytest.approx(45.0, abs=1e-3)
    assert np.degrees(tr.overshoot) == pytest.approx(10.0, abs=1e-3) and tr.V_drop == pytest.approx(50.0, abs=0.1)
    # a growing roll oscillation (|p| 20 deg/s near t = 30 s), |beta| 15 deg near t = 45 s: wing rock, then
    # departure; no spin
    x2 = x.copy()
    x2[:, 0] = 40 * D * (t / 60) * np.sin(2 * t)
    x2[:, 4] = 20 * D * (t / 60) * np.sin(2 * t + 1)
    dep = departure(SimulationResult(t=t, x=x2, u=res.u, state_names=names, control_names=res.control_names))
    assert dep.departed and not dep.spin and dep.t_wing_rock < dep.t_departure
    assert dep.t_wing_rock == pytest.approx(30.0, abs=1.5) and dep.t_departure == pytest.approx(45.0, abs=1.5) and "beta" in dep.reason
