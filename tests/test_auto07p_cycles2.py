"""Two-parameter curves of cycle bifurcations against AUTO-07p (ISW=2 from its TR, PD and LP labels): the
torus curve of Langford's system in (alpha, beta) with its angle, the period-doubling curve of Roessler's in
(a, b), the torus curve's 1:2 resonance where AUTO-07p's curve turns back (theta passing pi), and the fold
of cycles of the Bautin normal form (closed form b1 = -b2^2 / 4) against both."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.auto07p.constants import TIGHT
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.continuation.system import ODESystem
from f4bif.periodic import PeriodicOptions, continue_ns, continue_pd, continue_periodic
from support.auto_problems import LANGFORD, ROSSLER, family_point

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
    sysm, sp = family_point(pb, typ, BATCHED[pb.name])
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


BAUTIN_BODY = """  DOUBLE PRECISION R2, A
  R2=U(1)**2+U(2)**2
  A=PAR(1)+PAR(2)*R2-R2**2
  F(1)=A*U(1)-U(2)
  F(2)=U(1)+A*U(2)
"""


def _bautin(x, p):
    x = np.asarray(x)
    r2 = x[..., 0] ** 2 + x[..., 1] ** 2
    a = p[0] + p[1] * r2 - r2 * r2
    return np.stack([a * x[..., 0] - x[..., 1], x[..., 0] + a * x[..., 1]], axis=-1)


@needs_auto
def test_lpc_curve_matches_auto_and_the_closed_form():
    from f4bif.auto07p.runner import AutoSession
    from f4bif.periodic import HopfStart, continue_lpc
    from support.auto_problems import fortran_source
    values = (0.8, 1.5, 2.0)
    par0 = np.array([-0.5, 1.0])
    with AutoSession("bautin", fortran_source(BAUTIN_BODY, np.zeros(2), par0)) as s:
        s.run(dict(NDIM=2, IPS=1, ICP=[1], ILP=1, ISP=1, ISW=1, NMX=100, NPR=1000, DS=0.01, DSMIN=1e-5,
                   DSMAX=0.05, UZSTOP={1: [-0.5, 0.5]}, **TIGHT), run_name="eq")
        c = dict(NDIM=2, IPS=2, ICP=[1, 11], NTST=20, NCOL=4, ILP=1, ISP=2, ISW=1, NMX=200, NPR=1000, DS=0.01,
                 DSMIN=1e-6, DSMAX=0.05, UZSTOP={1: [-1.0, 0.5]}, **TIGHT)
        r = s.run(c, run_name="po", restart=("eq", "HB"))
        c2 = dict(c, **CODIM2, UZR={2: list(values)})
        c2["UZSTOP"] = {1: [-2.0, 0.5], 2: [0.5, 2.5]}
        start = s.run(dict(c2, DS=0.01), run_name="st", restart=("po", r.output.of_type("LPC")[0]["label"]))
        ref = {}
        for ds in (0.01, -0.01):
            run = s.run(dict(c2, DS=ds), run_name="fw" if ds > 0 else "bw",
                        restart=("st", start.output.solutions[-1].label))
            for p in run.output.of_type("UZ"):
                b2 = float(p["solution"].par[1])
                key = min(values, key=lambda v: abs(v - b2))
                if abs(key - b2) < 1e-5:
                    ref[key] = float(p["solution"].par[0])
    assert sorted(ref) == sorted(values), ref
    sysm = ODESystem(_bautin, 2, 2, par_names=("b1", "b2"))
    fam = continue_periodic(sysm, HopfStart(np.zeros(2), np.array([0.0, 1.0])), "b1",
                            PeriodicOptions(ntst=20, ds=0.02, ds_max=0.05, max_steps=60, p_min=-1, p_max=0.5))
    lpc = next(sp for sp in fam.special_points if sp.type.value == "LPC")
    cur = continue_lpc(sysm, lpc, ("b1", "b2"), PeriodicOptions(ds=0.05, ds_max=0.1, max_steps=40),
                       p2_range=(0.5, 2.5), user_points=values)
    ours = {round(sp.parameter["b2"], 9): sp.parameter["b1"] for sp in cur.special_points if sp.type.value == "UZ"}
    for b2, b1_auto in ref.items():
        exact = -b2 ** 2 / 4
        assert abs(ours[round(b2, 9)] - exact) <= 1e-10, (b2, ours[round(b2, 9)])
        # measured: AUTO-07p's b1 within 1.5e-8 (relative) of the closed form, f4bif's within 2e-14
        assert abs(b1_auto - exact) <= 1e-7 * abs(exact), (b2, b1_auto, exact)
        assert abs(ours[round(b2, 9)] - b1_auto) <= 1e-7 * abs(exact)
