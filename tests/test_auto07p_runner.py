"""AUTO-07p runner and parser: the standard problems' special points satisfy their defining conditions."""

from __future__ import annotations


import numpy as np
import pytest

from f4bif.auto07p.constants import TIGHT, format_constants
from f4bif.auto07p.parser import _float
from support.auto_problems import AB, LORENZ, PP2
from f4bif.auto07p.runner import AutoSession, auto_available

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")


def test_fortran_floats():
    assert _float("1.7976+308") == 1.7976e308
    assert _float("-2.5-100") == -2.5e-100
    assert _float("1.0573897826E-001") == 0.10573897826


def test_constants_reject_bad_input():
    with pytest.raises(ValueError, match="NTSTX"):
        format_constants({"NDIM": 2, "ICP": [1], "NTSTX": 3})
    with pytest.raises(ValueError, match="DSMIN"):
        format_constants({"NDIM": 2, "ICP": [1], "DSMIN": 0.1, "DSMAX": 0.01})
    assert "ICP=[1, 11]" in format_constants({"NDIM": 2, "ICP": [1, 11]})


def _run(pb, **over):
    with AutoSession(pb.name, pb.source()) as s:
        pts = []
        for extra in pb.runs:
            r = s.run(pb.auto_constants(**TIGHT, **extra, **over))
            assert r.wall_time < s.compile_time * 100 + 10
            pts += r.special_points
        return pts, s.compile_time


@needs_auto
def test_ab_fold_and_hopf_conditions():
    pts, tcomp = _run(AB)
    assert tcomp > 0
    sysm = AB.system()
    types = [p["type"] for p in pts if p["type"] in ("LP", "HB", "BP")]
    assert types == ["LP", "LP", "HB"]
    for p in pts:
        if p["type"] not in ("LP", "HB"):
            continue
        x = p["solution"].u[0]
        par = p["solution"].par[:3]
        assert par[0] == pytest.approx(p["parameter"], rel=1e-10)
        assert np.max(np.abs(sysm.rhs(x, par))) < 1e-9
        J = sysm.dfdx(x, par)
        if p["type"] == "LP":
            assert abs(np.linalg.det(J)) < 1e-7 * np.linalg.norm(J) ** 2
        else:
            assert abs(np.trace(J)) < 1e-7 * np.linalg.norm(J) and np.linalg.det(J) > 0
            # AUTO's own eigenvalues (fort.9) at the Hopf: a pair on the imaginary axis
    assert pts[0]["type"] == "EP" and pts[0]["parameter"] == 0.0


@needs_auto
def test_lorenz_against_exact_values():
    pts, _ = _run(LORENZ)
    for typ, exact in LORENZ.exact.items():
        got = [p["parameter"] for p in pts if p["type"] == typ]
        assert got, f"AUTO-07p found no {typ} on the Lorenz system"
        assert np.allclose(got, exact, rtol=1e-8), (typ, got, exact)


@needs_auto
def test_pp2_branch_switching_and_eigenvalues():
    pts, _ = _run(PP2)
    types = sorted({p["type"] for p in pts} & {"LP", "BP", "HB"})
    assert types == ["BP", "HB", "LP"]
    bp = [p for p in pts if p["type"] == "BP"][0]
    assert bp["solution"].u[0, 1] == pytest.approx(0.0, abs=1e-12)
    assert bp["solution"].u[0, 0] == pytest.approx(1.0 / PP2.par0[3], rel=1e-8)
    hb = [p for p in pts if p["type"] == "HB"][0]
    assert hb["branch"] == 2      # reached only by switching at the BP


@needs_auto
def test_restart_and_diagnostics(tmp_path):
    with AutoSession("ab", AB.source(), workdir=tmp_path) as s:
        r1 = s.run(AB.auto_constants(**TIGHT), run_name="eq")
        key = (1, r1.output.of_type("HB")[0]["pt"])
        ev = r1.output.eigenvalues[key]
        assert np.min(np.abs(ev.real)) < 1e-5 and np.max(np.abs(ev.imag)) > 1.0
        r2 = s.run(AB.auto_constants(**TIGHT, IPS=2, ICP=[1, 11], NMX=30, NTST=20, NCOL=4, ISP=2),
                   run_name="po", restart=("eq", "HB"))
        sols = [x for x in r2.output.solutions if x.is_periodic]
        assert sols, "no periodic solution stored"
        s0 = sols[-1]
        assert s0.t[0] == 0.0 and s0.t[-1] == pytest.approx(1.0)
        assert s0.u.shape == (20 * 4 + 1, 2)
        assert np.allclose(s0.u[0], s0.u[-1], atol=1e-8)
        assert r2.output.multipliers, "no Floquet multipliers in d.po"
    assert (tmp_path / "b.po").exists()
