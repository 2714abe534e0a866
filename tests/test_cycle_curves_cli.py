"""`f4bif periodic CASE --curve RESULT.h5 --label N --second NAME` on the F-4: the wing-rock torus (NS)
point of a small version of cases/fig2_wing_rock.yaml continued a few steps in (delta_stab, delta_a);
the group `cycle_curves` of the result, `points` and `plot` reading it, bad input, partial results."""

from __future__ import annotations

import json
import os
import shutil

import h5py
import numpy as np
import pytest

from f4bif.io.case import load_case
from f4bif.io.hdf5 import read_results
from f4bif.io.points import points_json, points_table
from f4bif.results import (
    CycleCurve,
    PeriodicBranch,
    PointStatus,
    PointType,
    SpecialPoint,
)
from f4bif.runs import cycles2
from f4bif.units import DEG

# the family of fig2_wing_rock.yaml on a coarse mesh, from the Hopf point to the torus (NS) point
FAMILY_CASE = """\
name: wr
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -5, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
free_parameter: {name: delta_stab, min: -14, max: 0}
start:
  trim: {alpha_guess_deg: 15}
continuation: {ds: 0.05, ds_max: 1.0, max_steps: 200, direction: backward, detect: [HB]}
periodic:
  ntst: 20
  ds: 0.02
  ds_max: 0.3
  max_steps: 100
  detect: [LPC, PD, NS]
  stop_on: [NS]
"""
# the same model and mesh; the curve's settings: a few steps each way
CURVE_CASE = FAMILY_CASE.replace("max_steps: 100", "max_steps: 3")
# a longer torus curve, to the ends of a range of the second parameter
R1_CASE = FAMILY_CASE.replace("max_steps: 100", "max_steps: 40").replace("ds_max: 0.3", "ds_max: 0.5")
TORUS_DEG = -11.8                     # the paper's torus point (fig. 2); the coarse mesh lands near it


@pytest.fixture(scope="module")
def family(tmp_path_factory):
    """(directory, family result, LAB of its NS point, the curve case) -- one `periodic` run."""
    from click.testing import CliRunner

    from f4bif.cli import main
    d = tmp_path_factory.mktemp("wr")
    (d / "family.yaml").write_text(FAMILY_CASE)
    (d / "curve.yaml").write_text(CURVE_CASE)
    (d / "r1.yaml").write_text(R1_CASE)
    old = os.getcwd()
    os.chdir(d)
    try:
        r = CliRunner().invoke(main, ["--quiet", "periodic", "family.yaml", "-o", "wr.h5", "--no-plots"],
                               catch_exceptions=False)
        assert r.exit_code == 0, r.output
        r = CliRunner().invoke(main, ["points", "wr.h5", "--json"], catch_exceptions=False)
    finally:
        os.chdir(old)
    recs = json.loads(r.stdout)
    lab = next(i + 1 for i, p in enumerate(recs) if p["type"] == "NS")
    assert abs(recs[lab - 1]["parameter"]["delta_stab"] - TORUS_DEG) < 0.5
    return d, d / "wr.h5", lab


@pytest.fixture(scope="module")
def curve(family):
    """The NS curve through the torus point, 3 steps each way in (delta_stab, delta_a)."""
    from click.testing import CliRunner

    from f4bif.cli import main
    d, _, lab = family
    old = os.getcwd()
    os.chdir(d)
    try:
        r = CliRunner().invoke(main, ["--quiet", "periodic", "curve.yaml", "--curve", "wr.h5", "--label", str(lab),
                                      "--second", "delta_a", "--second-range", "-10", "10"],
                               catch_exceptions=False)
    finally:
        os.chdir(old)
    assert r.exit_code == 0, r.output
    return d / f"wr_curve{lab}.h5", r.output


