"""Wing rock of the exported F-4 model in AUTO-07p and in f4bif: cycles to 1e-4, LPC and torus (NS) to 1e-3."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.auto07p.compare import f4bif_orbit_at, match_multipliers, relative_gap, solution_extrema
from f4bif.auto07p.export import export_model
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.continuation.options import ContinuationOptions
from f4bif.model import Aircraft
from f4bif.units import DEG

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")

NTST, NCOL = 100, 4
COMPARE_AT = (-9.0 * DEG, -10.0 * DEG, -10.5 * DEG)
P_END = -11.0 * DEG          # past the torus point


def _auto(exp):
    with AutoSession("f4wr", exp.source, language="c") as s:
        s.run(exp.constants["m"], run_name="eq")
        c = dict(exp.constants["m"])
        c.update(IPS=2, ICP=[1, 11, 6, 7], NTST=NTST, NCOL=NCOL, ISP=2, ILP=1, NMX=400, DS=0.002, DSMIN=1e-6,
                 DSMAX=0.05, EPSS=1e-6, UZR={1: list(COMPARE_AT)}, UZSTOP={1: [P_END, 9 * DEG]})
        return s.run(c, run_name="po", restart=("eq", "HB"))


@needs_auto
def test_wing_rock_family_matches_auto():
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.periodic.continue_ import continue_periodic
    from f4bif.periodic.options import PeriodicOptions

    ac = Aircraft.from_config(order=8)
    exp = export_model(ac, free="delta_stab", controls={"delta_stab": -2 * DEG}, p_range=(-21 * DEG, 9 * DEG),
                       ds=0.01, ds_max=1.0, max_steps=3000, name="f4wr")
    r = _auto(exp)
    auto_sp = {t: [p["parameter"] for p in r.output.of_type(t)] for t in ("LPC", "NS", "PD")}
    assert len(auto_sp["NS"]) == 1, f"AUTO-07p special points of the wing-rock family: {auto_sp}"

    sysm = exp.system()
    eq = continue_equilibrium(sysm, exp.x0, exp.par0, "delta_stab",
                              ContinuationOptions(ds=0.01, ds_max=1.0, max_steps=3000, p_min=-21 * DEG,
                                                  p_max=9 * DEG), directions=(-1,))
    hb = [sp for sp in eq.special_points if sp.type.value == "HB"]
    assert hb, "f4bif found no Hopf point on the symmetric branch"
    opts = PeriodicOptions(ntst=NTST, ncol=NCOL, ds=0.002, ds_max=0.05, max_steps=400, p_min=P_END,
                           p_max=9 * DEG)
    fam = continue_periodic(sysm, hb[0], "delta_stab", opts, par=exp.par0)
    ours = {t: [sp.parameter["delta_stab"] for sp in fam.special_points if sp.type.value == t]
            for t in ("LPC", "NS", "PD")}
    for t in ("LPC", "NS", "PD"):
        assert len(ours[t]) == len(auto_sp[t]), (t, ours[t], auto_sp[t])
        for a, b in zip(sorted(ours[t]), sorted(auto_sp[t])):
            assert abs(a - b) <= 1e-3 * abs(b), f"{t}: f4bif {a / DEG:.6f} deg, AUTO-07p {b / DEG:.6f} deg"

    seen = 0
    for p in r.output.of_type("UZ"):
        sol = p["solution"]
        if sol is None or not any(abs(p["parameter"] - v) < 1e-8 for v in COMPARE_AT):
            continue
        seen += 1
        mu_auto = r.output.multipliers[(p["branch"], p["pt"])]
        one, k = f4bif_orbit_at(sysm, fam, opts, exp.par0, 0, float(sol.par[0])), 0
        assert relative_gap(one.period[k], sol.period) <= 1e-4
        amax, amin = solution_extrema(sol)
        amp_auto = amax - amin
        # states that hardly move over the orbit (none here at these values) are compared absolutely
        gap = relative_gap(one.state_max[k] - one.state_min[k], amp_auto, floor=1e-3 * np.max(amp_auto))
        assert gap <= 1e-4, (p["parameter"] / DEG, gap)
        mu = match_multipliers(mu_auto, one.multipliers[k])
        assert relative_gap(mu, mu_auto, floor=1.0) <= 1e-4, (p["parameter"] / DEG, mu, mu_auto)
    assert seen == len(COMPARE_AT)
