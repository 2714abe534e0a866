"""Cross-check of f4bif's equilibrium engine against AUTO-07p: LP/HB/BP parameters agree to 1e-5 relative."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.auto07p.constants import TIGHT
from support.auto_problems import PROBLEMS
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.continuation.options import ContinuationOptions

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")

RTOL = 1e-5
TYPES = ("LP", "HB", "BP")


def auto_points(pb):
    """AUTO-07p's LP/HB/BP (type, parameter, state, eigenvalues) of every run, duplicates merged."""
    out = []
    with AutoSession(pb.name, pb.source()) as s:
        for extra in pb.runs:
            r = s.run(pb.auto_constants(**TIGHT, **extra))
            for p in r.special_points:
                if p["type"] not in TYPES:
                    continue
                if any(q[0] == p["type"] and abs(q[1] - p["parameter"]) <= 1e-9 * max(1, abs(q[1]))
                       and np.allclose(q[2], p["solution"].u[0], atol=1e-6) for q in out):
                    continue
                ev = r.output.eigenvalues.get((p["branch"], p["pt"]))
                out.append((p["type"], p["parameter"], p["solution"].u[0], ev))
    return out


def f4bif_points(pb):
    from f4bif.continuation.equilibria import continue_equilibrium
    lo, hi = pb.window
    opts = ContinuationOptions(ds=0.01, ds_min=1e-7, ds_max=0.05, max_steps=2000, p_min=lo, p_max=hi,
                               newton_tol=1e-11, locate_tol=1e-10)
    out = []
    for k, (x0, p0) in enumerate(pb.start_points()):
        br = continue_equilibrium(pb.system(), x0, p0, pb.free, opts, branch_id=str(k))
        for sp in br.special_points:
            t = sp.type.value
            if t in TYPES:
                out.append((t, float(next(iter(sp.parameter.values()))), np.asarray(sp.state), sp))
    return out


@needs_auto
@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_special_points_match_auto(name):
    pb = PROBLEMS[name]
    ref = auto_points(pb)
    assert sorted({t for t, *_ in ref}) == sorted(set(pb.expected)), f"AUTO-07p found {ref}"
    ours = f4bif_points(pb)
    report = []
    for typ, pa, ua, ev in ref:
        cands = [o for o in ours if o[0] == typ and np.allclose(o[2], ua, rtol=1e-4, atol=1e-5)]
        assert cands, f"{name}: f4bif has no {typ} near AUTO's {typ} at p = {pa!r}, u = {ua}; f4bif: " \
                      f"{[(o[0], o[1]) for o in ours]}"
        best = min(cands, key=lambda o: abs(o[1] - pa))
        rel = abs(best[1] - pa) / max(abs(pa), 1e-12)
        report.append((typ, pa, best[1], rel))
        assert rel <= RTOL, f"{name}: {typ} f4bif {best[1]!r} vs AUTO-07p {pa!r} (relative {rel:.2e})"
        if typ == "HB" and ev is not None:
            w_auto = np.max(np.abs(ev.imag))
            w = best[3].data["frequency"]
            assert w == pytest.approx(w_auto, rel=2e-5)     # AUTO prints 6 significant digits
    # every special point f4bif reports is located, not only bracketed
    loose = [(t, p, o.status.value) for t, p, _, o in ours if o.status.value != "located"]
    assert not loose, f"{name}: f4bif special points not located: {loose}"
    # nothing f4bif calls a fold or Hopf that AUTO-07p does not see
    for typ, p, u, _ in ours:
        if typ in ("LP", "HB"):
            assert any(abs(p - q[1]) <= RTOL * max(abs(q[1]), 1e-12) for q in ref), \
                f"{name}: f4bif {typ} at p = {p!r} is not among AUTO-07p's {[(q[0], q[1]) for q in ref]}"
    for typ, exact in pb.exact.items():
        for t, p, *_ in ours:
            if t == typ:
                assert p == pytest.approx(exact, rel=RTOL)
