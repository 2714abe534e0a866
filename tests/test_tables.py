"""Table loader: round trip of the documented CSV format and every validation error."""

import shutil

import numpy as np
import pytest

from f4bif.errors import DataError
from f4bif.model import load_tables
from f4bif.model.tables import COEFFICIENTS, write_table
from support.synthetic import write_synthetic_tables


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    return write_synthetic_tables(tmp_path_factory.mktemp("tables"))


@pytest.fixture
def tdir(good, tmp_path):
    d = tmp_path / "t"
    shutil.copytree(good, d)
    return d


def _edit(path, old, new, count=1):
    s = path.read_text()
    assert old in s, old
    path.write_text(s.replace(old, new, count))


def _set_row(f, prefix, new_row):
    """Replace the first line of file f starting with prefix by new_row(line); returns its 0-based index."""
    lines = f.read_text().splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith(prefix))
    lines[i] = new_row(lines[i])
    f.write_text("\n".join(lines) + "\n")
    return i


def test_round_trip_converts_degrees_once(good):
    t = load_tables(good)
    assert set(t.tables) == set(COEFFICIENTS) and len(COEFFICIENTS) == 24
    cl = t["CL_0"]
    np.testing.assert_allclose(cl.alpha, np.radians(np.arange(-90.0, 110.1, 5.0)), rtol=1e-15)
    np.testing.assert_allclose(cl.values, 0.1 * np.cos(cl.alpha) + 1.5 * np.sin(2 * cl.alpha), rtol=1e-14,
                               atol=1e-15)
    cb = t["Cl_beta"]
    assert cb.values.shape == (cl.alpha.size, 7)
    np.testing.assert_allclose(cb.beta, np.radians(np.arange(-30.0, 30.1, 10.0)), rtol=1e-15)
    assert t.alpha_range == pytest.approx((np.radians(-90), np.radians(110)), rel=1e-15)
    assert cl.meta["provenance"].startswith("synthetic")


def test_per_degree_units_are_converted(tdir):
    v = load_tables(tdir)["Cm_de"].values
    a = np.arange(-90.0, 110.1, 5.0)
    write_table(tdir / "Cm_de.csv", "Cm_de", a, np.radians(v), units="1/deg", provenance="x")
    np.testing.assert_allclose(load_tables(tdir)["Cm_de"].values, v, rtol=1e-14)


def test_missing_directory(tmp_path):
    with pytest.raises(DataError, match="not found") as e:
        load_tables(tmp_path / "nope")
    assert e.value.key == "aero_tables"


def test_missing_coefficient(tdir):
    (tdir / "Cn_r.csv").unlink()
    (tdir / "CL_q.csv").unlink()
    with pytest.raises(DataError, match="CL_q.csv, Cn_r.csv"):
        load_tables(tdir)


@pytest.mark.parametrize("key", ["coefficient", "units", "provenance"])
def test_missing_header_key(tdir, key):
    f = tdir / "CD_0.csv"
    f.write_text("\n".join(l for l in f.read_text().splitlines() if not l.startswith(f"# {key}:")) + "\n")
    with pytest.raises(DataError, match=f"# {key}") as e:
        load_tables(tdir)
    assert "CD_0.csv" in str(e.value)


def test_coefficient_name_mismatch(tdir):
    _edit(tdir / "Cm_q.csv", "# coefficient: Cm_q", "# coefficient: Cm_0")
    with pytest.raises(DataError, match="Cm_q.csv.*coefficient.*'Cm_0'"):
        load_tables(tdir)


def test_bad_units(tdir):
    _edit(tdir / "Cl_p.csv", "# units: 1/rad", "# units: furlongs")
    with pytest.raises(DataError, match="furlongs"):
        load_tables(tdir)
    _edit(tdir / "Cl_p.csv", "# units: furlongs", "# units: 1/rad (per p b/2V)")
    load_tables(tdir)                     # a parenthesised note after the unit is fine
    _edit(tdir / "CL_0.csv", "# units: 1", "# units: 1/deg")
    with pytest.raises(DataError, match="CL_0"):
        load_tables(tdir)                 # a static coefficient has no per-degree form


