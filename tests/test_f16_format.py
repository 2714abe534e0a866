"""The declarative aircraft format: bad input (one line naming file, key and value; exit status 2),
interpolation kinds in one to three dimensions (complex-step safe), listing and info, and the reduced
system on the continuation engine."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.aircraft import FlightModel, load
from f4bif.aircraft.definition import packaged_root
from f4bif.aircraft.tables import Table
from f4bif.cli import main
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.errors import DataError

SRC = packaged_root() / "f16-lofi"


@pytest.fixture
def copy(tmp_path) -> Path:
    d = tmp_path / "f16x"
    shutil.copytree(SRC, d)
    return d


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))


def _rhs(dirname) -> tuple[int, str]:
    res = CliRunner().invoke(main, ["rhs", "--aircraft", str(dirname), "--state", "V=150"])
    return res.exit_code, res.output


def test_copy_is_valid(copy):
    code, out = _rhs(copy)
    assert code == 0, out


def test_missing_table_file(copy):
    (copy / "DNDR.csv").unlink()
    code, out = _rhs(copy)
    assert code == 2 and "DNDR.csv" in out and "not found" in out and len(out.strip().splitlines()) == 1


def test_breakpoints_must_increase(copy):
    p = copy / "CZ.csv"
    _edit(p, "\n10,-0.731", "\n4,-0.731")
    code, out = _rhs(copy)
    assert code == 2 and "CZ.csv" in out and "alpha_deg" in out and "increase" in out and "4.0" in out


def test_unknown_variable_in_build_up(copy):
    _edit(copy / "aircraft.yaml", "times: [delta_a/20deg]}\n      - {constant: 0.086",
          "times: [aileron/20deg]}\n      - {constant: 0.086")
    code, out = _rhs(copy)
    assert code == 2 and "aircraft.yaml" in out and "aerodynamics.coefficients.CY[1].times[0]" in out
    assert "aileron/20deg" in out


def test_unknown_table_in_build_up(copy):
    _edit(copy / "aircraft.yaml", "      - {table: CYr, times: [rhat]}", "      - {table: CYR, times: [rhat]}")
    code, out = _rhs(copy)
    assert code == 2 and "aerodynamics.coefficients.CY[3].table" in out and "'CYR'" in out


def test_missing_unit(copy):
    _edit(copy / "aircraft.yaml", "Ixx: 9496 slug*ft^2", "Ixx: 9496")
    code, out = _rhs(copy)
    assert code == 2 and "inertia.Ixx" in out and "unit" in out and "9496" in out


def test_missing_axis_unit(copy):
    _edit(copy / "aircraft.yaml", "CZ0: {file: CZ.csv, axes: {alpha: deg}", "CZ0: {file: CZ.csv, axes: {alpha: }")
    code, out = _rhs(copy)
    assert code == 2 and "tables.CZ0.axes.alpha" in out and "unit" in out


def test_unreadable_cell(copy):
    _edit(copy / "CM.csv", "-10,-24,0.205", "-10,-24,abc")
    code, out = _rhs(copy)
    assert code == 2 and "CM.csv" in out and "'abc'" in out


def test_condition_outside_tables():
    res = CliRunner().invoke(main, ["rhs", "--aircraft", "f16-lofi", "--altitude", "-100ft"])
    assert res.exit_code == 2 and "thrust.csv" in res.output and "T_idle: h" in res.output
    res = CliRunner().invoke(main, ["rhs", "--aircraft", "f16-lofi", "--state", "V=500km"])
    assert res.exit_code == 2 and "--state V" in res.output


def test_unknown_aircraft_and_names():
    res = CliRunner().invoke(main, ["rhs", "--aircraft", "nope"])
    assert res.exit_code == 2 and "--aircraft" in res.output and "f16-lofi" in res.output
    res = CliRunner().invoke(main, ["rhs", "--aircraft", "f16-lofi", "--control", "flap=3"])
    assert res.exit_code == 2 and "--control flap" in res.output


def test_table_kinds_3d_complex_step():
    x = np.linspace(0, 3, 5)
    y = np.array([-1.0, 0.0, 0.5, 2.0])
    z = np.array([0.0, 1.0, 3.0])
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    v = 1 + 2 * X - Y + 0.5 * Z + X * Y * Z              # multilinear: every kind reproduces it on the grid
    lin = Table("t", [x, y, z], v, ["linear"] * 3, ["linear"] * 3, variables=["a", "b", "c"])
    pt = (1.1, 0.3, 2.2)
    assert lin(*pt) == pytest.approx(1 + 2.2 - 0.3 + 1.1 + 1.1 * 0.3 * 2.2)
    assert lin(4.0, 0.3, 2.2) == pytest.approx(1 + 8 - 0.3 + 1.1 + 4 * 0.3 * 2.2)   # linear extrapolation
    for kinds in (["cubic", "pchip", "akima"], ["akima", "cubic", "linear"], ["pchip"] * 3):
        t = Table("t", [x, y, z], v, kinds, ["none"] * 3, variables=["a", "b", "c"])
        assert t(x[2], y[1], z[2]) == pytest.approx(v[2, 1, 2])
        h = 1e-30
        d = np.imag(t(pt[0] + 1j * h, pt[1], pt[2])) / h
        fd = (t(pt[0] + 1e-6, pt[1], pt[2]) - t(pt[0] - 1e-6, pt[1], pt[2])) / 2e-6
        assert d == pytest.approx(fd, rel=1e-6)
        with pytest.raises(DataError, match="outside"):
            t(3.5, 0.0, 0.0)


def test_interpolation_override_changes_little():
    base = FlightModel(load("f16-lofi"))
    spline = FlightModel(load("f16-lofi", interpolation="pchip"))
    a = base.trim(150.0, 1000.0).states["alpha"]
    b = spline.trim(150.0, 1000.0).states["alpha"]
    assert abs(a - b) < np.radians(0.5) and a != b


def test_list_and_info():
    res = CliRunner().invoke(main, ["aircraft", "list", "--json"])
    assert res.exit_code == 0
    items = json.loads(res.output)
    assert [i["name"] for i in items] == ["f16-hifi", "f16-lofi", "f4"]
    assert all("TP-1538" in i["provenance"] for i in items if i["name"].startswith("f16"))
    res = CliRunner().invoke(main, ["info", "--aircraft", "f16-lofi"])
    assert res.exit_code == 0 and "DLDR" in res.output and "provenance" in res.output
    res = CliRunner().invoke(main, ["info"])
    assert res.exit_code == 0 and "reconstruction" in res.output


def test_reduced_system_continues():
    """The continuation engine runs on the F-16's reduced system (elevator sweep from a trim)."""
    m = FlightModel(load("f16-lofi"))
    tr = m.trim(150.0, 3000.0)
    sys_ = m.as_system("delta_e", controls={k: v for k, v in tr.controls.items() if k != "delta_e"}, h=3000.0)
    x0 = np.array([tr.states[k] for k in sys_.state_names])
    assert np.max(np.abs(sys_.rhs(x0, np.array([tr.controls["delta_e"]])))) < 1e-9
    br = continue_equilibrium(sys_, x0, np.array([tr.controls["delta_e"]]), 0,
                              ContinuationOptions(ds=0.01, ds_max=0.02, max_steps=15, p_min=-0.2, p_max=0.2),
                              directions=(+1,))
    assert len(br.parameter) > 5 and np.ptp(br.parameter) > 0
    assert br.eigenvalues is not None and br.eigenvalues.shape[1] == 9


