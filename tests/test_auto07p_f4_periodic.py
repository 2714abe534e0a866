"""Wing rock of the exported F-4 model in AUTO-07p and in f4bif: cycles to 1e-4, LPC and torus (NS) to 1e-3."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from f4bif.auto07p.compare import (f4bif_orbit_at, match_multipliers,
                                   multipliers_by_integration, relative_gap, solution_extrema)
from f4bif.auto07p.export import export_model
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.continuation.options import ContinuationOptions
from f4bif.model import Aircraft
from f4bif.units import DEG

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")

NTST, NCOL = 150, 4
P_RANGE = (-21.0 * DEG, 9.0 * DEG)


def _auto(exp):
    """Cycles from the Hopf point to AUTO-07p's first torus point (or the end of P_RANGE; NMX = 3000 leaves
    room for the whole range at DSMAX = 0.05), a stored orbit every 15 steps; then the
    torus point again from the last stored orbit before it with steps of at most 0.004 (with DSMAX = 0.05
    AUTO-07p 0.9.2 may label TR a point its location did not converge on: a critical pair of modulus 1.02)."""
    with AutoSession("f4wr", exp.source, language="c") as s:
        s.run(exp.constants["m"], run_name="eq")
        c = dict(exp.constants["m"])
        c.update(IPS=2, ICP=[1, 11, 6, 7], NTST=NTST, NCOL=NCOL, ISP=2, ILP=1, NMX=3000, NPR=15, DS=0.002,
                 DSMIN=1e-6, DSMAX=0.05, EPSS=1e-6, ITMX=40, STOP=["TR1"], UZSTOP={1: list(P_RANGE)})
        r = s.run(c, run_name="po", restart=("eq", "HB"))
        tr = r.output.of_type("NS")
        if not tr:    # a torus pair that is complex outside the circle only briefly (it turns real >1 soon
            # after) can fall between steps of DSMAX = 0.05: the same run with steps of at most 0.005
            c.update(DSMAX=0.005, NMX=6000)
            r = s.run(c, run_name="po", restart=("eq", "HB"))
            tr = r.output.of_type("NS")
            c.update(DSMAX=0.05, NMX=3000)
        before = [x for x in r.output.solutions if x.code == 4 and tr and x.pt < tr[0]["pt"]]
        if not before:
            return r, None
        c.update(DS=0.002, DSMAX=0.004, NMX=400, NPR=10000)
        return r, s.run(c, run_name="ns", restart=("po", before[-1].label))


def critical_modulus(mu: np.ndarray) -> float:
    """Modulus of the complex multiplier pair nearest the unit circle."""
    cplx = mu[np.abs(mu.imag) > 1e-6]
    return float(cplx[np.argmin(np.abs(np.abs(cplx) - 1.0))].__abs__()) if cplx.size else np.nan


@pytest.fixture(scope="module")
def both():
    """AUTO-07p's and f4bif's wing-rock families of the exported model (computed once for the module)."""
    if not auto_available():
        pytest.skip("AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.periodic.continue_ import continue_periodic
    from f4bif.periodic.options import PeriodicOptions

    ac = Aircraft.from_config(order=8)
    exp = export_model(ac, free="delta_stab", controls={"delta_stab": -2 * DEG}, p_range=P_RANGE,
                       ds=0.01, ds_max=0.1, max_steps=3000, name="f4wr")
    r, rns = _auto(exp)
    sysm = exp.system()
    eq = continue_equilibrium(sysm, exp.x0, exp.par0, "delta_stab",
                              ContinuationOptions(ds=0.01, ds_max=0.1, max_steps=3000, p_min=P_RANGE[0],
                                                  p_max=P_RANGE[1]), directions=(-1,))
    hb = [sp for sp in eq.special_points if sp.type.value == "HB"]
    assert hb, "f4bif found no Hopf point on the symmetric branch"
    ns = rns.output.of_type("NS") if rns is not None else []
    p_hb = hb[0].parameter["delta_stab"]
    if ns:      # f4bif follows the family a little past AUTO-07p's torus point
        p_ns = ns[0]["parameter"]
        margin = 0.05 * abs(p_ns - p_hb)
        lo, hi = (p_ns - margin, P_RANGE[1]) if p_ns < p_hb else (P_RANGE[0], p_ns + margin)
    else:       # no torus point: as far as AUTO-07p went
        p_end = float(r.output.branches[-1].parameter[-1])
        lo, hi = (p_end, P_RANGE[1]) if p_end < p_hb else (P_RANGE[0], p_end)
    # the parameter range both codes covered: special points are compared on it only (f4bif's last step
    # may cross its range end and locate a point just beyond where AUTO-07p stopped)
    runs = [r] + ([rns] if rns is not None else [])
    par_auto = np.concatenate([np.asarray(b.parameter, float) for x in runs for b in x.output.branches])
    common = (max(lo, float(np.min(par_auto))), min(hi, float(np.max(par_auto))))
    opts = PeriodicOptions(ntst=NTST, ncol=NCOL, ds=0.002, ds_max=0.05, max_steps=1000, p_min=lo, p_max=hi)
    fam = continue_periodic(sysm, hb[0], "delta_stab", opts, par=exp.par0)
    stored = [x for x in r.output.solutions if x.code == 4 and x.is_periodic]
    pairs = []
    for sol in stored[::3] + stored[-1:]:
        one = f4bif_orbit_at(sysm, fam, opts, exp.par0, 0, float(sol.par[0]))
        pairs.append((sol, r.output.multipliers[(sol.branch, sol.pt)], one))
    return SimpleNamespace(r=r, rns=rns, fam=fam, pairs=pairs, system=sysm, common=common,
                           mu_of=lambda sol: r.output.multipliers[(sol.branch, sol.pt)])


@needs_auto
def test_wing_rock_special_points_match_auto(both):
    r, rns, fam = both.r, both.rns, both.fam
    auto_sp = {t: [p["parameter"] for p in r.output.of_type(t)] for t in ("LPC", "NS", "PD")}
    assert len(auto_sp["NS"]) <= 1, f"AUTO-07p special points of the wing-rock family: {auto_sp}"
    if auto_sp["NS"]:     # the run stops at the first torus point; its location is refined
        ns = rns.output.of_type("NS")
        assert len(ns) == 1, "AUTO-07p did not find the torus point again with small steps"
        mod = critical_modulus(rns.output.multipliers[(ns[0]["branch"], ns[0]["pt"])])
        assert abs(mod - 1.0) < 1e-3, f"AUTO-07p's torus point has a critical pair of modulus {mod}"
        auto_sp["NS"] = [ns[0]["parameter"]]
    lo, hi = both.common
    tol = 1e-3 * max(abs(lo), abs(hi))
    ours = {t: [sp.parameter["delta_stab"] for sp in fam.special_points if sp.type.value == t
                and lo - tol <= sp.parameter["delta_stab"] <= hi + tol] for t in ("LPC", "NS", "PD")}
    for t in ("LPC", "NS", "PD"):
        assert len(ours[t]) == len(auto_sp[t]), (t, ours[t], auto_sp[t])
        for a, b in zip(sorted(ours[t]), sorted(auto_sp[t])):
            assert abs(a - b) <= 1e-3 * abs(b), f"{t}: f4bif {a / DEG:.6f} deg, AUTO-07p {b / DEG:.6f} deg"
    assert all(sp.status.value == "located" for sp in fam.special_points)


@needs_auto
def test_wing_rock_orbits_match_auto(both):
    """AUTO-07p's stored orbits against f4bif's orbit at the same parameter value: period, amplitude."""
    assert len(both.pairs) >= 3, f"AUTO-07p stored {len(both.pairs)} regular orbits"
    for sol, _, one in both.pairs:
        assert relative_gap(one.period[0], sol.period) <= 1e-4
        amax, amin = solution_extrema(sol)
        amp_auto = amax - amin
        # states that hardly move over the orbit are compared against the largest amplitude
        gap = relative_gap(one.state_max[0] - one.state_min[0], amp_auto, floor=1e-3 * np.max(amp_auto))
        assert gap <= 1e-4, (sol.par[0] / DEG, gap)


@needs_auto
def test_wing_rock_multipliers_match_auto(both):
    """Floquet multipliers to 1e-4 (AUTO-07p prints them to 6 digits; its trivial one reads 1.00000)."""
    bad = []
    for sol, mu_auto, one in both.pairs:
        # f4bif's orbit corrected at exactly AUTO-07p's parameter value (interpolating the family's multipliers
        # between its orbits is not accurate to 1e-4 where two real multipliers meet and turn complex, as the
        # lateral pair of the 2.0 tables does near -9.5 deg)
        mu = match_multipliers(mu_auto, one.multipliers[0])
        gap = relative_gap(mu, mu_auto, floor=1.0)
        if gap > 1e-4:
            bad.append((gap, sol, mu))
    if bad:
        # say which code is off: both against the variational equations integrated at AUTO-07p's orbit
        gap, sol, mu = max(bad, key=lambda b: b[0])
        ref = multipliers_by_integration(both.system, sol.u[0], sol.par[:5], sol.period)
        e_f4 = relative_gap(match_multipliers(ref, mu), ref, floor=1.0)
        e_auto = relative_gap(match_multipliers(ref, both.mu_of(sol)), ref, floor=1.0)
        where = [round(float(b[1].par[0]) / DEG, 4) for b in bad]
        raise AssertionError(f"multipliers differ by more than 1e-4 at delta_stab = {where} deg; worst "
                             f"{gap:.1e} at {sol.par[0] / DEG:.4f} deg, where against the variational "
                             f"equations f4bif is off by {e_f4:.1e} and AUTO-07p by {e_auto:.1e}")
