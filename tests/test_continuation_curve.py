"""Tests of the generic pseudo-arclength tracer and of ContinuationOptions."""

import math

import numpy as np
import pytest

from f4bif.continuation.curve import trace_curve
from f4bif.continuation.options import ContinuationOptions, Detection
from f4bif.results import PointType


def circle():
    G = lambda y: np.array([y[0] ** 2 + y[1] ** 2 - 1.0])
    J = lambda y: np.array([[2 * y[0], 2 * y[1]]])
    return G, J


def test_options_validation_names_both_values():
    with pytest.raises(ValueError, match=r"`ds_max` \(0.1\).*`ds` \(0.5\)"):
        ContinuationOptions(ds=0.5)
    with pytest.raises(ValueError, match=r"`p_min` \(2.0\).*`p_max` \(1.0\)"):
        ContinuationOptions(p_min=2.0, p_max=1.0)
    with pytest.raises(ValueError, match="unknown point type 'XX'"):
        ContinuationOptions(detect=["XX"])
    with pytest.raises(ValueError, match="unknown key"):
        ContinuationOptions.from_dict({"ds": 0.01, "dss": 1})
    o = ContinuationOptions(detect=["lp", "HB"], detection="estimate")
    assert o.detect == frozenset({PointType.LP, PointType.HB})
    assert o.detection is Detection.ESTIMATE
    assert ContinuationOptions.from_dict(o.to_dict()) == o


def test_circle_closes_with_exact_points():
    G, J = circle()
    r = trace_curve(G, J, [1.0, 0.0], ContinuationOptions(ds=0.05, ds_max=0.2, max_steps=500))
    assert r.stop_reason == "closed loop"
    assert np.max(np.abs(np.hypot(r.y[:, 0], r.y[:, 1]) - 1.0)) < 1e-10
    # it went round once: the arclength is 2 pi plus less than one step
    assert 2 * math.pi <= r.arclength[-1] < 2 * math.pi + 0.2
    # tangents are unit, tangent to the circle and consistently oriented
    assert np.allclose(np.linalg.norm(r.tangent, axis=1), 1.0)
    assert np.max(np.abs(np.sum(r.tangent * r.y, axis=1))) < 1e-8
    assert np.all(np.sum(r.tangent[1:] * r.tangent[:-1], axis=1) > 0)


def test_fold_is_passed_and_end_placed_on_bound():
    G = lambda y: np.array([y[1] - y[0] ** 2])
    J = lambda y: np.array([[-2 * y[0], 1.0]])
    o = ContinuationOptions(ds=0.05, ds_max=0.2, p_min=-1.0, p_max=2.0)
    r = trace_curve(G, J, [1.0, 1.0], o, direction=-1, events={"lp": lambda y, t, Jy: t[-1]})
    assert r.stop_reason == "p_max (2) reached"
    assert r.y[-1, 1] == pytest.approx(2.0, abs=1e-9)
    assert r.y[-1, 0] == pytest.approx(-math.sqrt(2.0), abs=1e-8)   # came round the fold
    assert [e.name for e in r.events] == ["lp"]
    assert np.all(r.y[:, 1] >= -1e-12)


def test_vertical_segment_parameter_constant_states_move():
    # G = [x2 - sin x1, p - w(x1)] with w flat on [-1, 1]: an exactly vertical piece of the curve
    def w(x):
        return np.where(np.abs(x) <= 1, 0.0, np.sign(x) * (np.abs(x) - 1) ** 3)

    def dw(x):
        return np.where(np.abs(x) <= 1, 0.0, 3 * (np.abs(x) - 1) ** 2)

    G = lambda y: np.array([y[1] - np.sin(y[0]), y[2] - w(y[0])])
    J = lambda y: np.array([[-np.cos(y[0]), 1.0, 0.0], [-dw(y[0]), 0.0, 1.0]])
    o = ContinuationOptions(ds=0.05, ds_max=0.1, p_min=-0.5, p_max=0.5, max_steps=400)
    r = trace_curve(G, J, [-1.5, math.sin(-1.5), w(-1.5)], o, direction=+1)
    assert r.stop_reason == "p_max (0.5) reached"
    inside = np.abs(r.y[:, 0]) < 0.99
    assert inside.sum() > 10                                  # many points on the vertical piece
    assert np.max(np.abs(r.y[inside, 2])) < 1e-10             # parameter constant there ...
    assert np.ptp(r.y[inside, 0]) > 1.8                       # ... while the states move
    assert np.max(np.abs(r.y[:, 1] - np.sin(r.y[:, 0]))) < 1e-9


def test_stop_callable_and_ds_min_failure():
    G, J = circle()
    r = trace_curve(G, J, [1.0, 0.0], ContinuationOptions(ds=0.05, ds_max=0.1),
                    stop=lambda y: "left box" if y[0] < 0 else None)
    assert r.stop_reason == "left box"
    assert np.all(r.y[:, 0] >= 0)
    # a curve with a jump at x = 1: the corrector lands on the far piece, is refused, the step shrinks
    G2 = lambda y: np.array([y[1] - y[0] - (5.0 if y[0] >= 1 else 0.0)])
    J2 = lambda y: np.array([[-1.0, 1.0]])
    r2 = trace_curve(G2, J2, [0.0, 0.0], ContinuationOptions(ds=0.05, ds_max=0.1, ds_min=1e-5))
    assert r2.stop_reason.startswith("step below ds_min (1e-05)")
    assert 1.0 - 1e-4 < r2.y[-1, 0] < 1.0
    assert np.all(np.abs(r2.y[:, 1] - r2.y[:, 0]) < 1e-12)


def test_monitor_hook_and_max_steps():
    G, J = circle()
    seen = []
    r = trace_curve(G, J, [1.0, 0.0], ContinuationOptions(ds=0.01, ds_max=0.01, max_steps=7),
                    monitor=lambda y, t, Jy: (seen.append(1), float(y[0]))[1])
    assert r.stop_reason == "max_steps (7) reached"
    assert r.n_points == 8 and len(seen) == 8
    assert r.monitor == pytest.approx(list(r.y[:, 0]))
    assert r.jac.shape == (8, 1, 2) and np.allclose(r.jac[3], J(r.y[3]))
    # equal steps of 0.01 along the circle (ds_max = ds), start direction: parameter (y[1]) increasing
    assert np.allclose(np.diff(r.arclength), 0.01, rtol=1e-4)
    assert r.y[1, 1] > 0


def test_closed_loop_equilibrium_branch_traced_once():
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.continuation.system import ODESystem
    # isola x^2 + p^2 = 1 (with a stable extra state)
    s = ODESystem(lambda x, p: np.array([x[0] ** 2 + p[0] ** 2 - 1.0, -x[1]]), 2, 1)
    b = continue_equilibrium(s, [0.0, 0.0], [1.0], 0, ContinuationOptions(ds=0.05, ds_max=0.1))
    assert b.stop_reason == "+1: closed loop"
    lps = sorted(sp.parameter["p0"] for sp in b.special_points if sp.type == PointType.LP)
    assert lps == pytest.approx([-1.0, 1.0], abs=1e-9)
