"""HDF5 results: round trip of branches and special points, display units on disk, atomic writes."""

from __future__ import annotations

import os

import h5py
import numpy as np
import pytest

from f4bif.results import Branch, PeriodicBranch, PointStatus, PointType, SpecialPoint
from f4bif.io import hdf5
from f4bif.errors import CaseError
from f4bif.units import DEG

NAMES = ("p", "q", "r", "alpha", "beta", "V", "phi", "theta")


def make_branch(bid="0", n=7, label="A", eigvec=True):
    rng = np.random.default_rng(int(bid) if bid.isdigit() else 3)
    N = n
    states = rng.normal(size=(N, 8)) * 0.2
    states[:, 5] = 150 + rng.normal(size=N)
    ev = rng.normal(size=(N, 8)) + 1j * rng.normal(size=(N, 8))
    hb = SpecialPoint(PointType.HB, 3, {"delta_stab": -8.5 * DEG}, states[3] + 0.01,
                      bracket=(0.1, 0.2), tolerance=1e-11,
                      data={"frequency": 5.51, "lyapunov": -0.25, "eigenvector": ev[3]})
    lp = SpecialPoint(PointType.LP, 5, {"delta_stab": -3 * DEG}, states[5], status=PointStatus.BRACKETED)
    return Branch(id=bid, parameter_name="delta_stab", state_names=NAMES,
                  parameter=np.linspace(-0.3, 0.1, N), states=states, arclength=np.cumsum(np.ones(N) * 0.01),
                  eigenvalues=ev, stable=ev.real.max(axis=1) < 0, n_unstable=(ev.real > 0).sum(axis=1),
                  eigenvectors=rng.normal(size=(N, 8, 8)) + 0j if eigvec else None,
                  sensitivities=rng.normal(size=(N, 8, 1)) + 1j if eigvec else None,
                  sensitivity_names=("delta_stab",) if eigvec else (),
                  extra={"delta_tv": np.linspace(0, 0.3, N)},
                  special_points=[hb, lp], label=label, stop_reason="reached p_min",
                  options={"ds": 0.01, "detect": ["HB", "LP"]})


def make_periodic():
    N, M = 4, 6
    rng = np.random.default_rng(9)
    prof = rng.normal(size=(N, M, 8)) * 0.1
    prof[..., 5] += 140
    mu = rng.normal(size=(N, 8)) + 1j * rng.normal(size=(N, 8))
    return PeriodicBranch(id="A:HB0", parameter_name="delta_stab", state_names=NAMES,
                          parameter=np.linspace(-0.15, -0.2, N), period=np.linspace(1.1, 1.3, N),
                          arclength=np.arange(N) * 0.1, mesh=np.tile(np.linspace(0, 1, M), (N, 1)),
                          profiles=prof, state_max=prof.max(axis=1), state_min=prof.min(axis=1),
                          multipliers=mu, stable=np.array([True, True, False, False]),
                          trivial_multiplier_error=np.full(N, 1e-9),
                          special_points=[SpecialPoint(PointType.NS, 2, {"delta_stab": -11.8 * DEG}, prof[2, 0],
                                                       data={"multipliers": mu[2], "period": 1.2})],
                          source="0:HB0", label="WR", stop_reason="max_steps")


