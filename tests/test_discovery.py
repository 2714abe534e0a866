"""Discovery of disconnected branches from seeds: isolas, mirror images, branch points, stable ids."""

import numpy as np
import pytest

from f4bif.continuation.discovery import discover_branches
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.results import PointType

OPT = ContinuationOptions(ds=0.02, ds_max=0.1, max_steps=300)
MIRROR = (lambda x: np.array([-x[0], x[1]]), lambda p: np.array(p))


def isolas():
    # x1 = 0 for every p, plus two circles (isolas) of radius 1/2 about x1 = +-2, p = 0: mirror images
    def f(x, p):
        a = p[0]
        return np.array([x[0] * ((x[0] - 2) ** 2 + a * a - 0.25) * ((x[0] + 2) ** 2 + a * a - 0.25),
                         -x[1] + x[0] ** 2])
    return ODESystem(f, 2, 1, symmetry=MIRROR, state_bounds=(np.array([-3.0, -1.0]), np.array([3.0, 10.0])))


def test_isolas_and_their_mirror_images():
    stats = {}
    bs = discover_branches(isolas(), 0, (-1.0, 1.0), OPT, n_seeds=32, n_par=5, stats=stats)
    assert [b.id for b in bs] == ["0", "1", "1m"]
    line, circ, circ_m = bs
    assert np.all(line.states[:, 0] == 0.0) and line.parameter.min() == pytest.approx(-1.0)
    assert circ.stop_reason.endswith("closed loop")
    r = np.hypot(np.abs(circ.states[:, 0]) - 2.0, circ.parameter)
    assert np.max(np.abs(r - 0.5)) < 1e-9
    lps = sorted(sp.parameter["p0"] for sp in circ.special_points if sp.type == PointType.LP)
    assert lps == pytest.approx([-0.5, 0.5], abs=1e-9)
    assert np.allclose(circ_m.states[:, 0], -circ.states[:, 0]) and circ_m.options["mirror_of"] == circ.id
    assert {np.sign(circ.states[0, 0]), np.sign(circ_m.states[0, 0])} == {-1.0, 1.0}
    # only two continuations were run: the second isola was recognised as a mirror image
    assert stats["continued"] == 2 and stats["branches"] == 3 and stats["newton_converged"] > 0
    assert stats["time_total_s"] > 0
    # deterministic ids and points for the same seed
    again = discover_branches(isolas(), 0, (-1.0, 1.0), OPT, n_seeds=32, n_par=5)
    assert [b.id for b in again] == [b.id for b in bs]
    assert all(np.array_equal(a.states, b.states) for a, b in zip(again, bs))


def test_known_branches_are_skipped_and_mirrors_optional():
    s = isolas()
    line = continue_equilibrium(s, [0.0, 0.0], [0.0], 0, OPT.replace(p_min=-1.0, p_max=1.0), branch_id="A")
    bs = discover_branches(s, 0, (-1.0, 1.0), OPT, n_seeds=32, n_par=5, known=[line], mirrors=False,
                           id_prefix="d")
    assert [b.id for b in bs] == ["d0"]
    assert np.all(np.abs(np.abs(bs[0].states[:, 0]) - 2.0) <= 0.5 + 1e-9)


def test_pitchfork_branches_found_and_switched():
    s = ODESystem(lambda x, p: np.array([p[0] * x[0] - x[0] ** 3, -x[1]]), 2, 1, symmetry=MIRROR,
                  state_bounds=(np.array([-2.0, -2.0]), np.array([2.0, 2.0])))
    # seeds only at p = -1 (n_par = 1) see x1 = 0 alone: the pitchfork comes from switching at the BP
    bs = discover_branches(s, 0, (-1.0, 1.0), OPT, n_seeds=16, n_par=1, switch=False)
    assert len(bs) == 1 and [sp.type for sp in bs[0].special_points] == [PointType.BP]
    bs = discover_branches(s, 0, (-1.0, 1.0), OPT, n_seeds=16, n_par=1)
    ids = [b.id for b in bs]
    assert len(bs) == 2, ids
    pitch = [b for b in bs if np.ptp(b.states[:, 0]) > 1.0]
    assert len(pitch) == 1                                    # +-sqrt(p): one branch, its own mirror image
    assert np.max(np.abs(pitch[0].parameter - pitch[0].states[:, 0] ** 2)) < 1e-10


def test_bad_input():
    s = isolas()
    with pytest.raises(ValueError, match="par_range"):
        discover_branches(s, 0, (1.0, -1.0), OPT)
    s2 = ODESystem(lambda x, p: -x + p[0], 1, 1)
    with pytest.raises(ValueError, match="bounds"):
        discover_branches(s2, 0, (0.0, 1.0), OPT)


def _angle_system(periodic: bool):
    # x0 is an angle: equilibria at x0 = 0 and x0 = +-pi (one solution when x0 is periodic); x1 = p
    meta = {"periodic_states": {0: 2 * np.pi}} if periodic else {}
    return ODESystem(lambda x, p: np.array([np.sin(x[0]), p[0] - x[1]]), 2, 1, meta=meta,
                     state_bounds=(np.array([-4.0, -2.0]), np.array([4.0, 2.0])))


def test_periodic_angle_states_are_deduplicated():
    found = discover_branches(_angle_system(True), 0, (-1.0, 1.0), OPT, n_seeds=48, n_par=3)
    angles = sorted(round(abs(float(b.states[0, 0])), 9) for b in found)
    assert angles == [0.0, round(np.pi, 9)]
    # without the declaration, x0 = pi and x0 = -pi are two different branches
    plain = discover_branches(_angle_system(False), 0, (-1.0, 1.0), OPT, n_seeds=48, n_par=3)
    assert sorted(round(float(b.states[0, 0]), 9) for b in plain) == [round(-np.pi, 9), 0.0, round(np.pi, 9)]


def test_a_dense_branch_retracing_a_sparse_known_one_is_recognised():
    from f4bif.continuation.discovery import covers
    t = np.linspace(0.0, np.pi, 400)
    dense = np.column_stack([np.cos(t), np.sin(t)])
    sparse = dense[::80]                      # 5 points: the chords miss the arc by up to 0.08
    assert covers(dense, sparse, tol=1e-3)
    other = dense * 1.1                       # a different arc nearby
    assert not covers(other, sparse, tol=1e-3)
