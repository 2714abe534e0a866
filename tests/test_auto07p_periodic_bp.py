"""The pitchfork of cycles of tests/test_periodic_bp.py against AUTO-07p: the BP (ISP=2) and the family
AUTO switches onto there (ISW=-1), compared with f4bif's `bp_start` family at mu = 0.75."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.auto07p.constants import TIGHT
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.periodic import PeriodicOptions, bp_start, continue_periodic
from f4bif.results import PointType
from support.auto_problems import fortran_source
from support.pitchfork_cycles import HOPF, MU0, SYSTEM

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")

BODY = """  DOUBLE PRECISION R2, Z2
  R2=U(1)**2+U(2)**2
  Z2=U(3)**2
  F(1)=(PAR(1)+0.5D0*Z2)*U(1)-(1.0D0+Z2)*U(2)-U(1)*R2
  F(2)=(1.0D0+Z2)*U(1)+(PAR(1)+0.5D0*Z2)*U(2)-U(2)*R2
  F(3)=(PAR(1)-0.5D0)*U(3)-U(3)**3
"""
AT = 0.75


def _auto():
    cyc = dict(NDIM=3, IPS=2, ICP=[1, 11], NTST=20, NCOL=4, ISP=2, ILP=1, NPR=1000, DS=0.01, DSMIN=1e-6,
               DSMAX=0.05, UZSTOP={1: [1.0]}, **TIGHT)
    with AutoSession("pitchfork_cycles", fortran_source(BODY, np.zeros(3), np.array([-0.2]))) as s:
        s.run(dict(NDIM=3, IPS=1, ICP=[1], ILP=1, ISP=1, ISW=1, NMX=100, NPR=1000, DS=0.01, DSMIN=1e-5,
                   DSMAX=0.05, UZSTOP={1: [-0.3, 0.2]}, **TIGHT), run_name="eq")
        po = s.run(dict(cyc, ISW=1, NMX=200), run_name="po", restart=("eq", "HB"))
        bps = po.output.of_type("BP")
        assert len(bps) == 1, "AUTO-07p found no single BP of cycles"
        sw = s.run(dict(cyc, ISW=-1, NMX=60, UZR={1: [AT]}), run_name="bp", restart=("po", "BP"))
        uz = [p["solution"] for p in sw.output.of_type("UZ") if abs(p["parameter"] - AT) < 1e-9]
    assert uz, "AUTO-07p's switched family has no orbit at mu = 0.75"
    return float(bps[0]["parameter"]), uz[0]


@needs_auto
def test_bp_of_cycles_matches_auto():
    p_auto, sol = _auto()
    opts = dict(ntst=20, ncol=4, ds=0.05, ds_max=0.1, max_steps=40, p_max=1.0)
    fam = continue_periodic(SYSTEM, HOPF, "mu", PeriodicOptions(detect={"LPC", "PD", "NS", "BP"}, **opts))
    bp = next(sp for sp in fam.special_points if sp.type == PointType.BP)
    assert abs(bp.parameter["mu"] - p_auto) < 1e-6 and abs(p_auto - MU0) < 1e-6
    other = continue_periodic(SYSTEM, bp_start(SYSTEM, bp, "mu"), "mu",
                              PeriodicOptions(user_points=(AT,), **opts))
    k = other.options["user_point_indices"][0]
    z_auto = np.asarray(sol.u)[:, 2]
    assert np.ptp(z_auto) < 1e-8 and abs(abs(z_auto[0]) - np.sqrt(AT - MU0)) < 1e-6
    assert abs(other.state_max[k, 2] - abs(z_auto[0])) < 1e-6
    assert abs(other.period[k] - float(sol.period)) < 1e-6 * sol.period