def test_ns_curve_group_and_start(family, curve):
    d, h5, lab = family
    out, text = curve
    assert "NS curve" in text and "max_steps (3) reached" in text
    assert (d / f"wr_curve{lab}.png").stat().st_size > 1000
    with h5py.File(out, "r") as f:
        assert "cycle_curves" in f and list(f["cycle_curves"].attrs["order"]) == [f"NS{lab}"]
        g = f["cycle_curves"][f"NS{lab}"]
        assert g.attrs["kind"] == "NS curve" and list(g.attrs["parameter_names"]) == ["delta_stab", "delta_a"]
        n = int(g.attrs["n_points"])
        assert n == 7                                       # 3 steps each way and the start
        for name, shape in (("parameter", (n, 2)), ("period", (n,)), ("theta", (n,)), ("l2_norm", (n,)),
                            ("n_unstable", (n,)), ("state_max", (n, 8)), ("multipliers", (n, 8))):
            assert g[name].shape == shape, name
        assert list(g["parameter"].attrs["units"]) == ["deg", "deg"]
        assert "special_points" in g
    res = read_results(out)
    assert not res.branches and not res.periodic and res.complete
    (c,) = res.cycle_curves
    assert isinstance(c, CycleCurve) and c.source.startswith(f"wr.h5:LAB {lab} (NS")
    k = int(c.options["start_index"])
    assert k == 3 and np.all(np.diff(c.pb) > 0)              # the start in the middle, delta_a increasing
    fam = read_results(h5).periodic[0]
    ns = next(sp for sp in fam.special_points if sp.type == PointType.NS)
    # the curve starts on the torus point: to the locating tolerance
    tol = fam.options.get("locate_tol", 1e-7)
    assert c.pb[k] == 0.0
    assert abs(c.pa[k] - ns.parameter["delta_stab"]) < tol          # measured 1.6e-8 rad
    assert abs(c.theta[k] - ns.data["ns_angle"]) < 1e-5             # 1.5e-6 rad (2.0 tables; 1.2e-7 with 1.0)
    assert abs(c.period[k] - ns.data["period"]) < 1e-6              # 5e-8 s
    assert np.all((c.theta > 0) & (c.theta < np.pi))
    assert np.all(np.abs(c.pa / DEG - TORUS_DEG) < 0.5)


def test_points_and_plot_read_the_curve(family, curve, run_cli):
    d, _, lab = family
    out, _ = curve
    r = run_cli(["points", str(out)], d)
    assert r.exit_code == 0, r.output
    rows = [line.split() for line in r.stdout.splitlines()]
    assert "delta_a" in r.stdout.splitlines()[0]
    ends = [row for row in rows if row[0] == f"NS{lab}" and row[2] == "EP"]
    assert len(ends) == 2 and "theta=" in r.stdout
    r = run_cli(["points", str(out), "--json"], d)
    assert r.exit_code == 0 and json.loads(r.stdout) == []          # no codim-2 point in 3 steps
    r = run_cli(["plot", str(out), "--x", "delta_stab", "--y", "delta_a", "-o", "plane.png"], d)
    assert r.exit_code == 0, r.output
    r = run_cli(["plot", str(out), "--x", "delta_a", "--y", "theta", "--y", "amplitude:p", "-o", "m.png"], d)
    assert r.exit_code == 0, r.output
    assert (d / "plane.png").stat().st_size > 1000 and (d / "m.png").stat().st_size > 1000
    r = run_cli(["plot", str(out), "--x", "delta_a", "--y", "alpha"], d)
    assert r.exit_code == 2 and "--y" in r.stderr and "'alpha'" in r.stderr


def test_codim2_points_in_the_json_contract(family, curve, tmp_path):
    """A curve's codim-2 points follow the special-points contract (and get LABs after the families')."""
    out, _ = curve
    c = read_results(out).cycle_curves[0]
    k = int(c.options["start_index"])
    r1 = SpecialPoint(PointType.R1, k, {"delta_stab": float(c.pa[k]), "delta_a": float(c.pb[k])},
                      c.profiles[k][0], PointStatus.BRACKETED, (0.0, 0.1), 1e-3,
                      {"period": float(c.period[k]), "ns_angle": 0.0, "multipliers": c.multipliers[k]})
    c.special_points = [r1]
    recs = json.loads(points_json([], [], [c]))
    (rec,) = recs
    assert rec["type"] == "R1" and rec["kind"] == "NS curve" and rec["status"] == "bracketed"
    assert set(rec["parameter"]) == {"delta_stab", "delta_a"} and rec["ns_angle"] == 0.0
    assert len(rec["multipliers"]) == 8 and rec["period"] == pytest.approx(c.period[k])
    table = points_table([], curves=[c])
    assert table.splitlines()[1].split()[:5] == [c.id, str(k), "R1", "1", "bracketed"]