def test_format_doc_example_builds_and_trims(tmp_path):
    """The 'third aircraft' of docs/aircraft-format.md works as written."""
    doc = (Path(__file__).resolve().parents[1] / "docs" / "aircraft-format.md").read_text()
    (yml,) = [b for b in re.findall(r"```yaml\n(.*?)```", doc, re.S) if b.startswith("name: mytrainer")]
    (csv,) = re.findall(r"```csv\n(.*?)```", doc, re.S)
    d = tmp_path / "mytrainer"
    d.mkdir()
    (d / "aircraft.yaml").write_text(yml)
    (d / "lift.csv").write_text(csv)
    res = CliRunner().invoke(main, ["trim", "--aircraft", str(d), "--speed", "120", "--altitude", "1000",
                                    "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["residual_max_si"] < 1e-9 and 0 < out["controls"]["thrust"] < 20000
    res = CliRunner().invoke(main, ["info", "--aircraft", str(d)])
    assert res.exit_code == 0 and "lift.csv" in res.output


_DERIVED = '''
derived:
  w1:
    unit: deg
    terms: [{constant: 2, times: [alpha/1deg]}, {constant: -1, times: [qbar/ps]}]
    limit: [-5, 5]
  w2:
    unit: "1"
    terms: [{constant: 1, times: [w1/10deg]}]
'''


def test_derived_variables(copy):
    """`derived`: declared sums of terms (with `NAME/NAME` ratios) in their unit, limited, usable by later
    derived variables and by the build-up."""
    _edit(copy / "aircraft.yaml", "\ntables:\n", _DERIVED + "\ntables:\n")
    _edit(copy / "aircraft.yaml", "    CX:\n      - CX\n", "    CX:\n      - CX\n      - {constant: 0.01, times: [w2]}\n")
    m = FlightModel(load(str(copy)))
    base = FlightModel(load("f16-lofi"))
    x = [150.0, np.radians(1.0), 0, 0, np.radians(1.0), 0, 0, 0, 0, 0, 0, 0]
    ctl = m.controls({"throttle": 0.3})
    env = m.environment(x, ctl, m.params())
    w1 = 2.0 - env["qbar"] / env["ps"]
    assert np.degrees(env["w1"]) == pytest.approx(w1, rel=1e-12)
    assert env["w2"] == pytest.approx(w1 / 10, rel=1e-12)
    assert m.coefficients(env)["CX"] - base.coefficients(base.environment(x, ctl, base.params()))["CX"] == \
        pytest.approx(0.01 * w1 / 10, rel=1e-12)
    hi = m.environment([150.0, np.radians(30.0)] + x[2:], ctl, m.params())
    assert np.degrees(hi["w1"]) == pytest.approx(5.0) and hi["w2"] == pytest.approx(0.5)


@pytest.mark.parametrize("old,new,key", [
    ("terms: [{constant: 1, times: [w1/10deg]}]", "terms: [{constant: 1, times: [w2/10deg]}]",
     "derived.w2.terms[0].times[0]"),                       # itself: not yet defined
    ("times: [qbar/ps]", "times: [qbar/V]", "derived.w1.terms[1].times[0]"),   # ratio of unlike dimensions
    ("limit: [-5, 5]", "limit: [5, -5]", "derived.w1.limit"),
    ("  w2:\n", "  alpha:\n", "derived.alpha"),
])
def test_derived_variable_errors(copy, old, new, key):
    _edit(copy / "aircraft.yaml", "\ntables:\n", _DERIVED + "\ntables:\n")
    _edit(copy / "aircraft.yaml", old, new)
    code, out = _rhs(copy)
    assert code == 2 and key in out, out
