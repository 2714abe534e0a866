"""Two-parameter curves of cycle bifurcations against AUTO-07p (ISW=2 from its TR and PD labels): the torus
curve of Langford's system in (alpha, beta) with its angle, and the period-doubling curve of Roessler's in
(a, b); the torus curve's 1:2 resonance where AUTO-07p's curve turns back (theta passing pi)."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.auto07p.constants import TIGHT
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.periodic import PeriodicOptions, continue_ns, continue_pd, continue_periodic
from support.auto_problems import LANGFORD, ROSSLER

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")

# AUTO-07p's two-parameter cycle runs differentiate the extended system by finite differences: its Newton
# is run to 1e-8 here (as the equilibrium codim-2 cross-check does)
CODIM2 = dict(ISW=2, ICP=[1, 2, 11], NMX=60, DSMAX=0.05, ILP=0, ISP=0, EPSL=1e-8, EPSU=1e-8, EPSS=1e-6,
              ITNW=10, NWTN=5, ITMX=30, UZSTOP={1: [-2.0, 2.0], 2: [0.0, 4.0]})
CASES = {"NS": (LANGFORD, (0.6, 0.8, 0.9)), "PD": (ROSSLER, (1.5, 2.5, 3.0))}


def _langford(x, p):           # LANGFORD's equations on (M, 3) batches too (one model call per Newton step)
    x = np.asarray(x)
    a, b, lam, om, rho, eps = p
    X, Y, Z = x[..., 0], x[..., 1], x[..., 2]
    return np.stack([(Z - b) * X - om * Y, om * X + (Z - b) * Y,
                     lam + a * Z - Z ** 3 / 3 - (X ** 2 + Y ** 2) * (1 + rho * Z) + eps * Z * X ** 3], axis=-1)


def _rossler(x, p):
    x = np.asarray(x)
    a, b, c = p
    return np.stack([-x[..., 1] - x[..., 2], x[..., 0] + a * x[..., 1], b + x[..., 2] * (x[..., 0] - c)], axis=-1)


BATCHED = {"langford": _langford, "rossler": _rossler}
RTOL = 1e-6          # measured: alpha, a within 2.4e-7, the angle within 1.2e-7 (AUTO-07p to 1e-8)


def auto_curve(pb, typ, values):
    """AUTO-07p's curve from the first `typ` point of the cycle family: {PAR(2): (PAR(1), PAR(12))} at the UZ
    points of PAR(2) = values (on an NS curve those with PAR(12) < pi: past pi AUTO-07p's curve retraces
    itself), and the largest PAR(2) on the curve."""
    with AutoSession(pb.name, pb.source()) as s:
        s.run(pb.auto_constants(**TIGHT), run_name="eq")
        c = dict(NDIM=pb.n, **pb.periodic, **TIGHT, UZSTOP={pb.free + 1: list(pb.window)})
        r = s.run(c, run_name="po", restart=("eq", "HB"))
        c2 = dict(c, **CODIM2, UZR={2: list(values)})
        start = s.run(dict(c2, DS=0.01), run_name="st", restart=("po", r.output.of_type(typ)[0]["label"]))
        out, bmax = {}, -np.inf
        for ds in (0.01, -0.01):                 # AUTO-07p: a first run that generates the starting data
            run = s.run(dict(c2, DS=ds), run_name="fw" if ds > 0 else "bw",
                        restart=("st", start.output.solutions[-1].label))
            bmax = max(bmax, float(run.output.branches[0].column("PAR(2)").max()))
            for p in run.output.of_type("UZ"):
                b = float(p["solution"].par[1])
                key = min(values, key=lambda v: abs(v - b))
                if abs(key - b) < 1e-5 and (typ == "PD" or p["solution"].par[11] < np.pi):
                    out[key] = (float(p["solution"].par[0]), float(p["solution"].par[11]))
    return out, bmax


def f4bif_curve(pb, typ, values):
    sysm = ODESystem(BATCHED[pb.name], pb.n, len(pb.par0), state_names=pb.state_names, par_names=pb.par_names)
    lo, hi = pb.window
    eq = continue_equilibrium(sysm, pb.x0, pb.par0, pb.free,
                              ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=500, p_min=lo, p_max=hi))
    hb = next(sp for sp in eq.special_points if sp.type.value == "HB")
    fam = continue_periodic(sysm, hb, pb.free, PeriodicOptions(ntst=pb.periodic["NTST"], ncol=4, ds=0.01,
                                                               ds_max=0.1, max_steps=400, p_min=lo, p_max=hi),
                            par=pb.par0)
    sp = next(q for q in fam.special_points if q.type.value == typ)
    run = continue_ns if typ == "NS" else continue_pd
    opts = PeriodicOptions(ds=0.02, ds_max=0.1, max_steps=80, newton_tol=1e-10, locate_tol=1e-9)
    return run(sysm, sp, (pb.par_names[0], pb.par_names[1]), opts, p2_range=(0.0, 4.0), user_points=values)


@needs_auto
@pytest.mark.parametrize("typ", sorted(CASES))
def test_cycle_curve_matches_auto(typ):
    pb, values = CASES[typ]
    ref, bmax = auto_curve(pb, typ, values)
    assert sorted(ref) == sorted(values), ref
    cur = f4bif_curve(pb, typ, values)
    uz = {round(sp.parameter[pb.par_names[1]], 9): sp for sp in cur.special_points if sp.type.value == "UZ"}
    for b, (a_auto, th_auto) in ref.items():
        sp = uz[round(b, 9)]
        a = sp.parameter[pb.par_names[0]]
        assert abs(a - a_auto) <= RTOL * abs(a_auto), (typ, b, a, a_auto)
        if typ == "NS":                    # AUTO-07p's PAR(12): the torus angle
            assert abs(sp.data["ns_angle"] - th_auto) <= RTOL * th_auto, (b, sp.data["ns_angle"], th_auto)
    if typ == "NS":
        # AUTO-07p's angle passes pi where its curve turns back in beta: f4bif's R2 ends the curve there
        (r2,) = [sp for sp in cur.special_points if sp.type.value == "R2"]
        assert r2.status.value == "located" and abs(r2.data["ns_angle"] - np.pi) < 1e-8
        assert abs(r2.parameter["beta"] - bmax) <= 1e-3 * bmax, (r2.parameter, bmax)
        assert bmax <= r2.parameter["beta"] + 1e-9          # AUTO's points lie on the curve below the turn