def test_curve_kind_of_each_start():
    fam = PeriodicBranch("P0", "delta_stab", ("x",), *(np.zeros(1) for _ in range(3)), np.zeros((1, 1)),
                         np.zeros((1, 1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)),
                         np.zeros(1, bool), np.zeros(1))

    def curve_of(kind):
        z = np.zeros(1)
        return CycleCurve("C", kind, ("a", "b"), ("x",), z, z, z, z, z, z, z, z, z, z)

    def sp(t):
        return SpecialPoint(PointType(t), 0, {}, np.zeros(1))

    assert [cycles2.curve_kind(fam, sp(t), 1) for t in ("LPC", "PD", "NS")] == ["LPC", "PD", "NS"]
    assert cycles2.curve_kind(curve_of("NS curve"), sp("R1"), 1) == "LPC"
    assert cycles2.curve_kind(curve_of("NS curve"), sp("R2"), 1) == "PD"
    assert cycles2.curve_kind(curve_of("LPC curve"), sp("LPPD"), 1) == "PD"
    assert cycles2.curve_kind(curve_of("PD curve"), sp("LPPD"), 1) == "LPC"
    assert cycles2.curve_kind(curve_of("NS curve"), sp("LPNS"), 1) == "LPC"
    assert cycles2.curve_kind(curve_of("NS curve"), sp("PDNS"), 1) == "PD"
    for on, t in ((fam, "BP"), (curve_of("NS curve"), "R3"), (curve_of("NS curve"), "NSNS")):
        with pytest.raises(Exception, match="a curve starts at an LPC, PD or NS point"):
            cycles2.curve_kind(on, sp(t), 7, "r.h5")


def _one_line(r, code=2):
    assert r.exit_code == code, r.output
    assert "Traceback" not in r.output
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    return r.stderr


@pytest.mark.parametrize("args, words", [
    (["--label", "1", "--second", "delta_a"], ["wr.h5", "`--label`", "HB point", "(got 1)"]),
    (["--label", "99", "--second", "delta_a"], ["wr.h5", "`--label`", "LAB 1..2", "(got 99)"]),
    (["--label", "{ns}", "--second", "gamma"], ["curve.yaml", "`--second`", "delta_a", "(got 'gamma')"]),
    (["--label", "{ns}", "--second", "delta_stab"], ["`--second`", "(got 'delta_stab')"]),
    (["--label", "{ns}", "--second", "delta_a", "--second-range", "1", "5"],
     ["wr.h5", "`--second-range`", "does not contain", "delta_a = 0", "(got '1 5')"]),
    (["--label", "{ns}", "--second", "delta_a", "--second-range", "5", "1"], ["`--second-range`", "LO < HI"]),
    (["--label", "{ns}"], ["`--second`", "second parameter"]),
    (["--second", "delta_a"], ["`--label`"]),
    (["--label", "{ns}", "--second", "delta_a", "-o", "wr.h5/c.h5"], ["`--output`", "not a directory", "wr.h5/c.h5"]),
    (["--label", "{ns}", "--second", "delta_a", "-o", "out.txt"], ["`--output`", ".h5", "out.txt"]),
])
def test_bad_input_is_one_line_and_writes_nothing(family, tmp_path, run_cli, args, words):
    d, h5, lab = family
    shutil.copy(h5, tmp_path / "wr.h5")
    shutil.copy(d / "curve.yaml", tmp_path / "curve.yaml")
    before = sorted(os.listdir(tmp_path))
    args = [a.replace("{ns}", str(lab)) for a in args]
    r = run_cli(["--quiet", "periodic", "curve.yaml", "--curve", "wr.h5", *args], tmp_path)
    err = _one_line(r)
    for w in words:
        assert w in err, err
    assert sorted(os.listdir(tmp_path)) == before


def test_curve_options_need_curve(family, run_cli):
    d, _, _ = family
    r = run_cli(["periodic", "curve.yaml", "--label", "2"], d)
    assert "`--label`" in _one_line(r) and "--curve" in r.stderr


class _StopAfter:
    """A progress object whose per-step callback raises KeyboardInterrupt after `n` steps (Ctrl-C)."""

    def __init__(self, n):
        self.n = n

    def __call__(self, stage):
        pass

    def steps(self, stage, unit="step"):
        def tell(done, total):
            if done >= self.n:
                raise KeyboardInterrupt
        return tell


