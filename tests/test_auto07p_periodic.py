"""f4bif's periodic orbits against AUTO-07p (Roessler: PD; Langford: torus): period, amplitude, multipliers."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.auto07p.compare import f4bif_orbit_at, match_multipliers, relative_gap, solution_extrema
from f4bif.auto07p.constants import TIGHT
from support.auto_problems import CYCLE_PROBLEMS
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.continuation.options import ContinuationOptions

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")

RTOL_ORBIT = 1e-4
RTOL_PD = 1e-3


def auto_cycles(pb):
    """AUTO-07p: equilibria, the cycle family from the first HB with labelled orbits at `compare_at`."""
    with AutoSession(pb.name, pb.source()) as s:
        s.run(pb.auto_constants(**TIGHT), run_name="eq")
        lo, hi = pb.window
        c = dict(NDIM=pb.n, **pb.periodic, **TIGHT, UZR={pb.free + 1: list(pb.compare_at)},
                 UZSTOP={pb.free + 1: [lo, hi]})
        r = s.run(c, run_name="po", restart=("eq", "HB"))
    orbits = {}
    for p in r.output.of_type("UZ"):
        sol = p["solution"]
        if sol is None or not sol.is_periodic:
            continue
        if not any(abs(p["parameter"] - v) < 1e-6 for v in pb.compare_at):
            continue            # the UZSTOP end of the run
        mu = r.output.multipliers[(p["branch"], p["pt"])]
        orbits[float(sol.par[pb.free])] = (sol, mu)
    return r, orbits


def f4bif_family(pb):
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.periodic.continue_ import continue_periodic
    from f4bif.periodic.options import PeriodicOptions
    lo, hi = pb.window
    sysm = pb.system()
    eq = continue_equilibrium(sysm, pb.x0, pb.par0, pb.free,
                              ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=500, p_min=lo, p_max=hi))
    hb = [sp for sp in eq.special_points if sp.type.value == "HB"]
    assert hb, f"f4bif found no Hopf point on {pb.name}"
    opts = PeriodicOptions(ntst=pb.periodic["NTST"], ncol=pb.periodic["NCOL"], ds=0.01, ds_max=0.1,
                           max_steps=400, p_min=lo, p_max=hi)
    fam = continue_periodic(sysm, hb[0], pb.free, opts, par=pb.par0)
    return sysm, hb[0], fam, opts


@needs_auto
@pytest.mark.parametrize("name", sorted(CYCLE_PROBLEMS))
def test_cycles_match_auto(name):
    pb = CYCLE_PROBLEMS[name]
    r, orbits = auto_cycles(pb)
    assert np.allclose(sorted(orbits), sorted(pb.compare_at), atol=1e-6), sorted(orbits)
    sysm, hb, fam, opts = f4bif_family(pb)
    for typ in pb.cycle_points:            # PD (Roessler), NS (Langford)
        ref = [p["parameter"] for p in r.output.of_type(typ)]
        assert len(ref) == 1, f"AUTO-07p {typ} points: {ref}"
        ours = [sp for sp in fam.special_points if sp.type.value == typ]
        assert len(ours) == 1, f"f4bif {typ} points on the {pb.name} cycles: {ours} (stop: {fam.stop_reason})"
        p_ours = next(iter(ours[0].parameter.values()))
        assert ours[0].status.value == "located"
        assert abs(p_ours - ref[0]) <= RTOL_PD * abs(ref[0]), (typ, p_ours, ref[0])

    for p_target, (sol, mu_auto) in sorted(orbits.items()):
        one, k = f4bif_orbit_at(sysm, fam, opts, pb.par0, pb.free, p_target), 0
        assert relative_gap(one.period[k], sol.period) <= RTOL_ORBIT, (p_target, one.period[k], sol.period)
        amax, amin = solution_extrema(sol)
        amp_auto = amax - amin
        amp = one.state_max[k] - one.state_min[k]
        assert relative_gap(amp, amp_auto) <= RTOL_ORBIT, (p_target, amp, amp_auto)
        mu = match_multipliers(mu_auto, one.multipliers[k])
        # AUTO prints multipliers to 6 significant digits; tiny ones are compared absolutely
        assert relative_gap(mu, mu_auto, floor=1.0) <= RTOL_ORBIT, (p_target, mu, mu_auto)
        assert one.trivial_multiplier_error[k] < 1e-6
