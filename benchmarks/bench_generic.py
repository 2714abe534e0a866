"""Generic (user) systems against AUTO-07p side by side: 'ab' and Lorenz, equilibria, cycles, fold and Hopf curves.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_generic.py [--repeat 5]
Each problem runs `repeat` times in side-by-side pairs (an AUTO-07p run, then the f4bif run) on the same
ranges and step limits; the ratio of each pair is f4bif's CPU time per point (per orbit) over AUTO-07p's
(its executable's CPU time; its compile excluded). f4bif runs three systems: the Python `ODESystem` of
tests/support/auto_problems.py (complex-step Jacobians in numpy), `compiled_system` (a numba-compiled
f(x, par, out)) and `system_from_expressions` (SymPy expressions, exact Jacobians); the goals are judged on
the compiled one, the fold and Hopf curves' on both compiled ones (both with exact second derivatives:
SymPy's, and for `compiled_system` those of the SymPy trace of f). The fold and Hopf curves also run
`compiled_system` with the hand-written Jacobian of 'ab' (`jac=`, second derivatives by its complex step)
and with `trace=False` (central differences of the exact Jacobian). `--only codim2` runs the fold and
Hopf curves alone. Prints a Markdown section with `| goal: ... |` rows.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))   # tests/support: the standard problems

from f4bif.auto07p.constants import TIGHT  # noqa: E402
from f4bif.auto07p.runner import AutoSession, auto_available  # noqa: E402
from f4bif.continuation.codim2.curves import curve_from_point  # noqa: E402
from f4bif.continuation.compiled_system import compiled_system, system_from_expressions  # noqa: E402
from f4bif.continuation.equilibria import continue_equilibrium  # noqa: E402
from f4bif.continuation.options import ContinuationOptions  # noqa: E402
from f4bif.periodic.continue_ import continue_periodic  # noqa: E402
from f4bif.periodic.options import PeriodicOptions  # noqa: E402
from support.auto_problems import AB, LORENZ, fortran_source  # noqa: E402
from support.compiled_problems import EXPRESSIONS, FUNCTIONS, JACOBIANS  # noqa: E402

GOAL = 2.0


def systems(pb, f, exprs) -> dict:
    return {"python": pb.system(),
            "compiled": compiled_system(f, pb.n, len(pb.par0), state_names=pb.state_names, par_names=pb.par_names),
            "sympy": system_from_expressions(exprs, pb.state_names, pb.par_names)}


def _cpu(fn):
    c0 = time.process_time()
    out = fn()
    return time.process_time() - c0, out


def _pairs(run_auto, runs_f4, repeat: int) -> dict:
    """`repeat` pairs: AUTO-07p (cpu, points), then each f4bif system (cpu, points); ratios per point."""
    for fn in runs_f4.values():
        fn()                                       # compile and load once
    out = {"auto": [], **{k: [] for k in runs_f4}, "ratio": {k: [] for k in runs_f4}}
    for _ in range(repeat):
        ca, na = run_auto()
        out["auto"].append((ca, na))
        for k, fn in runs_f4.items():
            c, n = _cpu(fn)
            out[k].append((c, n))
            out["ratio"][k].append((c / n) / (ca / na))
    return out


def _auto_run(session, constants, **kw):
    def run():
        r = session.run(constants, **kw)
        return r.cpu_time, int(sum(len(b.pt) for b in r.output.branches))
    return run


def bench_ab_equilibria(sess, syst, repeat):
    lo, hi = AB.window
    c = AB.constants
    opts = ContinuationOptions(ds=c["DS"], ds_min=c["DSMIN"], ds_max=c["DSMAX"], max_steps=c["NMX"], p_min=lo,
                               p_max=hi, newton_tol=1e-10)
    x0, p0 = AB.start_points()[0]
    runs = {k: (lambda s=s: continue_equilibrium(s, x0, p0, AB.free, opts, directions=(+1,)).n_points)
            for k, s in syst.items()}
    return _pairs(_auto_run(sess, AB.auto_constants(**TIGHT), run_name="eq"), runs, repeat)


def codim2_systems(syst: dict) -> dict:
    """The 'ab' systems of the fold and Hopf curves: `syst`, `compiled_system` with the hand-written jac and
    with `trace=False`."""
    f, kw = FUNCTIONS["ab"][0], dict(state_names=AB.state_names, par_names=AB.par_names)
    return {**syst, "compiled + jac": compiled_system(f, AB.n, len(AB.par0), jac=JACOBIANS["ab"], **kw),
            "compiled, central differences": compiled_system(f, AB.n, len(AB.par0), trace=False, **kw)}


def bench_ab_codim2(sess, syst, repeat):
    """Fold and Hopf curves in (D, beta) from the first LP and the HB, both directions (AUTO-07p's
    codim-2 constants of tests/test_auto07p_codim2.py)."""
    codim2 = dict(ISW=2, ICP=[1, 3], NMX=400, DSMAX=0.05, EPSL=1e-8, EPSU=1e-8, EPSS=1e-6, ITMX=30, NWTN=5,
                  ITNW=10, UZSTOP={1: [0.0, 0.2], 3: [0.0, 5.0]})
    r = sess.run(AB.auto_constants(**TIGHT), run_name="eq")
    starts = [r.output.of_type("LP")[0]["label"], r.output.of_type("HB")[0]["label"]]

    def run_auto():
        cpu, n = 0.0, 0
        for lab in starts:
            for ds in (0.01, -0.01):
                r2 = sess.run(AB.auto_constants(**codim2, DS=ds), restart=("eq", lab))
                cpu += r2.cpu_time
                n += int(sum(len(b.pt) for b in r2.output.branches))
        return cpu, n
    opts = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=2000, p_min=-0.01, p_max=0.15, newton_tol=1e-11,
                               locate_tol=1e-10)
    o2 = ContinuationOptions(ds=0.01, ds_max=0.05, max_steps=400, p_min=0.0, p_max=0.2, newton_tol=1e-8,
                             locate_tol=1e-8)
    brs = {k: continue_equilibrium(s, AB.x0, AB.par0, 0, opts) for k, s in syst.items()}

    def curves(k):
        s, br = syst[k], brs[k]
        n = 0
        for typ in ("LP", "HB"):
            sp = [q for q in br.special_points if q.type.value == typ][0]
            n += curve_from_point(s, AB.par0, br, sp, "beta", o2, p2_range=(0.0, 5.0)).n_points
        return n
    return _pairs(run_auto, {k: (lambda k=k: curves(k)) for k in syst}, repeat)


def lorenz_source() -> str:
    """Lorenz with AUTO's start point on C+ at rho = 10 (the branch through the Hopf point)."""
    x, p = LORENZ.seeds[0]
    return fortran_source(LORENZ.body, x, p)


