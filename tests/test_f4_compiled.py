"""The F-4 definition (f4bif/data/aircraft/f4) on the compiled path (f4bif/aircraft/compiled.py): wind axes,
Cm_adot times alpha-dot, the thrust-vectoring nozzle, the yaw damper's lag states and the declared orders 5,
7, 8 and 10, against the Python path (`FlightModel.rhs_python`) at random states: f, the exact Jacobians and
the continuation system of `as_system`."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.aircraft import FlightModel, load
from f4bif.continuation.system import complex_step_jacobian
from f4bif.model import Aircraft
from support.f4_points import random_state

D = np.pi / 180
ORDERS = (8, 5, 7, 10)
N_STATES = 40


@pytest.fixture(scope="module")
def model():
    m = FlightModel(load("f4"))
    assert m.compiled is not None, m.compiled_note
    assert m.compiled.ensure(), m.compiled.note
    return m


def _points(m: FlightModel, order: int, n: int = N_STATES, seed: int = 0):
    """(state vector of the order, controls, params) over the tables (alpha -89 ... 109 deg, |beta| < 29.5 deg)
    and the controls' travel, with the c.g. and the yaw damper's gains varied."""
    rng = np.random.default_rng(seed + order)
    out = []
    for _ in range(n):
        x = random_state(rng)
        c = {n_: rng.uniform(*ct.travel) for n_, ct in m.d.controls.items()}
        p = m.params({"xcg": rng.uniform(-0.05, 0.05), "yaw_rate_gain": rng.uniform(0, 2),
                      "washout_tau": rng.uniform(0.5, 2), "actuator_tau": rng.uniform(0.02, 0.1)})
        out.append((np.array([x[k] for k in m.state_names(order)]), c, p))
    return out


def _close(a, b, rtol=1e-13):
    """Entry-wise relative agreement, each entry also against a tenth of its row's largest (an entry
    that cancels to rounding, such as d beta-dot / d delta_stab through alpha-dot, ~1e-18 in a row of 1e-2,
    is compared on the scale of its neighbours)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    scale = np.abs(b) + 0.1 * np.max(np.abs(b), axis=-1, keepdims=True) + 1e-300
    return float(np.max(np.abs(a - b) / scale)) <= rtol


def _vec(m, c, p):
    ca = m.compiled
    return np.array([c[k] for k in ca.control_names]), np.array([p[k] for k in ca.param_names])


def test_compiled_note(model):
    assert model.compiled.note == "compiled"
    again = FlightModel(load("f4"))              # this process has the kernel: compiled at once
    assert again.compiled_note == "compiled"
    assert all(model.compiled.order_map(o) is not None for o in ORDERS)


@pytest.mark.parametrize("order", ORDERS)
def test_values_and_jacobians_match_the_python_path(model, order):
    m, ca = model, model.compiled
    for k, (x, c, p) in enumerate(_points(m, order)):
        u, pv = _vec(m, c, p)
        ref = np.asarray(m.rhs_python(list(x), c, p, order))
        for got in (m.rhs(list(x), c, p, order=order), m.rhs(x, c, p, order=order), ca.f_order(order, x, u, pv)):
            assert got.shape == ref.shape
            assert _close(got, ref)
        Jx = complex_step_jacobian(lambda z, c=c, p=p: np.asarray(m.rhs_python(list(z), c, p, order)), x)
        assert _close(ca.jac_x_order(order, x, u, pv), Jx)
        if k < 8:
            Ju = complex_step_jacobian(lambda z, x=x, p=p: np.asarray(
                m.rhs_python(list(x), dict(zip(ca.control_names, z)), p, order)), u)
            Jp = complex_step_jacobian(lambda z, x=x, c=c: np.asarray(
                m.rhs_python(list(x), c, dict(zip(ca.param_names, z)), order)), pv)
            assert _close(ca.jac_u_order(order, x, u, pv), Ju)
            assert _close(ca.jac_p_order(order, x, u, pv), Jp)
            xc = x.astype(complex)
            xc[3] += 1e-30j
            cc = {k_: v + 1e-30j for k_, v in c.items()}
            refc = np.asarray(m.rhs_python(list(xc), cc, p, order))
            gotc = m.rhs(list(xc), cc, p, order=order)
            assert np.iscomplexobj(gotc) and _close(gotc.real, refc.real) and _close(gotc.imag, refc.imag)


