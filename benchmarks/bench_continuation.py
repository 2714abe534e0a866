"""Points per second of equilibrium continuation: the 'ab' reaction and the F-4 symmetric branch, beside AUTO-07p.

Run: `.venv/bin/python benchmarks/bench_continuation.py [--no-auto] [--repeat N] [--backend B]`. Times are
process-CPU seconds for f4bif (best of N) and wall seconds of the AUTO-07p executable (its compile excluded,
best of N, OMP_NUM_THREADS=1). Both codes run the same range with the same step limits; each reports its
own number of points, so the comparison is time per point. `--backend` picks the aircraft model's
backend ('compiled', the default; 'numpy', the reference path; 'both': the f4bif row for each).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))   # tests/support: the standard problems

from f4bif.continuation.equilibria import continue_equilibrium  # noqa: E402
from f4bif.continuation.options import ContinuationOptions  # noqa: E402
from f4bif.units import DEG  # noqa: E402


def best(fun, repeat: int):
    """(best time, last result) of `repeat` calls; process CPU time."""
    t_best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fun()
        t_best = min(t_best, time.process_time() - t0)
    return t_best, out


def auto_points(run) -> int:
    return int(sum(len(b.pt) for b in run.output.branches))


def bench_ab(repeat: int, with_auto: bool) -> dict:
    from support.auto_problems import PROBLEMS
    pb = PROBLEMS["ab"]
    lo, hi = pb.window
    c = pb.constants
    opts = ContinuationOptions(ds=c["DS"], ds_min=c["DSMIN"], ds_max=c["DSMAX"], max_steps=c["NMX"],
                               p_min=lo, p_max=hi, newton_tol=1e-10)
    x0, p0 = pb.start_points()[0]
    t, br = best(lambda: continue_equilibrium(pb.system(), x0, p0, pb.free, opts, directions=(+1,)), repeat)
    row = {"problem": "ab", "f4bif_points": br.n_points, "f4bif_s": t,
           "f4bif_special": [(sp.type.value, round(float(next(iter(sp.parameter.values()))), 8))
                             for sp in br.special_points]}
    if with_auto:
        from f4bif.auto07p.runner import AutoSession
        with AutoSession("ab", pb.source()) as s:
            runs = [s.run(pb.auto_constants()) for _ in range(repeat)]
        row.update(auto_points=auto_points(runs[0]), auto_s=min(r.wall_time for r in runs))
    return row


def bench_aircraft(repeat: int, with_auto: bool, max_steps: int = 400, backend: str = "compiled") -> dict:
    from f4bif.model import Aircraft
    ac = Aircraft.from_config(order=8, backend=backend)
    controls = {"delta_stab": -2.0 * DEG, "thrust": 60000.0}
    p_range = (-21.0 * DEG, 9.0 * DEG)
    ds, ds_min, ds_max = 0.01, 1e-6, 0.5
    system = ac.as_system(free="delta_stab", controls=controls)
    par0 = np.array(system.meta["par0"], float)
    x0 = ac.trim(par0)
    opts = ContinuationOptions(ds=ds, ds_min=ds_min, ds_max=ds_max, max_steps=max_steps, p_min=p_range[0],
                               p_max=p_range[1], newton_tol=1e-9)
    t, br = best(lambda: continue_equilibrium(system, x0, par0, "delta_stab", opts, directions=(-1,)), repeat)
    row = {"problem": f"F-4 symmetric branch (order 8, delta_stab decreasing from -2 deg; {backend} model)",
           "f4bif_points": br.n_points, "f4bif_s": t,
           "f4bif_special": [(sp.type.value, round(sp.parameter["delta_stab"] / DEG, 5)) for sp in br.special_points],
           "f4bif_stop": br.stop_reason}
    if with_auto:
        from f4bif.auto07p.export import export_model
        from f4bif.auto07p.runner import AutoSession
        exp = export_model(ac, free="delta_stab", controls=controls, x0=x0, p_range=p_range, ds=ds,
                           ds_min=ds_min, ds_max=ds_max, max_steps=max_steps, name="f4bench")
        with AutoSession("f4bench", exp.source, language="c") as s:
            runs = [s.run(exp.constants["m"]) for _ in range(repeat)]
            row.update(auto_points=auto_points(runs[0]), auto_s=min(r.wall_time for r in runs),
                       auto_compile_s=s.compile_time,
                       auto_special=[(p["type"], round(p["parameter"] / DEG, 5)) for p in runs[0].special_points
                                     if p["type"] in ("LP", "HB", "BP")])
    return row


def report(row: dict) -> None:
    f_pps = row["f4bif_points"] / row["f4bif_s"]
    print(f"{row['problem']}:")
    print(f"  f4bif    {row['f4bif_points']:5d} points in {row['f4bif_s']:.3f} s = {f_pps:8.1f} points/s; "
          f"special points {row['f4bif_special']}")
    if "f4bif_stop" in row:
        print(f"           stop: {row['f4bif_stop']}")
    if "auto_s" in row:
        a_pps = row["auto_points"] / row["auto_s"]
        print(f"  AUTO-07p {row['auto_points']:5d} points in {row['auto_s']:.3f} s = {a_pps:8.1f} points/s"
              + (f"; special points {row['auto_special']}" if "auto_special" in row else ""))
        print(f"  time per point, f4bif / AUTO-07p = {a_pps / f_pps:.2f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-auto", action="store_true", help="f4bif only")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-aircraft", action="store_true")
    ap.add_argument("--backend", choices=("compiled", "numpy", "both"), default="compiled")
    a = ap.parse_args(argv)
    with_auto = not a.no_auto
    if with_auto:
        from f4bif.auto07p.runner import auto_available
        with_auto = auto_available()
        if not with_auto:
            print("AUTO-07p not available: f4bif only")
    report(bench_ab(a.repeat, with_auto))
    if not a.skip_aircraft:
        for backend in (("compiled", "numpy") if a.backend == "both" else (a.backend,)):
            report(bench_aircraft(a.repeat, with_auto and backend != "numpy", backend=backend))


if __name__ == "__main__":
    main()