def bench_lorenz(sess, syst, repeat, ntst: int, orbits: int):
    """Equilibria on C+ from rho = 10 to 30 (the Hopf point at 24.74), then `orbits` cycles from the Hopf
    point (NTST ntst, NCOL 4, the same steps)."""
    x0, p0 = LORENZ.seeds[0]
    eqc = LORENZ.auto_constants(**TIGHT, UZSTOP={2: [10.0 - 1e-9, 30.0]}, DS=0.05, DSMAX=0.5, NMX=400)
    lo, hi = 10.0 - 1e-9, 30.0
    opts = ContinuationOptions(ds=0.05, ds_min=1e-5, ds_max=0.5, max_steps=400, p_min=lo, p_max=hi,
                               newton_tol=1e-10)
    eq = _pairs(_auto_run(sess, eqc, run_name="eq"),
                {k: (lambda s=s: continue_equilibrium(s, x0, p0, LORENZ.free, opts, directions=(+1,)).n_points)
                 for k, s in syst.items()}, repeat)
    poc = dict(LORENZ.auto_constants(**TIGHT), IPS=2, ICP=[2, 11], NTST=ntst, NCOL=4, ISP=2, ILP=0, NMX=orbits,
               NPR=100000, DS=0.05, DSMIN=1e-6, DSMAX=0.5, UZSTOP={2: [5.0, 30.0]})
    hbs = {k: [sp for sp in continue_equilibrium(s, x0, p0, LORENZ.free, opts, directions=(+1,)).special_points
               if sp.type.value == "HB"][0] for k, s in syst.items()}
    popts = PeriodicOptions(ntst=ntst, ncol=4, ds=0.05, ds_min=1e-6, ds_max=0.5, max_steps=orbits - 1, p_min=5.0,
                            p_max=30.0, newton_tol=1e-10, adapt_mesh=0, check_jacobian=False)
    po = _pairs(_auto_run(sess, poc, run_name="po", restart=("eq", "HB")),
                {k: (lambda k=k: continue_periodic(syst[k], hbs[k], LORENZ.free, popts, par=p0).n_points)
                 for k in syst}, repeat)
    return eq, po


