"""Branch switching at branch points: pitchfork, symmetry-breaking pitchfork, transcritical."""

import numpy as np
import pytest

from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.switching import SwitchError, switch_branch
from f4bif.continuation.system import ODESystem
from f4bif.results import PointStatus, PointType

OPT = ContinuationOptions(ds=0.02, ds_max=0.1, p_min=-1.0, p_max=1.0, max_steps=300)


def only_bp(branch):
    bps = [sp for sp in branch.special_points if sp.type == PointType.BP]
    assert len(bps) == 1 and bps[0].status is PointStatus.LOCATED
    return bps[0]


def test_pitchfork_switch():
    s = ODESystem(lambda x, p: np.array([p[0] * x[0] - x[0] ** 3]), 1, 1)
    trivial = continue_equilibrium(s, [0.0], [-0.5], 0, OPT)
    nb = switch_branch(s, trivial, only_bp(trivial), OPT, branch_id="1")
    assert nb.id == "1" and nb.options["switched_from"]["branch"] == "0"
    assert np.max(np.abs(nb.parameter - nb.states[:, 0] ** 2)) < 1e-10      # p = x^2
    assert nb.states.min() < -0.9 and nb.states.max() > 0.9                 # both halves, through the BP
    assert np.all(nb.stable[np.abs(nb.states[:, 0]) > 1e-3])               # supercritical: stable
    # the switched branch sees the BP again at the same place, reported once (no LP there)
    bp2 = only_bp(nb)
    assert abs(bp2.parameter["p0"]) < 1e-8
    assert [sp.type for sp in nb.special_points] == [PointType.BP]


def test_symmetry_breaking_pitchfork_in_symmetric_system():
    # Z2: (x1, x2) -> (-x1, x2). Symmetric branch x1 = 0, x2 = mu; it breaks at mu = 1/2 where
    # x1' linearised is (mu - x2^2 - 1/4)... here: x1' = x1 (mu - 0.5 - x2 + mu) - x1^3 with x2 = mu
    def f(x, p):
        m = p[0]
        return np.array([x[0] * (2 * m - 0.5 - x[1]) - x[0] ** 3, -x[1] + m + x[0] ** 2])
    s = ODESystem(f, 2, 1, symmetry=(lambda x: np.array([-x[0], x[1]]), lambda p: p))
    sym = continue_equilibrium(s, [0.0, 0.0], [0.0], 0, OPT)
    assert np.max(np.abs(sym.states[:, 0])) == 0.0
    bp = only_bp(sym)
    assert bp.parameter["p0"] == pytest.approx(0.5, abs=1e-9)
    asym = switch_branch(s, sym, bp, OPT)
    x1, m = asym.states[:, 0], asym.parameter
    # on the asymmetric branch 2m - 0.5 - x2 - x1^2 = 0 and x2 = m + x1^2: m = 0.5 + 2 x1^2
    assert np.max(np.abs(m - (0.5 + 2 * x1 ** 2))) < 1e-9
    assert x1.min() < -0.3 and x1.max() > 0.3
    # the two halves are mirror images of each other
    Sx = s.symmetry[0]
    mirrored = np.array([Sx(x) for x in asym.states])
    k = np.argmin(np.abs(x1 - 0.3))
    j = np.argmin(np.linalg.norm(asym.states - mirrored[k], axis=1))
    assert np.linalg.norm(asym.states[j] - mirrored[k]) < 0.05


def test_transcritical_switch():
    s = ODESystem(lambda x, p: np.array([p[0] * x[0] - x[0] ** 2]), 1, 1)
    trivial = continue_equilibrium(s, [0.0], [-0.5], 0, OPT)
    nb = switch_branch(s, trivial, only_bp(trivial), OPT)
    assert np.max(np.abs(nb.states[:, 0] - nb.parameter)) < 1e-10          # x = p
    assert nb.parameter.min() == pytest.approx(-1.0) and nb.parameter.max() == pytest.approx(1.0)


def test_switch_refuses_other_point_types():
    s = ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2]), 1, 1)
    b = continue_equilibrium(s, [0.9], [0.8], 0, OPT)
    with pytest.raises(ValueError, match="LP point"):
        switch_branch(s, b, b.special_points[0], OPT)
    # a regular point is not a BP: SVD null space is one-dimensional -> no bifurcating branch
    s2 = ODESystem(lambda x, p: np.array([p[0] - x[0]]), 1, 1)
    b2 = continue_equilibrium(s2, [0.0], [0.0], 0, OPT)
    fake = b.special_points[0].__class__(type=PointType.BP, index=5, parameter={"p0": float(b2.parameter[5])},
                                         state=b2.states[5], data={"tangent": b2.extra["tangent"][5]})
    with pytest.raises(SwitchError, match="no bifurcating branch"):
        switch_branch(s2, b2, fake, OPT)