def _same_branch(a: Branch, b: Branch):
    assert (a.id, a.label, a.kind, a.parameter_name, a.stop_reason) == (b.id, b.label, b.kind, b.parameter_name,
                                                                        b.stop_reason)
    assert a.state_names == b.state_names
    np.testing.assert_allclose(b.parameter, a.parameter, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(b.states, a.states, rtol=1e-14, atol=1e-16)
    np.testing.assert_array_equal(b.arclength, a.arclength)
    np.testing.assert_array_equal(b.eigenvalues, a.eigenvalues)
    np.testing.assert_array_equal(b.stable, a.stable)
    np.testing.assert_array_equal(b.n_unstable, a.n_unstable)
    if a.eigenvectors is not None:
        np.testing.assert_array_equal(b.eigenvectors, a.eigenvectors)
        np.testing.assert_array_equal(b.sensitivities, a.sensitivities)
        assert b.sensitivity_names == a.sensitivity_names
    np.testing.assert_allclose(b.extra["delta_tv"], a.extra["delta_tv"], rtol=1e-14)
    assert b.options == a.options
    assert len(b.special_points) == len(a.special_points)
    for p, q in zip(a.special_points, b.special_points):
        assert (p.type, p.index, p.status, p.bracket, p.tolerance) == (q.type, q.index, q.status, q.bracket,
                                                                       q.tolerance)
        assert q.parameter.keys() == p.parameter.keys()
        for k in p.parameter:
            assert q.parameter[k] == pytest.approx(p.parameter[k], rel=1e-14)
        np.testing.assert_allclose(q.state, p.state, rtol=1e-14, atol=1e-16)
        assert q.data.keys() == p.data.keys()
        for k in p.data:
            np.testing.assert_array_equal(np.asarray(q.data[k]), np.asarray(p.data[k]))


def test_round_trip(tmp_path):
    path = tmp_path / "r.h5"
    b0, b1, pb = make_branch("0"), make_branch("1", n=6, label=None, eigvec=False), make_periodic()
    sched = {"alpha": (np.array([18.6, 40.0]), "deg"), "delta_tv": (np.array([0.0, 17.84]), "deg"),
             "@attrs": {"state": "alpha"}}
    hdf5.write_results(path, branches=[b0, b1], periodic=[pb], extra_groups={"schedule": sched},
                       case_text="name: x\n", settings={"continuation": {"ds": 0.01}}, meta={"case_name": "x"})
    res = hdf5.read_results(path)
    assert [b.id for b in res.branches] == ["0", "1"]
    _same_branch(b0, res.branches[0])
    _same_branch(b1, res.branches[1])
    assert res.branch("A") is res.branches[0]
    q = res.periodic[0]
    assert (q.id, q.source, q.label, q.stop_reason) == ("A:HB0", "0:HB0", "WR", "max_steps")
    np.testing.assert_allclose(q.profiles, pb.profiles, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(q.state_max, pb.state_max, rtol=1e-14, atol=1e-16)
    np.testing.assert_array_equal(q.multipliers, pb.multipliers)
    np.testing.assert_array_equal(q.stable, pb.stable)
    assert q.special_points[0].type is PointType.NS
    assert q.special_points[0].parameter["delta_stab"] == pytest.approx(-11.8 * DEG, rel=1e-14)
    assert res.case_text == "name: x\n"
    assert res.settings == {"continuation": {"ds": 0.01}}
    assert res.meta["case_name"] == "x" and res.meta["f4bif_version"]
    assert res.meta["created"].endswith("+00:00")
    np.testing.assert_array_equal(res.extra["schedule"]["delta_tv"], [0.0, 17.84])
    assert res.extra["schedule"]["@attrs"]["state"] == "alpha"
    with pytest.raises(CaseError, match="no branch 'Z'"):
        res.branch("Z")


def test_display_units_on_disk(tmp_path):
    path = tmp_path / "r.h5"
    b = make_branch("0")
    hdf5.write_results(path, branches=[b])
    with h5py.File(path, "r") as f:
        g = f["branches/0"]
        np.testing.assert_allclose(g["parameter"][()], b.parameter / DEG, rtol=1e-15)
        assert g["parameter"].attrs["units"] == "deg"
        u = list(g["states"].attrs["units"])
        assert u == ["deg/s"] * 3 + ["deg"] * 2 + ["m/s"] + ["deg"] * 2
        np.testing.assert_allclose(g["states"][:, 3], b.states[:, 3] / DEG, rtol=1e-15)
        np.testing.assert_array_equal(g["states"][:, 5], b.states[:, 5])
        assert g["special_points/parameter"][0, 0] == pytest.approx(-8.5, rel=1e-14)

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                assert "units" in obj.attrs, name
        f.visititems(visit)


def test_atomic_write_keeps_old_file(tmp_path, monkeypatch):
    path = tmp_path / "r.h5"
    hdf5.write_results(path, branches=[make_branch("0")], case_text="old")
    before = path.read_bytes()

    def boom(root, b):
        root.create_group(b.id).create_dataset("half", data=np.zeros(10))
        raise RuntimeError("disk full")

    monkeypatch.setattr(hdf5, "_write_branch", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        hdf5.write_results(path, branches=[make_branch("0")], case_text="new")
    assert path.read_bytes() == before
    assert hdf5.read_results(path).case_text == "old"
    assert sorted(os.listdir(tmp_path)) == ["r.h5"]      # no temporary left behind


def test_bad_inputs(tmp_path):
    with pytest.raises(CaseError, match="result file not found"):
        hdf5.read_results(tmp_path / "none.h5")
    (tmp_path / "junk.h5").write_text("not hdf5")
    with pytest.raises(CaseError, match="not an HDF5 file"):
        hdf5.read_results(tmp_path / "junk.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(CaseError, match="not an f4bif result file"):
        hdf5.read_results(tmp_path / "other.h5")
    with pytest.raises(ValueError, match="duplicate branch"):
        hdf5.write_results(tmp_path / "d.h5", branches=[make_branch("0"), make_branch("0")])
    with pytest.raises(ValueError, match="reserved"):
        hdf5.write_results(tmp_path / "d.h5", extra_groups={"case": {}})
    assert not (tmp_path / "d.h5").exists()


def test_large_arrays_compressed_lossless(tmp_path):
    b = make_branch("0", n=700)                 # states (700, 8) = 5600 values
    path = tmp_path / "big.h5"
    hdf5.write_results(path, branches=[b])
    with h5py.File(path, "r") as f:
        assert f["branches/0/states"].compression == "gzip"
        assert f["branches/0/parameter"].compression is None
    np.testing.assert_allclose(hdf5.read_results(path).branches[0].states, b.states, rtol=1e-14, atol=1e-16)