def _minmed(v) -> str:
    v = sorted(v)
    return f"{v[0]:.2f} / {v[len(v) // 2]:.2f}"


def goal_line(what: str, ratios, goal: float) -> str:
    v = sorted(ratios)
    met = v[len(v) // 2] <= goal
    return f"| goal: {what} | {_minmed(v)} (min / median, {len(v)} pairs) | <= {goal:g} | {'met' if met else 'MISSED'} |"


def rows(name: str, d: dict, unit: str) -> list[str]:
    ca = min(c for c, _ in d["auto"])
    na = d["auto"][0][1]
    out = [f"| {name} | AUTO-07p | {na} | {1e3 * ca:.2f} | {1e6 * ca / na:.1f} | 1 |"]
    for k in d["ratio"]:
        c = min(c for c, _ in d[k])
        n = d[k][0][1]
        out.append(f"| | f4bif, {k} | {n} | {1e3 * c:.2f} | {1e6 * c / n:.1f} | {_minmed(d['ratio'][k])} |")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="side-by-side pairs of runs")
    ap.add_argument("--ntst", type=int, default=20)
    ap.add_argument("--orbits", type=int, default=40)
    ap.add_argument("--only", choices=("all", "codim2"), default="all",
                    help="codim2: the fold and Hopf curves of 'ab' alone")
    a = ap.parse_args(argv)
    if not auto_available():
        print("AUTO-07p not available: nothing to compare")
        return 0
    load0 = os.getloadavg()
    ab_sys = systems(AB, FUNCTIONS["ab"][0], EXPRESSIONS["ab"][0])
    with AutoSession("ab", AB.source()) as s:
        ab_eq = bench_ab_equilibria(s, ab_sys, a.repeat) if a.only == "all" else None
        ab_c2 = bench_ab_codim2(s, codim2_systems(ab_sys), a.repeat)
    if a.only == "all":
        lor_sys = systems(LORENZ, FUNCTIONS["lorenz"][0], EXPRESSIONS["lorenz"][0])
        with AutoSession("lrz", lorenz_source()) as s:
            lor_eq, lor_po = bench_lorenz(s, lor_sys, a.repeat, a.ntst, a.orbits)
    load1 = os.getloadavg()
    table, goals = [], []
    if a.only == "all":
        table += rows("'ab', equilibria, D from 0 (LP, LP, HB)", ab_eq, "point")
        goals.append(goal_line("generic systems, equilibria per point vs AUTO-07p ('ab', compiled f)",
                               ab_eq["ratio"]["compiled"], GOAL))
    table += rows("'ab', fold + Hopf curves in (D, beta), both directions", ab_c2, "point")
    if a.only == "all":
        table += rows("Lorenz, equilibria on C+, rho 10 -> 30 (HB 24.74)", lor_eq, "point")
        table += rows(f"Lorenz, cycles from the Hopf point (NTST {a.ntst}, NCOL 4)", lor_po, "orbit")
        goals += [goal_line("generic systems, equilibria per point vs AUTO-07p (Lorenz, compiled f)",
                            lor_eq["ratio"]["compiled"], GOAL),
                  goal_line(f"generic systems, cycles per orbit vs AUTO-07p (Lorenz, NTST {a.ntst}, compiled f)",
                            lor_po["ratio"]["compiled"], GOAL)]
    goals += [goal_line("generic systems, fold + Hopf curves per point vs AUTO-07p ('ab', SymPy)",
                        ab_c2["ratio"]["sympy"], GOAL),
              goal_line("generic systems, fold + Hopf curves per point vs AUTO-07p ('ab', compiled f)",
                        ab_c2["ratio"]["compiled"], GOAL),
              goal_line("generic systems, fold + Hopf curves per point vs AUTO-07p ('ab', compiled f + jac)",
                        ab_c2["ratio"]["compiled + jac"], GOAL)]
    lines = [
        "## Generic systems vs AUTO-07p (`benchmarks/bench_generic.py`)",
        "",
        f"CPU times, best of {a.repeat} side-by-side pairs (AUTO-07p's executable, its compile excluded; f4bif "
        f"in this process, OMP_NUM_THREADS=1); ratio = f4bif / AUTO-07p per point (per orbit), min / median of "
        f"the pairs. Load average before {', '.join(f'{v:.2f}' for v in load0)}, after "
        f"{', '.join(f'{v:.2f}' for v in load1)} (2 shared cores).",
        "",
        "| problem | code | points | CPU ms | us per point | ratio per point |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
        *table,
        "",
        *goals,
    ]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
