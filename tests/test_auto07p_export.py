"""`export-auto`: the exported C right-hand side equals f4bif's f, and AUTO-07p on it finds f4bif's special points."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from f4bif.auto07p.csource import auto_source
from f4bif.auto07p.export import export_model, write_export
from f4bif.auto07p.runner import AutoSession, auto_available
from f4bif.continuation.options import ContinuationOptions
from f4bif.model import Aircraft
from f4bif.units import DEG

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")
needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed (installed with gfortran)")


def _random_states(ac, rng, n):
    lo_a, hi_a = ac.aero.alpha_range
    lo_b, hi_b = ac.aero.beta_range
    pick = {"p": (-1.5, 1.5), "q": (-0.8, 0.8), "r": (-1.5, 1.5), "alpha": (lo_a + 1e-3, hi_a - 1e-3),
            "beta": (lo_b + 1e-3, hi_b - 1e-3), "V": (50.0, 260.0), "phi": (-1.5, 1.5), "theta": (-1.4, 1.4),
            "r_washout": (-1.0, 1.0), "delta_r_act": (-0.5, 0.5)}
    X = np.stack([rng.uniform(*pick[s], size=n) for s in ac.state_names], axis=1)
    P = np.stack([rng.uniform(-21 * DEG, 9 * DEG, n), rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n),
                  rng.uniform(2e4, 1.2e5, n), rng.uniform(-22 * DEG, 22 * DEG, n)], axis=1)
    return X, P


@needs_gcc
@pytest.mark.parametrize("order,kind,scale", [(8, "cubic", 1.0), (7, "cubic", 4.0), (5, "pchip", 1.0),
                                              (10, "linear", 1.0)])
def test_c_rhs_equals_f4bif(tmp_path, order, kind, scale):
    ac = Aircraft.from_config(order=order, interpolation=kind)
    sysm = ac.as_system(free="delta_stab", scale=scale)
    src = auto_source(ac, 0, scale, np.zeros(ac.n), sysm.meta["par0"], header="harness")
    (tmp_path / "m.c").write_text(src)
    subprocess.run(["gcc", "-O2", "-DF4BIF_HARNESS", "m.c", "-o", "m", "-lm"], cwd=tmp_path, check=True)
    X, P = _random_states(ac, np.random.default_rng(order), 300)
    text = "\n".join(" ".join(repr(float(v)) for v in np.concatenate([x, p])) for x, p in zip(X, P)) + "\n"
    out = subprocess.run([str(tmp_path / "m")], input=text, capture_output=True, text=True, check=True).stdout
    Fc = np.array([[float(v) for v in ln.split()] for ln in out.strip().splitlines()])
    Fp = np.array([sysm.rhs(x, p) for x, p in zip(X, P)])
    assert Fc.shape == Fp.shape
    # relative to each component's size over the sample (a component may cross zero at a sample)
    err = np.abs(Fc - Fp) / np.maximum(np.abs(Fp), 1e-6 * np.abs(Fp).max(axis=0))
    assert err.max() < 1e-9, f"largest relative difference {err.max():.2e}"


@needs_gcc
def test_c_rhs_with_schedule_equals_scheduled_system(tmp_path):
    from f4bif.auto07p.export import _system
    from f4bif.tailoring.schedule import Schedule
    ac = Aircraft.from_config(order=8)
    a = np.linspace(18.6, 40.0, 12) * DEG
    sch = Schedule("delta_tv", "alpha", a, 0.3 * np.sin((a - a[0]) / (a[-1] - a[0]) * 2.0), kind="cubic",
                   start=20.0 * DEG, blend=2.0 * DEG)
    sysm = _system(ac, "delta_stab", {"delta_tv": 0.05}, 1.0, [sch])
    src = auto_source(ac, 0, 1.0, np.zeros(ac.n), sysm.meta["par0"], header="harness", schedules=[sch])
    (tmp_path / "m.c").write_text(src)
    subprocess.run(["gcc", "-O2", "-DF4BIF_HARNESS", "m.c", "-o", "m", "-lm"], cwd=tmp_path, check=True)
    rng = np.random.default_rng(7)
    X, P = _random_states(ac, rng, 400)
    X[:, 3] = rng.uniform(15 * DEG, 45 * DEG, X.shape[0])     # below, in the blend, on and beyond the schedule
    text = "\n".join(" ".join(repr(float(v)) for v in np.concatenate([x, p])) for x, p in zip(X, P)) + "\n"
    out = subprocess.run([str(tmp_path / "m")], input=text, capture_output=True, text=True, check=True).stdout
    Fc = np.array([[float(v) for v in ln.split()] for ln in out.strip().splitlines()])
    Fp = np.array([sysm.rhs(x, p) for x, p in zip(X, P)])
    err = np.abs(Fc - Fp) / np.maximum(np.abs(Fp), 1e-6 * np.abs(Fp).max(axis=0))
    assert err.max() < 1e-9, f"largest relative difference {err.max():.2e}"
    # the schedule really acts: switching it off changes f where alpha is past its start
    plain = ac.as_system(free="delta_stab", controls={"delta_tv": 0.05})
    on = X[:, 3] > 21 * DEG
    Fo = np.array([plain.rhs(x, p) for x, p in zip(X[on], P[on])])
    assert np.max(np.abs(Fo - Fp[on])) > 1e-3


def _verified(pt_type, x, par, sysm) -> bool:
    """AUTO-07p's label checked against its defining condition with f4bif's exact Jacobian."""
    lam = np.linalg.eigvals(sysm.dfdx(x, par))
    scale = np.max(np.abs(lam))
    if pt_type in ("LP", "BP"):
        return np.min(np.abs(lam)) < 1e-5 * scale
    if pt_type == "HB":
        return np.min(np.abs(lam.real[np.abs(lam.imag) > 1e-8])) < 1e-5 * scale
    return False


@needs_auto
@pytest.mark.parametrize("start_deg,scale,lo_deg,hi_deg", [(-2.0, 1.0, -21.0, 9.0),    # paper fig. 1
                                                           (-8.0, 4.0, -20.0, 7.5)])   # fig. 3: 4 x delta_stab
def test_symmetric_branch_special_points_match(tmp_path, start_deg, scale, lo_deg, hi_deg):
    ac = Aircraft.from_config(order=8)
    p_range = (lo_deg * DEG, hi_deg * DEG)
    exp = export_model(ac, free="delta_stab", controls={"delta_stab": start_deg * DEG}, scale=scale,
                       p_range=p_range, ds=0.01, ds_max=0.1, max_steps=3000, name="f4sym")
    files = write_export(exp, tmp_path)
    assert {p.name for p in files} == {"f4sym.c", "c.f4sym", "c.f4sym.m", "README.txt"}
    sysm = exp.system()
    ref, spurious = [], []
    with AutoSession("f4sym", exp.source, language="c") as s:
        for suffix in ("", "m"):
            r = s.run(exp.constants[suffix])
            for p in r.special_points:
                if p["type"] not in ("LP", "HB", "BP"):
                    continue
                sol = p["solution"]
                x, par = sol.u[0], sol.par[:5]
                assert np.max(np.abs(sysm.rhs(x, par))) < 1e-6
                (ref if _verified(p["type"], x, par, sysm) else spurious).append((p["type"], p["parameter"], x))
    assert any(t == "HB" for t, *_ in ref), f"AUTO-07p found no Hopf point on the symmetric branch: {ref}"
    from f4bif.continuation.equilibria import continue_equilibrium
    br = continue_equilibrium(sysm, exp.x0, exp.par0, "delta_stab",
                              ContinuationOptions(ds=0.01, ds_max=0.1, max_steps=3000, p_min=p_range[0],
                                                  p_max=p_range[1]))
    ours = [(sp.type.value, sp.parameter["delta_stab"], sp) for sp in br.special_points
            if sp.type.value in ("LP", "HB", "BP")]
    for typ, pa, xa in ref:
        cands = [o for o in ours if o[0] == typ and abs(o[1] - pa) <= 1e-4 * abs(pa)]
        assert cands, f"f4bif has no {typ} at delta_stab = {pa / DEG:.6f} deg (AUTO-07p); f4bif: " \
                      f"{[(t, p / DEG) for t, p, _ in ours]}"
        sp = cands[0][2]
        assert sp.status.value == "located"
        assert np.allclose(sp.state, xa, rtol=1e-4, atol=1e-6)
    for typ, p, _ in ours:
        assert any(abs(p - q) <= 1e-4 * abs(q) for _, q, _ in ref + spurious), \
            f"f4bif {typ} at delta_stab = {p / DEG:.6f} deg is not among AUTO-07p's points"
    # an AUTO-07p label failing its own condition must not be one f4bif reports
    for typ, pa, _ in spurious:
        assert not any(t == typ and abs(p - pa) <= 1e-4 * abs(pa) for t, p, _ in ours)


@needs_auto
def test_switched_branches_match():
    """AUTO-07p's automatic branch switching (MXBF) against f4bif's `switch_branch` at every BP of the
    4 x delta_stab symmetric branch (paper fig. 3): the same BPs, and the special points of the branches
    switched to agree to 1e-4 (with the tables of this writing there is no BP in the range; earlier ones
    had the high-alpha pitchfork and its asymmetric folds, which agreed to 1e-9)."""
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.continuation.switching import switch_branch
    ac = Aircraft.from_config(order=8)
    p_range = (-20 * DEG, 7.5 * DEG)
    exp = export_model(ac, free="delta_stab", controls={"delta_stab": -8 * DEG}, scale=4.0, p_range=p_range,
                       ds=0.01, ds_max=0.1, max_steps=1500, name="f4bp")
    sysm = exp.system()
    ref, spurious, auto_bps = [], [], set()
    with AutoSession("f4bp", exp.source, language="c") as s:
        for suffix in ("", "m"):
            r = s.run(dict(exp.constants[suffix], MXBF=4))
            for p in r.special_points:
                if p["type"] not in ("LP", "HB", "BP"):
                    continue
                x, par = p["solution"].u[0], p["solution"].par[:5]
                if p["branch"] == 1:
                    if p["type"] == "BP" and _verified("BP", x, par, sysm):
                        auto_bps.add(round(p["parameter"], 8))
                    continue
                (ref if _verified(p["type"], x, par, sysm) else spurious).append((p["type"], p["parameter"], x))
    opts = ContinuationOptions(ds=0.01, ds_max=0.1, max_steps=1500, p_min=p_range[0], p_max=p_range[1])
    main_br = continue_equilibrium(sysm, exp.x0, exp.par0, "delta_stab", opts)
    bps = [sp for sp in main_br.special_points if sp.type.value == "BP"]
    assert len(bps) == len(auto_bps), (f"branch points on the symmetric branch: f4bif "
                                       f"{[sp.parameter['delta_stab'] / DEG for sp in bps]}, AUTO-07p "
                                       f"{[v / DEG for v in sorted(auto_bps)]}")
    ours = []
    for sp in bps:
        b2 = switch_branch(sysm, main_br, sp, opts)
        ours += [(q.type.value, q.parameter["delta_stab"], q.state) for q in b2.special_points
                 if q.type.value in ("LP", "HB", "BP")]
    # (today: the asymmetric branches from the high-alpha pitchfork fold near -18.43 deg)
    near = lambda a, b: abs(a - b) <= 1e-4 * abs(b)   # noqa: E731
    for typ, pa, xa in ref:
        hit = [o for o in ours if o[0] == typ and near(o[1], pa) and np.allclose(o[2], xa, rtol=1e-4, atol=1e-6)]
        assert hit, f"f4bif's switched branches have no {typ} at {pa / DEG:.6f} deg (AUTO-07p, beta = " \
                    f"{xa[4] / DEG:.4f} deg); f4bif: {[(t, p / DEG) for t, p, _ in ours]}"
    bp_pars = [sp.parameter["delta_stab"] for sp in bps]
    for typ, p, _ in ours:     # a fold exactly at the pitchfork is the asymmetric branch turning there
        assert any(near(p, q) for _, q, _ in ref + spurious) or any(near(p, q) for q in bp_pars), \
            f"f4bif {typ} at {p / DEG:.6f} deg on a switched branch is not among AUTO-07p's points"


@needs_auto
def test_readme_run_line_works_as_written(tmp_path):
    """The run line of the exported README.txt runs in a shell that has no AUTO_DIR set."""
    import os
    import re
    ac = Aircraft.from_config(order=8)
    exp = export_model(ac, controls={"delta_stab": -2 * DEG}, name="f4readme", max_steps=20)
    write_export(exp, tmp_path)
    text = (tmp_path / "README.txt").read_text()
    lines = re.search(r"Run with[^\n]*\n(  export AUTO_DIR=[^\n]*)\n(  \S+ f4readme)", text)
    assert lines, text
    env = {k: v for k, v in os.environ.items() if k != "AUTO_DIR"}
    env["OMP_NUM_THREADS"] = "1"
    script = lines.group(1).split("#")[0] + "\n" + lines.group(2).split("#")[0]
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "fort.7").stat().st_size > 0
