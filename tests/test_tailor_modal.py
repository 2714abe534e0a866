"""Modal report (dominant states, plane of symmetry) and control ranking by exact eigenvalue sensitivity."""

import numpy as np
import pytest

from f4bif.continuation.system import ODESystem
from f4bif.plot.modal import save_modal_plot
from f4bif.tailoring.modal import modal_report, rank_controls

# states: a, b (symmetric plane), c, d (mirrored: c -> -c, d -> -d); parameters u (symmetric), v (mirrored)


def _f(x, par):
    a, b, c, d = x
    u, v = par
    return np.array([-a + u + 0.1 * b * b,
                     -2 * b + a,
                     (0.3 + u) * c - 3 * d + v,
                     3 * c + (0.3 + u) * d + 0.2 * a * c])


MIR = np.array([1, 1, -1, -1.0])
SYS = ODESystem(_f, 4, 2, state_names=("a", "b", "c", "d"), par_names=("u", "v"),
                symmetry=(lambda x: np.asarray(x) * MIR, lambda p: np.asarray(p) * np.array([1, -1.0])))


def test_lateral_pair_is_antisymmetric_and_dominated_by_c_d(tmp_path):
    par = np.array([-0.3, 0.0])
    x = np.array([-0.3, -0.15, 0.0, 0.0])
    assert np.max(np.abs(_f(x, par))) < 0.01
    r = modal_report(SYS, x, par)             # nearest the imaginary axis: the (c, d) pair
    assert r.eigenvalue.imag == pytest.approx(3.0, abs=0.05)
    assert set(r.dominant) == {"c", "d"} and r.plane == "antisymmetric" and not r.in_symmetry_plane
    assert r.magnitudes.max() == pytest.approx(1.0)
    r2 = modal_report(SYS, x, par, eigenvalue=-1.0)
    assert r2.plane == "symmetric" and r2.in_symmetry_plane and r2.dominant[0] in ("a", "b")
    assert "dominant" in r.table()
    assert save_modal_plot(str(tmp_path / "m.png"), r).endswith("m.png")


def test_control_ranking_matches_finite_differences_of_eigenvalues():
    par = np.array([0.2, 0.0])

    def eq(p):
        x = np.zeros(4)
        for _ in range(50):
            x = x - np.linalg.solve(SYS.dfdx(x, p), _f(x, p))
        return x

    x = eq(par)
    lam0 = [l for l in np.linalg.eigvals(SYS.dfdx(x, par)) if l.imag > 0][0]
    ranking = rank_controls(SYS, x, par, lam0)
    assert ranking[0].name == "u"
    h = 1e-6
    def lam_at(p):
        w = np.linalg.eigvals(SYS.dfdx(eq(p), p))
        return w[np.argmin(np.abs(w - lam0))]
    fd = (lam_at(par + [h, 0]) - lam_at(par - [h, 0])) / (2 * h)
    got = {c.name: c for c in ranking}
    assert got["u"].dlambda == pytest.approx(fd, abs=1e-6)
    assert abs(got["v"].dlambda) < 1e-8          # a symmetric equilibrium: v enters at second order


def test_modal_at_a_fold_falls_back_to_partial_sensitivities():
    from f4bif.results import PointType, SpecialPoint
    from f4bif.tailoring.modal import modal_at_point
    # x' = u - x^2, y' = -y + v x: fold at u = 0, x = 0 (f_x singular: the total sensitivity is undefined)
    sys = ODESystem(lambda x, p: np.array([p[0] - x[0] ** 2, -x[1] + p[1] * x[0]]), 2, 2, par_names=("u", "v"))
    sp = SpecialPoint(PointType.LP, 0, {"u": 0.0}, np.zeros(2))
    rep, ranking = modal_at_point(sys, np.array([0.0, 0.5]), None, sp)
    assert abs(rep.eigenvalue) < 1e-12 and rep.dominant[0] == "x0"
    assert all(not np.isfinite(c.dlambda) for c in ranking)
    assert {c.name: c.dlambda_partial for c in ranking}["u"] == pytest.approx(0.0, abs=1e-9)
