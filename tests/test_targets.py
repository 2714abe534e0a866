"""Paper targets T1, T1b, T2, T3 and T4 through the whole pipeline: case file -> continuation -> special points
(and, for T2, the periodic-orbit run of the fig2 case)."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.calibration.branches import alpha_range_deg, label_branches, spin_sense, stable_alpha_runs_deg
from f4bif.results import PointType
from f4bif.figures import case_path
from f4bif.io.case import load_case_text
from f4bif.runs.build import build_aircraft
from f4bif.runs.continue_ import run_continue
from f4bif.units import from_display, to_display

# Targets and tolerances of issue 6 (paper values, display units).
T1_DELTA, T1_DELTA_TOL = -8.5, 0.3
T1_ALPHA, T1_ALPHA_TOL = 19.4, 0.5
T1_FREQ, T1_FREQ_REL = 5.51, 0.05
T1B_ALPHA, T1B_ALPHA_TOL = 18.6, 0.5
T4_LO, T4_HI, T4_TOL = 40.0, 53.0, 2.0
T2_TORUS, T2_TORUS_TOL = -11.8, 0.6
T2_ALPHA_MAX = (21.0 - 0.5, 22.0 + 0.5)      # "alpha oscillations reach ca. 21-22 deg" at the torus point
T2_PHI, T2_BETA, T2_AMP_REL = 30.0, 10.0, 0.30


def _case(name: str, tmp_path, discover: bool):
    p = case_path(name)
    text = p.read_text()
    if not discover:
        text = text.replace("discover: true", "discover: false")
    return load_case_text(text, file=str(p), base_dir=str(p.parent))


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    d = tmp_path_factory.mktemp("fig1")
    case = _case("fig1_baseline", d, discover=False)
    return case, run_continue(case, output=str(d / "fig1.h5"), plots=False)


@pytest.fixture(scope="module")
def high_alpha(tmp_path_factory):
    d = tmp_path_factory.mktemp("fig3")
    case = _case("fig3_high_alpha", d, discover=False)
    return case, run_continue(case, output=str(d / "fig3.h5"), plots=False)


@pytest.fixture(scope="module")
def wing_rock(tmp_path_factory):
    from f4bif.runs.periodic import run_periodic
    d = tmp_path_factory.mktemp("fig2")
    return run_periodic(_case("fig2_wing_rock", d, discover=False), output=str(d / "fig2.h5"), plots=False)


def cycle_extent(pb, k):
    """alpha max, phi and beta half-amplitudes (deg) of orbit k of a periodic branch."""
    names = list(pb.state_names)
    amp = {n: float(np.degrees(pb.state_max[k][names.index(n)] - pb.state_min[k][names.index(n)])) / 2
           for n in ("phi", "beta")}
    return float(np.degrees(pb.state_max[k][names.index("alpha")])), amp["phi"], amp["beta"]


def first_hopf(branch):
    hb = sorted((s for s in branch.special_points if s.type == PointType.HB), key=lambda s: s.index)
    assert hb, "no Hopf point on the symmetric branch"
    return hb[0]


def test_t1_first_instability_is_a_lateral_hopf(baseline):
    _, res = baseline
    a = res.branches[0]
    hb = first_hopf(a)
    ds = float(to_display("delta_stab", hb.parameter["delta_stab"]))
    alpha = float(to_display("alpha", hb.state[3]))
    assert hb.status.value == "located"
    assert abs(ds - T1_DELTA) <= T1_DELTA_TOL, f"Hopf at delta_stab = {ds:.3f} deg"
    assert abs(alpha - T1_ALPHA) <= T1_ALPHA_TOL, f"Hopf at alpha = {alpha:.3f} deg"
    w = float(hb.data["frequency"])
    assert abs(w - T1_FREQ) <= T1_FREQ_REL * T1_FREQ, f"frequency {w:.3f} rad/s"
    # stable below the Hopf (low alpha), and p, r, beta, phi dominate the critical eigenvector
    i = hb.index
    lo = a.states[:, 3] < hb.state[3] - 1e-3
    assert np.all(a.stable[lo & (a.states[:, 3] > np.radians(2.0))])
    v = np.abs(np.asarray(hb.data["eigenvector"]))
    names = list(a.state_names)
    v[names.index("V")] /= a.states[i, names.index("V")]
    lat = sum(v[names.index(n)] ** 2 for n in ("p", "r", "beta", "phi"))
    assert lat / np.sum(v ** 2) > 0.95


def test_t1b_trim_alpha_at_minus_8_deg(baseline):
    case, res = baseline
    a = res.branches[0]
    ds = from_display("delta_stab", -8.0)
    i = int(np.argmin(np.abs(a.parameter - ds) + 10 * (a.states[:, 3] > np.radians(25))))
    ac = build_aircraft(case)
    u = np.array([ds, 0.0, 0.0, case.controls.get("thrust", 60000.0), 0.0])
    x = ac.trim(u, x_guess=a.states[i])
    alpha = float(to_display("alpha", x[3]))
    assert abs(alpha - T1B_ALPHA) <= T1B_ALPHA_TOL, f"trim alpha {alpha:.3f} deg at delta_stab = -8 deg"


def test_t4_stable_symmetric_branch_at_high_alpha_with_4_delta_stab(high_alpha):
    _, res = high_alpha
    a = res.branches[0]
    runs = [r for r in stable_alpha_runs_deg(a) if r[1] > 35.0]
    assert len(runs) == 1, f"stable high-alpha runs: {runs}"
    lo_pt, hi_pt = runs[0]
    # the ends of the run are located special points (stability changes): take the nearest ones
    located = [(float(to_display("alpha", s.state[3])), s) for s in a.special_points if s.status.value == "located"]
    lo, s_lo = min(located, key=lambda e: abs(e[0] - lo_pt))
    hi, s_hi = min(located, key=lambda e: abs(e[0] - hi_pt))
    assert abs(lo - lo_pt) < 4.0 and abs(hi - hi_pt) < 4.0, (lo_pt, hi_pt, [e[0] for e in located])
    assert abs(lo - T4_LO) <= T4_TOL and abs(hi - T4_HI) <= T4_TOL, f"stable for {lo:.2f} <= alpha <= {hi:.2f} deg"
    assert {s_lo.type, s_hi.type} <= {PointType.HB, PointType.BP, PointType.LP}


def test_t3_spins_autorotation_and_inverted_spin_exist_and_are_unstable(tmp_path):
    case = _case("fig1_baseline", tmp_path, discover=True)
    res = run_continue(case, output=str(tmp_path / "fig1.h5"), plots=False)
    groups = label_branches(res.branches)
    for label in ("C", "D", "E", "I"):
        assert label in groups, f"no {label} branch; found {sorted(groups)}"
        brs = groups[label]
        assert all(not b.stable.any() for b in brs), f"{label} has stable points"
        if label != "E":
            assert {spin_sense(b) for b in brs} == {1, -1}, f"{label} has no mirror image"
    lo_c, hi_c = zip(*(alpha_range_deg(b) for b in groups["C"]))
    assert min(lo_c) >= 35.0 and max(hi_c) <= 65.0
    # reconstruction 2.0: the steep spin varies with delta_stab (reaches down to the 40-50 deg of the new
    # high-alpha region) and has folds, located as LP points by the continuation
    assert min(lo_c) <= 45.0 and max(hi_c) - min(lo_c) >= 10.0, (lo_c, hi_c)
    folds = [sp for b in groups["C"] for sp in b.special_points
             if sp.type == PointType.LP and sp.status.value == "located"]
    assert folds, "no located fold on the steep spin"
    lo_d, hi_d = zip(*(alpha_range_deg(b) for b in groups["D"]))
    assert min(lo_d) >= 65.0 and max(hi_d) <= 90.0
    for b in groups["I"]:
        lo, hi = alpha_range_deg(b)
        assert -62.0 <= lo and hi <= -48.0
    for b in groups["E"]:
        p = np.degrees(np.abs(b.states[:, 0]))
        assert np.all(p > 5.0)
    # autorotation at low alpha: at least one E branch lies within |alpha| <= 30 deg (as results/REPORT.md judges)
    assert any(max(abs(a) for a in alpha_range_deg(b)) <= 30.0 for b in groups["E"])


def test_calibration_tools_agree_with_the_pipeline(baseline, high_alpha):
    """The fit's own measurements (trim line in alpha, brentq-located Hopf) match the continuation engine's
    located points on the shipped CSV tables (in-memory tables differ only by the CSV's 8 digits)."""
    from f4bif.calibration.fit import measure
    from f4bif.calibration.model import aircraft
    m = measure(aircraft())
    hb = first_hopf(baseline[1].branches[0])
    assert m["hopf_delta_stab"] == pytest.approx(float(to_display("delta_stab", hb.parameter["delta_stab"])), abs=1e-4)
    assert m["hopf_alpha"] == pytest.approx(float(to_display("alpha", hb.state[3])), abs=1e-4)
    assert m["hopf_frequency"] == pytest.approx(float(hb.data["frequency"]), rel=1e-5)
    assert np.sign(m["hopf_l1_x1e4"]) == np.sign(hb.data["lyapunov"])
    a = high_alpha[1].branches[0]
    ends = sorted(float(to_display("alpha", s.state[3])) for s in a.special_points if s.status.value == "located")
    assert min(abs(e - m["t4_lo"]) for e in ends) < 1e-3 and min(abs(e - m["t4_hi"]) for e in ends) < 1e-3


def test_t2_wing_rock_hopf_is_supercritical_with_stable_cycles(wing_rock):
    eq, pb = wing_rock.branches[0], wing_rock.periodic[0]
    hb = first_hopf(eq)
    assert hb.data["lyapunov"] < 0, f"first Lyapunov coefficient {hb.data['lyapunov']:.3g}"
    assert pb.parameter[0] == pytest.approx(hb.parameter["delta_stab"], abs=1e-12)
    # the cycles born at the Hopf point are stable (no fold of cycles next to it)
    assert pb.stable[1:6].all()
    near = [s for s in pb.special_points if s.type == PointType.LPC
            and abs(pb.parameter[s.index] - pb.parameter[0]) < np.radians(0.5)]
    assert not near, "a fold of cycles next to the Hopf point (subcritical)"


def test_t2_wing_rock_torus_and_amplitudes(wing_rock):
    pb = wing_rock.periodic[0]
    ns = [s for s in pb.special_points if s.type == PointType.NS]
    at = pb.options.get("user_point_indices", [])
    k = ns[0].index if ns else (at[0] if at else pb.n_points - 1)
    alpha_max, phi, beta = cycle_extent(pb, k)
    where = float(np.degrees(pb.parameter[k]))
    msg = (f"torus {'at %.3f' % where if ns else 'none'} deg; cycle at {where:.2f} deg: alpha max {alpha_max:.2f}, "
           f"phi +-{phi:.1f}, beta +-{beta:.1f} deg")
    assert ns, msg
    assert abs(where - T2_TORUS) <= T2_TORUS_TOL, msg
    assert T2_ALPHA_MAX[0] <= alpha_max <= T2_ALPHA_MAX[1], msg
    assert abs(phi - T2_PHI) <= T2_AMP_REL * T2_PHI and abs(beta - T2_BETA) <= T2_AMP_REL * T2_BETA, msg


def test_t2_wing_rock_torus_location(wing_rock):
    """The wing-rock cycles lose stability at a torus (NS) point at delta_stab -11.8 +- 0.6 deg and are
    stable from the Hopf point up to it."""
    pb = wing_rock.periodic[0]
    ns = [s for s in pb.special_points if s.type == PointType.NS]
    assert ns, "no torus point on the wing-rock family"
    k = ns[0].index
    where = float(np.degrees(pb.parameter[k]))
    assert abs(where - T2_TORUS) <= T2_TORUS_TOL, f"torus at {where:.3f} deg"
    assert pb.stable[1:k].all(), "the cycles lose stability before the torus point"


def test_wingrock_measures_agree_with_the_pipeline(wing_rock):
    """The calibration's wing-rock measures (NTST = 30, Hopf point located on the trim line) against the
    fig2 case's orbit at -11.8 deg (NTST = 50, adapted mesh)."""
    from f4bif.calibration import wingrock
    pb = wing_rock.periodic[0]
    m = wingrock.measure(at_deg=(-11.8,))
    at = pb.options["user_point_indices"][0]
    alpha_max, phi, beta = cycle_extent(pb, at)
    assert m["at_-11.8"]["alpha_max"] == pytest.approx(alpha_max, abs=0.05)
    assert m["at_-11.8"]["phi_amp"] == pytest.approx(phi, abs=0.2)
    assert m["at_-11.8"]["beta_amp"] == pytest.approx(beta, abs=0.1)
    assert ("torus_delta_stab" in m) == any(s.type == PointType.NS for s in pb.special_points
                                            if pb.parameter[s.index] >= np.radians(-14.0))