@pytest.mark.parametrize("order,free", [(8, "delta_stab"), (5, "delta_a"), (7, "thrust"), (10, "yaw_rate_gain")])
def test_continuation_system_matches_the_python_path(model, order, free):
    fast = model.as_system(free, order=order)
    slow = FlightModel(model.d, compiled=False).as_system(free, order=order)
    assert fast.jac_x is not None and slow.jac_x is None
    for x, c, p in _points(model, order, n=12, seed=7):
        par = np.array([c[free] if free in c else p[free]])
        assert _close(fast.f(x, par), slow.f(x, par))
        assert _close(fast.dfdx(x, par), slow.dfdx(x, par))
        assert _close(fast.dfdp(x, par).T, slow.dfdp(x, par).T)      # the column on its own scale
        assert _close(fast.f(x.astype(complex), par), slow.f(x, par))
    lo, hi = fast.state_bounds
    assert np.array_equal(lo, slow.state_bounds[0]) and np.array_equal(hi, slow.state_bounds[1])


def test_order_eight_equals_the_hand_coded_compiled_model(model):
    """The declarative F-4 at order 8 and the built-in compiled F-4 (f4bif.model): the same f and jac_x."""
    ac = Aircraft.from_config(order=8)
    ca = model.compiled
    _, pv = _vec(model, model.controls(), model.params())
    for x, c, _ in _points(model, 8, n=10, seed=3):
        u = np.array([c[k] for k in ca.control_names])
        ref, Jref = ac.f(x, u), ac.jac_x(x, u)
        assert np.linalg.norm(ca.f_order(8, x, u, pv) - ref) <= 1e-13 * np.linalg.norm(ref)
        assert np.linalg.norm(ca.jac_x_order(8, x, u, pv) - Jref) <= 1e-13 * np.linalg.norm(Jref)


def test_outside_the_tables_raises_as_the_python_path(model):
    x = np.array([0.0, 0.0, 0.0, 120 * D, 0.0, 150.0, 0.0, 0.0])
    with pytest.raises(Exception) as slow:
        model.rhs_python(list(x), model.controls(), model.params(), 8)
    with pytest.raises(type(slow.value)):
        model.rhs(x, model.controls(), model.params(), order=8)


def test_alphadot_force_terms_and_a_constant_lag_time_compile(tmp_path):
    """A variant of f4 with alpha-dot terms in CL, CD and CY (alpha-dot solved from the alpha equation) and the
    actuator's time constant written as a time: compiled, and equal to the Python path at orders 8 and 10."""
    src = load("f4").path
    data = (src / "../../f4j").resolve()
    text = (src / "aircraft.yaml").read_text(encoding="utf-8").replace("../../f4j/", f"{data}/")
    text = text.replace("CL: [CL_0,", "CL: [{constant: 3.0, times: [alphadot_hat]}, "
                                      "{table: CL_q, constant: 0.02, times: [alphadot/1rad/s]}, CL_0,")
    text = text.replace("CD: [CD_0,", "CD: [{constant: 0.5, times: [alphadot_hat]}, CD_0,")
    text = text.replace("CY: [", "CY: [{constant: 0.1, times: [alphadot_hat]}, ")
    text = text.replace("tau: actuator_tau", "tau: 0.04 s")
    (tmp_path / "f4v").mkdir()
    (tmp_path / "f4v" / "aircraft.yaml").write_text(text, encoding="utf-8")
    m = FlightModel(load(str(tmp_path / "f4v")))
    assert m.alphadot_forces
    assert m.compiled is not None and m.compiled.ensure(), m.compiled.note
    ca = m.compiled
    for order in (8, 10):
        for x, c, p in _points(m, order, n=15, seed=5):
            u, pv = _vec(m, c, p)
            ref = np.asarray(m.rhs_python(list(x), c, p, order))
            assert _close(ca.f_order(order, x, u, pv), ref)
            Jx = complex_step_jacobian(lambda z, c=c, p=p, o=order: np.asarray(m.rhs_python(list(z), c, p, o)), x)
            assert _close(ca.jac_x_order(order, x, u, pv), Jx)
        assert abs(ca.f_order(order, x, u, pv)[3] - model_free_alpha_dot(x, c, p, order)) > 1e-9


def model_free_alpha_dot(x, c, p, order):
    """alpha-dot of the unmodified f4 (the alpha-dot terms do act)."""
    return FlightModel(load("f4"), compiled=False).rhs_python(list(x), c, p, order)[3]