def test_wrong_columns(tdir):
    _edit(tdir / "CY_r.csv", "alpha_deg,CY_r", "alpha_deg,CY_p")
    with pytest.raises(DataError, match="CY_r.csv.*alpha_deg,CY_r"):
        load_tables(tdir)


def test_first_column_must_be_alpha(tdir):
    _edit(tdir / "CY_r.csv", "alpha_deg,CY_r", "alpha,CY_r")
    with pytest.raises(DataError, match="alpha_deg"):
        load_tables(tdir)


def test_not_a_number_names_row_and_column(tdir):
    i = _set_row(tdir / "Cn_p.csv", "10,", lambda row: "10,abc")
    with pytest.raises(DataError, match=rf"Cn_p.csv.*row {i + 1}, column 'Cn_p'.*'abc'"):
        load_tables(tdir)


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_nan_is_rejected(tdir, bad):
    i = _set_row(tdir / "Cl_da.csv", "20,", lambda row: f"20,{bad}")
    with pytest.raises(DataError, match=rf"row {i + 1}.*finite"):
        load_tables(tdir)


def test_nan_in_2d_table(tdir):
    def nan_in_column_3(row):
        fields = row.split(",")
        fields[3] = "NaN"
        return ",".join(fields)

    i = _set_row(tdir / "Cl_beta.csv", "0,", nan_in_column_3)
    with pytest.raises(DataError, match=rf"Cl_beta.csv.*row {i + 1}, column 'beta_deg=-10'"):
        load_tables(tdir)


def test_alpha_must_increase(tdir):
    _edit(tdir / "CD_de.csv", "\n15,", "\n12,")
    _edit(tdir / "CD_de.csv", "\n10,", "\n15,")
    with pytest.raises(DataError, match=r"CD_de.csv.*alpha grid must increase strictly \(15.0 is followed by 12.0"):
        load_tables(tdir)


def test_beta_must_increase(tdir):
    _edit(tdir / "Cl_beta.csv", "beta_deg=10", "beta_deg=-20")
    with pytest.raises(DataError, match=r"beta grid must increase strictly \(0.0 is followed by -20.0"):
        load_tables(tdir)


def test_beta_columns_named(tdir):
    _edit(tdir / "Cl_beta.csv", "beta_deg=10", "b=10")
    with pytest.raises(DataError, match="beta_deg=<value>.*'b=10'"):
        load_tables(tdir)


def test_alpha_coverage(tdir):
    f = tdir / "Cm_0.csv"
    f.write_text("\n".join(l for l in f.read_text().splitlines() if not l.startswith("110,")) + "\n")
    with pytest.raises(DataError, match=r"Cm_0.csv.*cover -90 \.\.\. 110 deg \(it runs -90 \.\.\. 105\)"):
        load_tables(tdir)


def test_beta_coverage(tdir):
    a = np.arange(-90.0, 110.1, 5.0)
    write_table(tdir / "Cl_beta.csv", "Cl_beta", a, np.zeros((a.size, 3)), provenance="x",
                beta_deg=[-20.0, 0.0, 20.0])
    with pytest.raises(DataError, match=r"beta grid must cover -30 \.\.\. 30 deg"):
        load_tables(tdir)


def test_field_count(tdir):
    _edit(tdir / "CY_da.csv", "\n0,", "\n0,1,")
    with pytest.raises(DataError, match="CY_da.csv.*3 fields, the header has 2"):
        load_tables(tdir)


def test_no_header_row(tdir):
    (tdir / "CY_dr.csv").write_text("# coefficient: CY_dr\n")
    with pytest.raises(DataError, match="no header row"):
        load_tables(tdir)
