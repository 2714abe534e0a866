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


def at(tab, name, alpha_deg, beta_index=None):
    v = at_zero(tab, name) if beta_index is None else tab[name][:, beta_index]
    return np.interp(alpha_deg, A, v)


def at_zero(tab, name):
    """A table's curve in alpha at zero of its second variable (the 1-D table itself when it has none)."""
    v = tab[name]
    if np.ndim(v) == 1:
        return v
    grid = R.grids()[name][1]
    return v[:, list(grid).index(0.0)]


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
        vals = at_zero(tab, name)
        spl = CubicSpline(A, vals, bc_type="natural")(mid)
        ref = R.curve(ks[name])(mid)
        span = max(np.ptp(vals), 1e-3)
        assert np.max(np.abs(spl - ref)) < 0.01 * span, name


def test_curves_have_no_spikes(tab):
    """Second differences stay under 6 % of each curve's range per deg^2: no feature narrower than ~4 deg."""
    for name in K.NAMES:
        vals = at_zero(tab, name)
        d2 = np.abs(np.diff(vals, 2)) / 2.0 ** 2
        assert np.max(d2) < 0.06 * max(np.ptp(vals), 1e-3), name
    for name in K.INCREMENTS_2D:             # every column in alpha of a table with an increment
        v = tab[name]
        d2 = np.abs(np.diff(v, 2, axis=0)) / 2.0 ** 2
        assert np.max(d2) < 0.06 * max(np.ptp(v), 1e-3), name


def test_cl_beta_is_even_in_beta_so_the_model_is_symmetric(tab):
    v = tab["Cl_beta"]
    assert np.array_equal(v, v[:, ::-1])
    assert list(R.BETA_GRID_DEG) == list(-R.BETA_GRID_DEG[::-1])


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
    clp = at_zero(tab, "Cl_p")
    assert np.all(clp[(A >= -10) & (A <= 10)] < 0)                        # roll damping at low alpha
    assert at(tab, "Cl_p", 22) > at(tab, "Cl_p", 10)                      # weakening at wing-rock onset
    cnr = tab["Cn_r"]
    assert np.all(cnr[(A >= 0) & (A <= 45)] < 0)                          # yaw damping
    assert np.max(cnr[(A >= 55) & (A <= 75)]) > 0                         # pro-spin at high alpha
    assert np.all(tab["Cn_dr"] < 0) and np.all(tab["CY_dr"] >= -1e-12)


def test_roll_damping_returns_with_sideslip_in_the_wing_rock_region_only(tab):
    """Cl_p(alpha, beta): even in beta, its beta = 0 column the 1-D curve of the knots (the linear dynamics do
    not see the increment), more damped at large |beta| over 20-30 deg, and unchanged below 10 and from
    35 deg."""
    shipped = load_tables(R.DATA_DIR)["Cl_p"]                  # the CSV's 8 digits: exactly even
    assert np.array_equal(shipped.values, shipped.values[:, ::-1]) and np.array_equal(shipped.grid, -shipped.grid[::-1])
    v = tab["Cl_p"]
    grid = np.asarray(R.grids()["Cl_p"][1])
    assert np.max(np.abs(v - v[:, ::-1])) < 1e-15
    j0 = list(grid).index(0.0)
    assert np.array_equal(v[:, j0], R.curve(R.knot_set()["Cl_p"])(A))
    outside = (A <= 10) | (A >= 35)
    assert np.array_equal(v[outside], np.repeat(v[outside, j0][:, None], grid.size, axis=1))
    jb = list(grid).index(10.0)
    assert np.all(v[(A >= 22) & (A <= 30), jb] < v[(A >= 22) & (A <= 30), j0])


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
