"""f4bif against AUTO-07p side by side on the exported F-4 model: the symmetric branch and the wing-rock family.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_vs_auto.py [--ntst 60] [--repeat 5] [--sweep 20,150,300]
AUTO-07p's model compile is timed apart and excluded from its figures. Each code runs `repeat` times in
side-by-side pairs (an AUTO-07p run, then the f4bif run); the ratios are those of each pair, given as min /
median. Prints a Markdown section.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from f4bif.auto07p.export import export_model  # noqa: E402
from f4bif.auto07p.runner import AutoSession, auto_available  # noqa: E402
from f4bif.continuation.options import ContinuationOptions  # noqa: E402
from f4bif.model import Aircraft  # noqa: E402
from f4bif.units import DEG, to_display  # noqa: E402

P_RANGE = (-21.0 * DEG, 9.0 * DEG)
EQ = dict(ds=0.01, ds_max=0.1, max_steps=3000)


def _best_f4bif(fn, repeat: int):
    """(best wall s, best CPU s, result) of `repeat` calls in this process."""
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return min(walls), min(cpus), out


def _best_auto(fn, repeat: int):
    """(best wall s, best CPU s, runs) of `repeat` calls returning AUTO runs; times of the executable only."""
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        out = fn()
        walls.append(sum(r.wall_time for r in out))
        cpus.append(sum(r.cpu_time for r in out))
    return min(walls), min(cpus), out


def equilibria(exp, session, repeat: int) -> dict:
    """Both directions of the symmetric branch (free delta_stab, delta_a = delta_r = 0) in both codes:
    `repeat` side-by-side pairs (one AUTO-07p run, then one f4bif run), the ratio of CPU time per point of
    each pair in "pairs"; the best times of either code."""
    from f4bif.continuation.equilibria import continue_equilibrium

    def run_auto():
        return [session.run(exp.constants[s], run_name=f"eq{s}") for s in ("", "m")]

    sysm = exp.system()
    opts = ContinuationOptions(ds=EQ["ds"], ds_max=EQ["ds_max"], max_steps=EQ["max_steps"], p_min=P_RANGE[0],
                               p_max=P_RANGE[1])
    continue_equilibrium(sysm, exp.x0, exp.par0, "delta_stab", opts)       # compiled code loaded once
    pairs, autos, mine = [], [], []
    for _ in range(repeat):
        a = _best_auto(run_auto, 1)
        f = _best_f4bif(lambda: continue_equilibrium(sysm, exp.x0, exp.par0, "delta_stab", opts), 1)
        runs, br = a[2], f[2]
        n_auto = sum(len(r.output.branches[0].pt) for r in runs)
        pairs.append((f[1] / br.n_points) / (a[1] / n_auto))
        autos.append(a)
        mine.append(f)
    t_auto, c_auto = min(a[0] for a in autos), min(a[1] for a in autos)
    t_f4, c_f4 = min(f[0] for f in mine), min(f[1] for f in mine)
    sp_auto = sorted((p["type"], round(float(to_display("delta_stab", p["parameter"])), 6))
                     for r in runs for p in r.special_points if p["type"] in ("LP", "HB", "BP"))
    sp_f4 = sorted((sp.type.value, round(float(to_display("delta_stab", sp.parameter["delta_stab"])), 6))
                   for sp in br.special_points)
    return {"auto_s": t_auto, "auto_cpu_s": c_auto, "auto_points": n_auto,
            "f4bif_s": t_f4, "f4bif_cpu_s": c_f4, "f4bif_points": br.n_points,
            "auto_special": sp_auto, "f4bif_special": sp_f4, "pairs": pairs}


def _critical_modulus(mu) -> float:
    mu = np.asarray(mu)
    c = mu[np.abs(mu.imag) > 1e-6]
    return float(np.abs(c[np.argmin(np.abs(np.abs(c) - 1.0))])) if c.size else float("nan")


def wing_rock(exp, session, ntst: int, ncol: int, repeat: int) -> dict:
    """Cycles from the Hopf point of the symmetric branch to the torus point, same NTST/NCOL in both codes.

    AUTO-07p stops at its first TR (STOP=['TR1']); f4bif runs from its own Hopf point to 2 % (of the
    Hopf-torus distance) past AUTO-07p's torus point. A second, untimed AUTO-07p run locates the torus
    point again with small steps from the last stored orbit before it (the reference value)."""
    from f4bif.continuation.equilibria import continue_equilibrium
    from f4bif.periodic.continue_ import continue_periodic
    from f4bif.periodic.options import PeriodicOptions
    session.run(exp.constants["m"], run_name="eqhb")
    c = dict(exp.constants["m"])
    c.update(IPS=2, ICP=[1, 11, 6, 7], NTST=ntst, NCOL=ncol, ISP=2, ILP=1, NMX=2000, NPR=15, DS=0.002,
             DSMIN=1e-6, DSMAX=0.05, EPSS=1e-6, ITMX=40, STOP=["TR1"], UZSTOP={1: list(P_RANGE)})
    runs = [session.run(c, run_name="po", restart=("eqhb", "HB"))]
    r = runs[0]
    tr = r.output.of_type("NS")
    ns_auto = [float(to_display("delta_stab", p["parameter"])) for p in tr]
    mod_auto = [_critical_modulus(r.output.multipliers[(p["branch"], p["pt"])]) for p in tr]
    ns_ref, mod_ref = [], []
    before = [x for x in r.output.solutions if x.code == 4 and tr and x.pt < tr[0]["pt"]]
    if before:
        fine = dict(c, DS=0.002, DSMAX=0.004, NMX=600, NPR=100000)
        rf = session.run(fine, run_name="ns", restart=("po", before[-1].label))
        for p in rf.output.of_type("NS"):
            ns_ref.append(float(to_display("delta_stab", p["parameter"])))
            mod_ref.append(_critical_modulus(rf.output.multipliers[(p["branch"], p["pt"])]))
    sysm = exp.system()
    eq = continue_equilibrium(sysm, exp.x0, exp.par0, "delta_stab",
                              ContinuationOptions(ds=EQ["ds"], ds_max=EQ["ds_max"], max_steps=EQ["max_steps"],
                                                  p_min=P_RANGE[0], p_max=P_RANGE[1]), directions=(-1,))
    hb = [sp for sp in eq.special_points if sp.type.value == "HB"][0]
    p_hb = hb.parameter["delta_stab"]
    p_ns = tr[0]["parameter"] if tr else P_RANGE[0]
    lo = p_ns - 0.02 * abs(p_ns - p_hb) if p_ns < p_hb else P_RANGE[0]
    hi = P_RANGE[1] if p_ns < p_hb else p_ns + 0.02 * abs(p_ns - p_hb)
    opts = PeriodicOptions(ntst=ntst, ncol=ncol, ds=0.002, ds_max=0.05, max_steps=2000, p_min=lo, p_max=hi)
    continue_periodic(sysm, hb, "delta_stab", opts, par=exp.par0)          # compiled code loaded once
    pairs, autos, mine = [], [], []
    for _ in range(repeat):                # side-by-side pairs: AUTO-07p, then f4bif; CPU time per orbit
        a = _best_auto(lambda: [session.run(c, run_name="po", restart=("eqhb", "HB"))], 1)
        f = _best_f4bif(lambda: continue_periodic(sysm, hb, "delta_stab", opts, par=exp.par0), 1)
        pairs.append((f[1] / f[2].n_points) / (a[1] / len(a[2][0].output.branches[0].pt)))
        autos.append(a)
        mine.append(f)
    fam = mine[-1][2]
    t_auto, c_auto = min(a[0] for a in autos), min(a[1] for a in autos)
    t_f4, c_f4 = min(f[0] for f in mine), min(f[1] for f in mine)
    ns_f4 = [float(to_display("delta_stab", sp.parameter["delta_stab"])) for sp in fam.special_points
             if sp.type.value == "NS"]
    return {"auto_s": t_auto, "auto_cpu_s": c_auto, "auto_points": len(r.output.branches[0].pt),
            "f4bif_s": t_f4, "f4bif_cpu_s": c_f4, "f4bif_points": fam.n_points, "ns_auto_deg": ns_auto,
            "ns_auto_modulus": mod_auto, "ns_ref_deg": ns_ref, "ns_ref_modulus": mod_ref,
            "ns_f4bif_deg": ns_f4, "ntst": ntst, "ncol": ncol, "pairs": pairs}


def ratios(d: dict) -> dict:
    """f4bif / AUTO-07p: time per point and total time, by CPU time and by wall clock."""
    pa, pf = d["auto_points"], d["f4bif_points"]
    return {"cpu_per_point": (d["f4bif_cpu_s"] / pf) / (d["auto_cpu_s"] / pa),
            "cpu_total": d["f4bif_cpu_s"] / d["auto_cpu_s"],
            "wall_per_point": (d["f4bif_s"] / pf) / (d["auto_s"] / pa),
            "wall_total": d["f4bif_s"] / d["auto_s"]}


def _minmed(v) -> str:
    v = sorted(v)
    return f"{v[0]:.2f} / {v[len(v) // 2]:.2f}"


def goal_line(what: str, ratios, goal: float) -> str:
    """A `| goal: ... |` row (collected into the goals table of results/BENCH.md by run_all.py): judged on
    the median of the pairs."""
    v = sorted(ratios)
    met = v[len(v) // 2] <= goal
    return f"| goal: {what} | {_minmed(v)} (min / median, {len(v)} pairs) | <= {goal:g} | {'met' if met else 'MISSED'} |"


def report(eq: dict, wr: dict, compile_s: float) -> str:
    def row(name, d):
        pa, pf = d["auto_points"], d["f4bif_points"]
        q = ratios(d)
        return (f"| {name} | {pa} | {d['auto_cpu_s']:.3f} ({d['auto_s']:.3f}) | "
                f"{1e3 * d['auto_cpu_s'] / pa:.3f} | {pf} | {d['f4bif_cpu_s']:.3f} ({d['f4bif_s']:.3f}) | "
                f"{1e3 * d['f4bif_cpu_s'] / pf:.3f} | {q['cpu_per_point']:.1f} ({q['wall_per_point']:.1f}) | "
                f"{q['cpu_total']:.1f} ({q['wall_total']:.1f}) |")
    lines = [
        "## f4bif vs AUTO-07p (exported F-4 model, same machine, side-by-side pairs)",
        "",
        f"AUTO-07p model compile (gcc + link, excluded below): {compile_s:.2f} s. Times: CPU seconds "
        "(wall clock in brackets), best of the repeats, OMP_NUM_THREADS=1; AUTO-07p's are its executable's "
        "(start-up and writing fort.7/8/9 included, f4bif's parsing of them excluded).",
        "",
        "| problem | AUTO points | AUTO s | AUTO ms/point | f4bif points | f4bif s | f4bif ms/point | "
        "ratio per point | ratio total |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        row("symmetric branch, free delta_stab (-21 ... 9 deg, both directions)", eq),
        row(f"wing rock, Hopf -> past torus (NTST={wr['ntst']}, NCOL={wr['ncol']})"
            + ("" if wr["ns_auto_deg"] else "; AUTO-07p found no torus point: to the end of the range"), wr),
        "",
        f"Side-by-side pairs (AUTO-07p run, then f4bif run, CPU time; the machine is shared, load average "
        f"{', '.join(f'{v:.2f}' for v in os.getloadavg())}): ratio per point on the symmetric branch "
        f"{_minmed(eq['pairs'])} (min / median of {len(eq['pairs'])}), per orbit of the wing-rock family "
        f"{_minmed(wr['pairs'])} (of {len(wr['pairs'])}).",
        "",
        goal_line("equilibria, time per point vs AUTO-07p (F-4 symmetric branch)", eq["pairs"], 0.5),
        goal_line(f"periodic orbits, time per orbit vs AUTO-07p (F-4 wing rock, NTST {wr['ntst']})", wr["pairs"],
                  1.0),
        "",
        f"Points per second (CPU) along the symmetric branch: AUTO-07p {eq['auto_points'] / eq['auto_cpu_s']:.0f}, "
        f"f4bif {eq['f4bif_points'] / eq['f4bif_cpu_s']:.0f}.",
        "",
        f"Special points, equilibria (deg): AUTO-07p {eq['auto_special']}; f4bif {eq['f4bif_special']}.",
        f"Torus (NS) delta_stab (deg): AUTO-07p {wr['ns_auto_deg']} (critical pair modulus "
        f"{wr['ns_auto_modulus']}), again with steps <= 0.004 {wr['ns_ref_deg']} (modulus {wr['ns_ref_modulus']}); "
        f"f4bif {wr['ns_f4bif_deg']}.",
    ]
    return "\n".join(lines)


def sweep_report(rows: list[dict]) -> str:
    """The wing-rock family at further NTST (same NCOL, steps and pairs): ratio per orbit, the torus point
    of both codes and its critical multiplier modulus (AUTO-07p's located again with small steps)."""
    if not rows:
        return ""
    lines = ["", "Wing-rock family at other NTST (NCOL as above; side-by-side pairs, CPU time per orbit; load "
             f"average {', '.join(f'{v:.2f}' for v in os.getloadavg())}):", "",
             "| NTST | AUTO orbits | f4bif orbits | ratio per orbit (min / median) | torus delta_stab AUTO-07p "
             "(small steps) / f4bif, deg | critical modulus AUTO-07p (small steps) |",
             "| ---: | ---: | ---: | ---: | --- | --- |"]
    for wr in rows:
        ref = wr["ns_ref_deg"] or wr["ns_auto_deg"]
        lines.append(f"| {wr['ntst']} | {wr['auto_points']} | {wr['f4bif_points']} | {_minmed(wr['pairs'])} | "
                     f"{[round(v, 5) for v in ref]} / {[round(v, 5) for v in wr['ns_f4bif_deg']]} | "
                     f"{[round(v, 6) for v in (wr['ns_ref_modulus'] or wr['ns_auto_modulus'])]} |")
    lines.append("")
    lines += [goal_line(f"periodic orbits, time per orbit vs AUTO-07p (F-4 wing rock, NTST {wr['ntst']})",
                        wr["pairs"], 1.0) for wr in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ntst", type=int, default=60)
    ap.add_argument("--ncol", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=5, help="side-by-side pairs of runs")
    ap.add_argument("--sweep", default="20,150,300",
                    help="further NTST of the wing-rock family, comma-separated ('' for none)")
    args = ap.parse_args(argv)
    sweep = [int(v) for v in args.sweep.split(",") if v.strip()]
    if not auto_available():
        print("## f4bif vs AUTO-07p\n\nskipped: AUTO-07p is not installed (`make bench` installs it).")
        return 0
    ac = Aircraft.from_config(order=8)
    exp = export_model(ac, free="delta_stab", controls={"delta_stab": -2.0 * DEG}, p_range=P_RANGE,
                       ds=EQ["ds"], ds_max=EQ["ds_max"], max_steps=EQ["max_steps"], name="f4bench")
    with AutoSession("f4bench", exp.source, language="c") as session:
        eq = equilibria(exp, session, args.repeat)
        wr = wing_rock(exp, session, args.ntst, args.ncol, args.repeat)
        print(report(eq, wr, session.compile_time))
        print(sweep_report([wing_rock(exp, session, k, args.ncol, args.repeat) for k in sweep if k != args.ntst]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