def test_ctrl_c_keeps_the_points_so_far(family, tmp_path):
    d, h5, lab = family
    case = load_case(str(d / "curve.yaml"))
    out = tmp_path / "part.h5"
    with pytest.raises(KeyboardInterrupt) as info:
        cycles2.run_cycle_curve(case, str(h5), lab, "delta_a", (-10, 10), output=str(out), plots=False,
                                progress=_StopAfter(2))
    assert str(out) in info.value.kept
    res = read_results(out)
    assert not res.complete and "interrupted by Ctrl-C during the NS curve" in res.incomplete_reason
    (c,) = res.cycle_curves
    assert c.n_points == 3 and "interrupted" in c.stop_reason      # the start and 2 steps of the first way


def test_numerical_stop_writes_and_exits_4(family, tmp_path, run_cli, monkeypatch):
    d, h5, lab = family
    real = cycles2.CONTINUE["NS"]

    def failing(*a, **kw):
        c = real(*a, **kw)
        c.stop_reason = "-: max_steps (3) reached; +: step size below ds_min (1e-07) after: Newton did not converge"
        return c
    monkeypatch.setitem(cycles2.CONTINUE, "NS", failing)
    shutil.copy(h5, tmp_path / "wr.h5")
    shutil.copy(d / "curve.yaml", tmp_path / "curve.yaml")
    r = run_cli(["--quiet", "periodic", "curve.yaml", "--curve", "wr.h5", "--label", str(lab), "--second", "delta_a",
                 "--no-plots", "-o", "ns.h5"], tmp_path)
    assert r.exit_code == 4, r.output
    assert "numerical stop" in r.stderr
    res = read_results(tmp_path / "ns.h5")
    assert not res.complete and "numerical stop on the NS curve" in res.incomplete_reason
    assert res.cycle_curves[0].n_points == 7


@pytest.mark.parametrize("damage, key", [
    (lambda g: g.attrs.__setitem__("kind", "XY curve"), "@kind"),
    (lambda g: g.__delitem__("theta"), "/theta"),
    (lambda g: g.attrs.__setitem__("parameter_names", np.array(["delta_stab"], dtype=h5py.string_dtype())),
     "@parameter_names"),
])
def test_the_reader_validates_the_group(curve, tmp_path, run_cli, damage, key):
    out, _ = curve
    bad = tmp_path / "bad.h5"
    shutil.copy(out, bad)
    with h5py.File(bad, "a") as f:
        (name,) = list(f["cycle_curves"].attrs["order"])
        damage(f["cycle_curves"][name])
    r = run_cli(["points", str(bad)], tmp_path)
    err = _one_line(r)
    assert "bad.h5" in err and f"cycle_curves/{name}" in err and key in err


def test_second_range_ends_exactly(family, run_cli):
    """The torus curve for delta_a in [-0.5, 0.5] deg ends exactly on both ends of the second parameter's range.
    (The 1:1 resonance where such a curve ends, and the LPC curve started there, are tested on small systems
    in tests/test_cycle_curves.py and against AUTO-07p in tests/test_auto07p_cycles2.py; the F-4's torus curve of
    reconstruction 2.0 has no R1 within |delta_a| <= 6.8 deg.)"""
    d, _, lab = family
    r = run_cli(["--quiet", "periodic", "r1.yaml", "--curve", "wr.h5", "--label", str(lab), "--second", "delta_a",
                 "--second-range", "-0.5", "0.5", "--no-plots", "-o", "ns_r1.h5"], d)
    assert r.exit_code == 0, r.output
    (c,) = read_results(d / "ns_r1.h5").cycle_curves
    assert "-: delta_a = -0.5 deg reached" in c.stop_reason and "+: delta_a = 0.5 deg reached" in c.stop_reason
    assert c.pb[0] / DEG == pytest.approx(-0.5, abs=1e-9)
    assert c.pb[-1] / DEG == pytest.approx(0.5, abs=1e-9)
    assert np.all(np.abs(c.pa / DEG - TORUS_DEG) < 0.5)


def test_output_dir_takes_the_curve(family, tmp_path, run_cli):
    d, h5, lab = family
    shutil.copy(h5, tmp_path / "wr.h5")
    shutil.copy(d / "curve.yaml", tmp_path / "curve.yaml")
    r = run_cli(["--quiet", "periodic", "curve.yaml", "--curve", "wr.h5", "--label", str(lab), "--second", "delta_a",
                 "--no-plots", "--output-dir", "out"], tmp_path)
    assert r.exit_code == 0, r.output
    assert os.listdir(tmp_path / "out") == [f"wr_curve{lab}.h5"]
