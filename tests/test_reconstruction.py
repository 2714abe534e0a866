"""The shipped F-4J-class tables: generated from the knot curves, loadable, smooth, symmetric, physically signed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from f4bif.calibration import fit as F
from f4bif.calibration import knots as K
from f4bif.calibration import reconstruct as R
from f4bif.model.tables import COEFFICIENTS, load_tables

A = R.ALPHA_GRID_DEG


@pytest.fixture(scope="module")
def tab():
    return R.tables()


def column0(tab, name):
    """A table's values along alpha at zero of its second variable (the curve itself for a 1-D table)."""
    v = tab[name]
    if np.ndim(v) == 2:
        v = v[:, list(R.grids()[name][1]).index(0.0)]
    return v


def at(tab, name, alpha_deg, beta_index=None):
    v = column0(tab, name) if beta_index is None else tab[name][:, beta_index]
    return np.interp(alpha_deg, A, v)


def test_generator_reproduces_the_shipped_csvs_exactly():
    for fname, text in R.render().items():
        assert (R.DATA_DIR / fname).read_text() == text, f"{fname} differs from the generator output"


def test_the_24_tables_load_and_cover_the_pinned_ranges():
    assert set(K.NAMES) == set(COEFFICIENTS) and len(K.NAMES) == 24
    t = load_tables(R.DATA_DIR)
    lo, hi = t.alpha_range
    assert np.degrees(lo) == pytest.approx(-90.0) and np.degrees(hi) == pytest.approx(110.0)
    blo, bhi = t.beta_range
    assert np.degrees(blo) == pytest.approx(-30.0) and np.degrees(bhi) == pytest.approx(30.0)


def test_every_header_says_it_is_a_reconstruction():
    for name in K.NAMES:
        head = (R.DATA_DIR / f"{name}.csv").read_text().split("alpha_deg,")[0]
        assert "provenance: f4bif reconstruction, not the Mitchell et al. 1980 data" in head
        assert "# knots (alpha_deg:value):" in head and "# version:" in head


def test_natural_splines_through_the_samples_do_not_ring(tab):
    """The model interpolates the 2-deg samples with natural cubic splines: between samples they must stay
    within 1 % of each curve's range of the shape-preserving knot curve they were sampled from."""
    ks = R.knot_set()
    mid = 0.5 * (A[:-1] + A[1:])
    for name in K.NAMES:
        vals = column0(tab, name)
        spl = CubicSpline(A, vals, bc_type="natural")(mid)
        ref = R.curve(ks[name])(mid)
        span = max(np.ptp(vals), 1e-3)
        assert np.max(np.abs(spl - ref)) < 0.01 * span, name


def test_increment_tables_do_not_ring_in_either_variable(tab):
    """The tables X0(alpha) + D(alpha) g(s): every column (fixed s) within 1 % of the table's range of the knot
    curves between alpha samples, and the natural spline through g's samples within 2 % of g's range of g."""
    ks = R.knot_set()
    mid = 0.5 * (A[:-1] + A[1:])
    for name, inc in K.INCREMENTS_2D.items():
        vals, s = tab[name], np.asarray(inc["grid"], float)
        x0, d, g = R.curve(ks[name]), R.curve(ks[f"{name}.D"]), R.curve(ks[f"{name}.g"])
        span = np.ptp(vals)
        for j, sj in enumerate(s):
            spl = CubicSpline(A, vals[:, j], bc_type="natural")(mid)
            assert np.max(np.abs(spl - (x0(mid) + d(mid) * g(sj)))) < 0.01 * span, (name, sj)
        fine = np.linspace(s[0], s[-1], 4001)
        spl_s = CubicSpline(s, g(s), bc_type="natural")(fine)
        assert np.max(np.abs(spl_s - g(fine))) < 0.02 * np.ptp(g(s)), name


def test_curves_have_no_spikes(tab):
    """Second differences stay under 6 % of each curve's range per deg^2: no feature narrower than ~4 deg."""
    for name in K.NAMES:
        vals = tab[name] if name in K.INCREMENTS_2D else column0(tab, name)
        d2 = np.abs(np.diff(vals, 2, axis=0)) / 2.0 ** 2
        assert np.max(d2) < 0.06 * max(np.ptp(vals), 1e-3), name


def test_cl_beta_is_even_in_beta_so_the_model_is_symmetric(tab):
    v = tab["Cl_beta"]
    assert np.array_equal(v, v[:, ::-1])
    assert list(R.BETA_GRID_DEG) == list(-R.BETA_GRID_DEG[::-1])


