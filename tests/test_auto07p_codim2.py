"""Two-parameter cross-check against AUTO-07p on the 'ab' reaction: fold and Hopf curves in (D, beta), CP/BT/GH."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.auto07p.constants import TIGHT
from support.auto_problems import AB
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.continuation.options import ContinuationOptions

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")

# AUTO-07p's codim-2 runs use finite-difference derivatives of the extended systems: its Newton does not
# reach the TIGHT tolerances there, so these runs use 1e-8 (EPSS 1e-6).
CODIM2 = dict(ISW=2, ICP=[1, 3], NMX=400, DSMAX=0.05, EPSL=1e-8, EPSU=1e-8, EPSS=1e-6, ITMX=30, NWTN=5,
              ITNW=10, UZSTOP={1: [0.0, 0.2], 3: [0.0, 5.0]})


def auto_codim2():
    """{'LP curve' | 'HB curve': [(type, D, beta)]}, both directions from the first LP and the HB."""
    out = {"LP curve": [], "HB curve": []}
    with AutoSession("ab", AB.source()) as s:
        r = s.run(AB.auto_constants(**TIGHT), run_name="eq")
        for kind, start in (("LP curve", r.output.of_type("LP")[0]), ("HB curve", r.output.of_type("HB")[0])):
            for ds in (0.01, -0.01):
                r2 = s.run(AB.auto_constants(**CODIM2, DS=ds), restart=("eq", start["label"]))
                for p in r2.special_points:
                    if p["type"] in ("BT", "CP", "ZH", "GH"):
                        out[kind].append((p["type"], p["parameter"], float(p["solution"].par[2])))
    return out


@needs_auto
def test_codim2_points_match_auto():
    from f4bif.continuation.codim2.curves import curve_from_point
    from f4bif.continuation.equilibria import continue_equilibrium
    ref = auto_codim2()
    assert sorted({t for t, *_ in ref["LP curve"]}) == ["BT", "CP"], ref
    assert "GH" in {t for t, *_ in ref["HB curve"]}, ref
    sysm = AB.system()
    opts = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=2000, p_min=-0.01, p_max=0.15, newton_tol=1e-11,
                               locate_tol=1e-10)
    br = continue_equilibrium(sysm, AB.x0, AB.par0, 0, opts)
    o2 = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=2000, p_min=0.0, p_max=0.2, newton_tol=1e-11,
                             locate_tol=1e-10)
    ours = {"LP curve": [], "HB curve": []}
    for kind, typ in (("LP curve", "LP"), ("HB curve", "HB")):
        sp = [q for q in br.special_points if q.type.value == typ][0]
        c = curve_from_point(sysm, AB.par0, br, sp, "beta", o2, p2_range=(0.0, 5.0))
        ours[kind] = [(q.type.value, q.parameter["D"], q.parameter["beta"], q.status.value) for q in c.special_points]
    for kind in ("LP curve", "HB curve"):
        for typ, d, b in ref[kind]:
            hits = [o for o in ours[kind] if o[0] == typ and np.hypot(o[1] - d, o[2] - b) < 1e-3 * np.hypot(d, b)]
            assert hits, f"{kind}: f4bif has no {typ} near AUTO-07p's (D, beta) = ({d:.9g}, {b:.9g}): {ours[kind]}"
            o = min(hits, key=lambda o: np.hypot(o[1] - d, o[2] - b))
            gap = max(abs(o[1] - d) / abs(d), abs(o[2] - b) / abs(b))
            # the Hopf curve ends at the BT (omega -> 0, where the Hopf system is singular): f4bif solves the
            # fold curve's BT system from the bracket, so both curves give the same BT
            assert o[3] == "located", (kind, typ, o)
            # GH: AUTO-07p locates it from a finite-difference Lyapunov coefficient (about 1e-5 here)
            tol = 1e-4 if typ == "GH" else 1e-5
            assert gap <= tol, f"{kind} {typ}: f4bif ({o[1]:.10g}, {o[2]:.10g}), AUTO-07p ({d:.10g}, {b:.10g})"
    bts = [min((o for o in ours[kind] if o[0] == "BT"), key=lambda o: o[1]) for kind in ("LP curve", "HB curve")]
    assert abs(bts[0][1] - bts[1][1]) <= 1e-10 and abs(bts[0][2] - bts[1][2]) <= 1e-10 * bts[0][2], bts
    # the cusp of 'ab' is known exactly: D = exp(-2), beta = 5/2
    cp = [o for o in ours["LP curve"] if o[0] == "CP"]
    assert cp and cp[0][1] == pytest.approx(np.exp(-2.0), rel=1e-8) and cp[0][2] == pytest.approx(2.5, rel=1e-8)
