"""The special-points JSON contract of design.md: keys, display units, complex values, file order."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.cli import main
from f4bif.io import hdf5
from f4bif.io.points import point_records, points_table
from f4bif.units import DEG
from test_hdf5 import make_branch, make_periodic


def test_records_from_objects():
    b, pb = make_branch("0"), make_periodic()
    recs = point_records([b], [pb])
    assert [r["type"] for r in recs] == ["HB", "LP", "NS"]
    hb, lp, ns = recs
    assert hb["branch"] == "0" and hb["label"] == "A" and hb["index"] == 3 and hb["status"] == "located"
    assert hb["parameter"] == {"delta_stab": pytest.approx(-8.5, rel=1e-14)}
    assert list(hb["state"]) == list(b.state_names)
    assert hb["state"]["alpha"] == pytest.approx(b.special_points[0].state[3] / DEG, rel=1e-14)
    assert hb["state"]["V"] == pytest.approx(b.special_points[0].state[5], rel=1e-14)   # m/s unchanged
    assert hb["frequency"] == 5.51 and hb["lyapunov"] == -0.25
    assert "eigenvector" not in hb
    assert lp["status"] == "bracketed" and "frequency" not in lp
    assert ns["branch"] == "A:HB0" and ns["kind"] == "periodic" and ns["period"] == 1.2
    mu = pb.special_points[0].data["multipliers"]
    assert ns["multipliers"] == [[pytest.approx(m.real), pytest.approx(m.imag)] for m in mu]
    json.dumps(recs, allow_nan=False)          # strict JSON: no NaN or complex left


def test_cli_json_matches_objects(tmp_path):
    b, pb = make_branch("0"), make_periodic()
    path = tmp_path / "r.h5"
    hdf5.write_results(path, branches=[b], periodic=[pb])
    r = CliRunner().invoke(main, ["points", str(path), "--json"])
    assert r.exit_code == 0
    got = json.loads(r.stdout)
    want = json.loads(json.dumps(point_records([b], [pb])))
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g.keys() == w.keys()
        assert g["type"] == w["type"] and g["branch"] == w["branch"]
        for k in g["state"]:
            assert g["state"][k] == pytest.approx(w["state"][k], rel=1e-13, abs=1e-13)
    r = CliRunner().invoke(main, ["points", str(path), "--json", "--branch", "A:HB0"])
    assert [p["type"] for p in json.loads(r.stdout)] == ["NS"]
    r = CliRunner().invoke(main, ["points", str(path), "--branch", "Q"])
    assert r.exit_code == 2 and "no branch 'Q'" in r.stderr


def test_table_and_nan():
    b = make_branch("0")
    b.special_points[1].state = b.special_points[1].state.copy()
    b.special_points[1].state[0] = np.nan
    recs = point_records([b])
    assert recs[1]["state"]["p"] is None
    text = points_table([b], states=["alpha", "beta"])
    head, row1, row2 = text.splitlines()
    assert "delta_stab [deg]" in head and "alpha [deg]" in head
    assert row1.split()[:5] == ["A", "3", "HB", "1", "located"]
    assert "omega=5.51 rad/s" in row1 and "l1=-0.25" in row1
    assert points_table([]) == "no special points"


def test_filter_by_type(tmp_path):
    path = tmp_path / "r.h5"
    hdf5.write_results(path, branches=[make_branch("0")], periodic=[make_periodic()])
    r = CliRunner().invoke(main, ["points", str(path), "--json", "--type", "hb", "--type", "NS"])
    assert r.exit_code == 0 and [p["type"] for p in json.loads(r.stdout)] == ["HB", "NS"]
    r = CliRunner().invoke(main, ["points", str(path), "--type", "XX"])
    assert r.exit_code == 2 and "--type" in r.stderr
