"""Timings of periodic-orbit continuation: standard problems and the F-4 wing-rock family, beside AUTO-07p.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_periodic.py [--ntst 60] [--ncol 4] [--repeat 2]
The wing-rock family goes from the Hopf point of the symmetric branch to the torus (NS) point, in f4bif
and (when installed) in AUTO-07p with the same NTST, NCOL and step settings. AUTO-07p's model compile is
reported apart. Prints a Markdown section.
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

from f4bif.periodic import HopfStart, PeriodicOptions, continue_periodic  # noqa: E402
from support.periodic_problems import hopf_with_stable_modes, torus_problem  # noqa: E402
from f4bif.units import DEG, to_display  # noqa: E402

STEP = dict(ds=0.002, ds_max=0.05)        # the wing-rock step settings of both codes
P_RANGE = (-21.0 * DEG, 9.0 * DEG)


def best(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def standard(repeat: int) -> list[str]:
    rows = []
    s8 = hopf_with_stable_modes(8, 5.5)
    o8 = PeriodicOptions(ntst=100, ncol=4, ds=0.05, ds_max=0.2, max_steps=50, p_max=10.0)
    t, b = best(lambda: continue_periodic(s8, HopfStart(np.zeros(8), np.array([0.0])), "mu", o8), repeat)
    rows.append(f"| 8-state Hopf test bed, 50 steps | 100 | 4 | {b.n_points} | {t:.2f} | {1e3 * t / b.n_points:.1f} | "
                f"max trivial-multiplier error {b.trivial_multiplier_error.max():.1e} |")
    s4 = torus_problem()
    o4 = PeriodicOptions(ntst=40, ncol=4, ds=0.05, ds_max=0.2, max_steps=100, p_max=1.5)
    t, b = best(lambda: continue_periodic(s4, HopfStart(np.zeros(4), np.array([0.0])), "mu", o4), repeat)
    ns = [sp.parameter["mu"] for sp in b.special_points if sp.type.value == "NS"]
    rows.append(f"| torus test problem (NS at mu = 1) | 40 | 4 | {b.n_points} | {t:.2f} | {1e3 * t / b.n_points:.1f} | "
                f"NS at mu = {ns[0]:.9f} |" if ns else "| torus test problem | 40 | 4 | - | - | - | no NS |")
    return rows


def wing_rock_f4bif(ntst: int, ncol: int, repeat: int):
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.continuation.options import ContinuationOptions
    from f4bif.model import Aircraft
    ac = Aircraft.from_config(order=8)
    sysm = ac.as_system(free="delta_stab", controls={"delta_stab": -2.0 * DEG})
    par0 = np.array(sysm.meta["par0"], float)
    x0 = ac.trim(par0, x_guess=ac.default_state(alpha=8 * DEG, u=par0))
    t0 = time.perf_counter()
    eq = continue_equilibrium(sysm, x0, par0, "delta_stab",
                              ContinuationOptions(ds=0.01, ds_max=1.0, max_steps=3000, p_min=P_RANGE[0],
                                                  p_max=P_RANGE[1]), directions=(-1,))
    t_eq = time.perf_counter() - t0
    hb = [sp for sp in eq.special_points if sp.type.value == "HB"][0]
    opts = PeriodicOptions(ntst=ntst, ncol=ncol, max_steps=2000, p_min=P_RANGE[0], p_max=P_RANGE[1],
                           stop_on={"NS"}, **STEP)
    t, fam = best(lambda: continue_periodic(sysm, hb, "delta_stab", opts, par=par0), repeat)
    ns = [float(to_display("delta_stab", sp.parameter["delta_stab"])) for sp in fam.special_points
          if sp.type.value == "NS"]
    return t, fam, ns, t_eq


def wing_rock_auto(ntst: int, ncol: int, repeat: int):
    from f4bif.auto07p.export import export_model
    from f4bif.auto07p.runner import AutoSession, auto_available
    from f4bif.model import Aircraft
    if not auto_available():
        return None
    ac = Aircraft.from_config(order=8)
    exp = export_model(ac, free="delta_stab", controls={"delta_stab": -2.0 * DEG}, p_range=P_RANGE,
                       ds=0.01, ds_max=0.05, max_steps=3000, name="f4bpo")   # small steps: AUTO sees the HB
    with AutoSession("f4bpo", exp.source, language="c") as s:
        s.run(exp.constants["m"], run_name="eq")
        c = dict(exp.constants["m"])
        c.update(IPS=2, ICP=[1, 11, 6, 7], NTST=ntst, NCOL=ncol, ISP=2, ILP=1, NMX=2000, DSMIN=1e-6,
                 EPSS=1e-6, STOP=["TR1"], DS=STEP["ds"], DSMAX=STEP["ds_max"])     # stop at the first torus
        t, r = best(lambda: s.run(c, run_name="po", restart=("eq", "HB")), repeat)
        ns = [float(to_display("delta_stab", p["parameter"])) for p in r.output.of_type("NS")]
        last = float(to_display("delta_stab", r.output.branches[0].parameter[-1]))
        return t, len(r.output.branches[0].pt), ns, s.compile_time, last


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ntst", type=int, default=60)
    ap.add_argument("--ncol", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args(argv)
    print("## Periodic orbits: f4bif timings\n")
    print("| problem | NTST | NCOL | orbits | f4bif s | ms/orbit | note |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | --- |")
    for r in standard(a.repeat):
        print(r)
    t, fam, ns, t_eq = wing_rock_f4bif(a.ntst, a.ncol, a.repeat)
    print(f"| F-4 wing rock, Hopf -> first torus | {a.ntst} | {a.ncol} | {fam.n_points} | {t:.2f} | "
          f"{1e3 * t / fam.n_points:.1f} | NS at {ns} deg; max trivial-multiplier error "
          f"{fam.trivial_multiplier_error.max():.1e}; other points "
          f"{[(sp.type.value, round(float(to_display('delta_stab', sp.parameter['delta_stab'])), 4)) for sp in fam.special_points if sp.type.value != 'NS']}; "
          f"ends: {fam.stop_reason}; equilibria first {t_eq:.2f} s |")
    try:
        au = wing_rock_auto(a.ntst, a.ncol, a.repeat)      # both stop at their first torus point
    except Exception as err:                               # AUTO-07p side failed: report, keep f4bif's figures
        print(f"\nAUTO-07p run failed ({type(err).__name__}: {err}): no side-by-side timing.")
        return 0
    print()
    if au is None:
        print("AUTO-07p not installed: no side-by-side timing (`make bench` installs it).")
        return 0
    ta, npa, nsa, tc, last = au
    print(f"AUTO-07p, same family and settings: {npa} orbits in {ta:.2f} s ({1e3 * ta / npa:.1f} ms/orbit; "
          f"model compile {tc:.2f} s apart); NS at {nsa} deg; last orbit at delta_stab = {last:.4f} deg.")
    if ns and nsa:
        print(f"Torus delta_stab: f4bif {ns[0]:.5f}, AUTO-07p {nsa[0]:.5f} deg (relative gap "
              f"{abs(ns[0] - nsa[0]) / abs(nsa[0]):.1e}; issue target 1e-3).")
    else:
        print("The two runs did not both reach a torus point: compare per orbit only.")
    print(f"Ratio f4bif / AUTO-07p: total {t / ta:.2f}, per orbit {(t / fam.n_points) / (ta / npa):.2f} "
          f"(target <= 3: {'met' if t <= 3 * ta else 'MISSED'}).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