def test_rate_tables_are_exactly_even_and_keep_the_derivative_at_zero_rate(tab):
    """Tables in phat or rhat multiply an odd rate: even tables keep the model exactly mirror-symmetric, and
    g(0) = 0 leaves the 1-D rate derivative (the symmetric branches' linearisation) unchanged."""
    for name, (var, grid) in R.grids().items():
        if var not in ("phat", "rhat"):
            continue
        v = tab[name]
        assert np.array_equal(grid, -grid[::-1]), name
        assert np.array_equal(v, v[:, ::-1]), name
        ks = R.knot_set()
        np.testing.assert_array_equal(column0(tab, name), R.curve(ks[name])(A))


def test_physical_signs_and_shapes(tab):
    cl = tab["CL_0"]
    pos = (A >= 0) & (A <= 90)
    assert 28 <= A[pos][np.argmax(cl[pos])] <= 37            # lift peaks near 30-35 deg
    slope = (at(tab, "CL_0", 10) - at(tab, "CL_0", 0)) / np.radians(10)
    assert 2.5 < slope < 4.5                                  # per rad at low alpha
    assert np.all(tab["CD_0"] > 0)
    assert np.all(tab["Cm_de"] < 0) and np.all(tab["Cm_q"] < 0) and np.all(tab["CY_beta"] < 0)
    assert abs(at(tab, "Cm_de", 60)) < 0.5 * abs(at(tab, "Cm_de", 0))   # stabilator loses power
    assert np.all(tab["Cm_0"][A >= 12] < 0) and np.all(tab["Cm_0"][A <= -5] > 0)
    cnb = tab["Cn_beta"]
    assert np.all(cnb[(A >= 0) & (A <= 15)] > 0)                          # weathercock stable
    assert np.min(cnb[(A >= 22) & (A <= 35)]) < 0                         # lost past ~20 deg
    assert np.all(cnb[(A >= 42) & (A <= 50)] > 0)                         # regained above ~40 deg
    clb0 = tab["Cl_beta"][:, list(R.BETA_GRID_DEG).index(0.0)]
    assert np.all(clb0[A >= 0] < 0)                                       # dihedral effect
    clp = column0(tab, "Cl_p")
    assert np.all(clp[(A >= -10) & (A <= 10)] < 0)                        # roll damping at low alpha
    assert at(tab, "Cl_p", 22) > at(tab, "Cl_p", 10)                      # weakening at wing-rock onset
    cnr = column0(tab, "Cn_r")
    assert np.all(cnr[(A >= 0) & (A <= 45)] < 0)                          # yaw damping
    assert np.max(cnr[(A >= 55) & (A <= 75)]) > 0                         # pro-spin at high alpha
    # the spin's yawing moment (rhat = r b/2V): propelling at moderate spin rates over 45-55 deg, damping
    # returning at high rates; the stalled wing's roll damping lost at moderate roll rates (phat)
    cn_r, rh = tab["Cn_r"], list(R.grids()["Cn_r"][1])
    band = (A >= 45) & (A <= 55)
    assert np.all(cn_r[band, rh.index(0.06)] > 0) and np.all(cn_r[band, rh.index(0.2)] < cnr[band])
    cl_p, ph = tab["Cl_p"], list(R.grids()["Cl_p"][1])
    assert np.all(cl_p[(A >= 42) & (A <= 48), ph.index(0.1)] > clp[(A >= 42) & (A <= 48)])
    assert np.all(tab["Cn_dr"] < 0) and np.all(tab["CY_dr"] >= -1e-12)


def test_fitted_knots_exist_stay_in_their_bounds_and_record_where_they_came_from():
    fit = R.load_fit()
    draft = R.knot_set(use_fit=False)
    bounds = {(k.curve, float(k.alpha_deg)): (k.lo, k.hi) for k in F.SPEC_T1_T4.knobs}
    for curve, pts in fit["knots"].items():
        for a, v in pts.items():
            assert float(a) in dict(draft[curve]), (curve, a)
            assert fit["moved_from"][curve][a] == dict(draft[curve])[float(a)]
            if (curve, float(a)) in bounds:
                lo, hi = bounds[(curve, float(a))]
                assert lo - 1e-9 <= v <= hi + 1e-9, (curve, a, v)


def test_unknown_override_is_rejected_by_name():
    with pytest.raises(KeyError, match="Cm_0: no knot at alpha = 17.0"):
        R.knot_set({"Cm_0": {17.0: -0.1}})
    with pytest.raises(KeyError, match="CM_0"):
        R.knot_set({"CM_0": {20.0: -0.1}})
