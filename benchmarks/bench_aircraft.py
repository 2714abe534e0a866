"""Declarative aircraft on the compiled path (f4bif/aircraft/compiled.py) against the F-4's compiled model,
side by side in one process: one f and one exact Jacobian per call, min / median of the repeats.

Run: `OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_aircraft.py [--repeat 7] [--number 2000]`.
The F-4 is `Aircraft.from_config(order=8)` (compiled backend), f and jac_x at the state of
benchmarks/bench_model.py. The F-4 definition (`f4`, the same model in the aircraft format) is timed at
that state and those controls at its declared order 8: the vector API (`FlightModel.compiled.f_order` /
`.jac_x_order`) and the continuation system of `FlightModel.as_system(order=8)` (free stabilator), each
against the built-in model's f or jac_x, with the goal of at most 1.5 times. Each F-16 model is timed at a state inside its tables three ways: the 13-state
vector API (`FlightModel.compiled.f` / `.jac_x`, 13 x 13), the reduced continuation system of
`FlightModel.as_system` (8 states + power, free elevator: `system.f` / `system.dfdx`), and the Python path
`FlightModel.rhs_python` for reference. The rounds of the models alternate, so that a change of the
machine's load reaches every model alike. The first-call cost (kernel generated and compiled, or loaded
from numba's cache, and checked against the Python path) is measured in fresh processes with an empty and
a filled cache.
Prints a Markdown section.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from f4bif.aircraft import FlightModel, load
from f4bif.model import Aircraft

DEG = np.pi / 180
FT = 0.3048

FIRST_CALL = """
import time
t0 = time.perf_counter()
import numpy as np
from f4bif.aircraft import FlightModel, load
d = load({name!r})
t1 = time.perf_counter()
m = FlightModel(d)
ok = m.compiled.ensure()
ca = m.compiled
x = ca.sample_states()[0]
u = np.array([m.controls()[k] for k in ca.control_names])
p = np.array([m.params()[k] for k in ca.param_names])
ca.f(x, u, p), ca.jac_x(x, u, p), ca.f(x + 0j, u, p)
t2 = time.perf_counter()
print(f"{{t1 - t0:.3f}} {{t2 - t1:.3f}} {{m.compiled.note}}")
"""


def rounds(fun, number: int) -> float:
    """Mean time of `number` calls, in seconds."""
    t0 = time.perf_counter()
    for _ in range(number):
        fun()
    return (time.perf_counter() - t0) / number


def f4_case():
    ac = Aircraft.from_config(order=8)
    x = ac.default_state(15 * DEG)
    x[0], x[2], x[4] = 0.1, -0.05, 2 * DEG
    u = ac.controls({"delta_stab": -8 * DEG})
    return {"f": lambda: ac.f(x, u), "jac_x": lambda: ac.jac_x(x, u)}


def f4_definition_case():
    m = FlightModel(load("f4"))
    if m.compiled is None or not m.compiled.ensure():
        raise SystemExit(f"f4: no compiled kernel ({m.compiled.note if m.compiled else m.compiled_note})")
    ca = m.compiled
    ac = Aircraft.from_config(order=8)
    x = ac.default_state(15 * DEG)
    x[0], x[2], x[4] = 0.1, -0.05, 2 * DEG
    u = ac.controls({"delta_stab": -8 * DEG})
    if tuple(m.state_names(8)) != tuple(ac.state_names) or ca.control_names != ("delta_stab", "delta_a", "delta_r",
                                                                               "thrust", "delta_tv"):
        raise SystemExit("f4: the definition's order 8 is not the built-in model's")
    p = np.array([m.params()[k] for k in ca.param_names])
    sysm = m.as_system("delta_stab", controls=dict(zip(ca.control_names, u)), order=8)
    par = u[:1].copy()
    dev = max(float(np.max(np.abs(ca.f_order(8, x, u, p) - ac.f(x, u)))),
              float(np.max(np.abs(ca.jac_x_order(8, x, u, p) - ac.jac_x(x, u)))))
    return {"f": lambda: ca.f_order(8, x, u, p), "jac_x": lambda: ca.jac_x_order(8, x, u, p),
            "system f": lambda: sysm.f(x, par), "system dfdx": lambda: sysm.dfdx(x, par)}, dev


def f16_case(name: str):
    m = FlightModel(load(name))
    if m.compiled is None:
        raise SystemExit(f"{name}: no compiled kernel ({m.compiled_note})")
    ca = m.compiled
    x = np.array([150.0, 10 * DEG, 2 * DEG, 5 * DEG, 8 * DEG, 0.3, 0.05, 0.02, -0.03, 0.0, 0.0, 3000.0, 40.0])
    c = m.controls({m.roles["pitch"]: -3 * DEG, m.roles["roll"]: 1 * DEG, m.roles["yaw"]: -1 * DEG})
    u = np.array([c[k] for k in ca.control_names])
    p = np.array([m.params()[k] for k in ca.param_names])
    sysm = m.as_system(m.roles["pitch"], controls=c, h=3000.0, order=max(m.orders()))
    xr = np.array([x[i] for i in (0, 1, 2, 3, 4, 6, 7, 8)] + ([40.0] if sysm.n == 9 else []))
    par = np.array([-3 * DEG])
    cl, pl = dict(zip(ca.control_names, u)), dict(zip(ca.param_names, p))
    return {"f": lambda: ca.f(x, u, p), "jac_x": lambda: ca.jac_x(x, u, p),
            "system f": lambda: sysm.f(xr, par), "system dfdx": lambda: sysm.dfdx(xr, par),
            "Python rhs": lambda: m.rhs_python(x, cl, pl)}, sysm.n


def first_call(name: str, cache: str) -> tuple[float, float, str]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    env.pop("F4BIF_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", FIRST_CALL.format(name=name)], env=env, capture_output=True,
                         text=True, check=True)
    a, b, note = out.stdout.split(maxsplit=2)
    return float(a), float(b), note.strip()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--number", type=int, default=2000)
    ap.add_argument("--no-compile-cost", action="store_true")
    a = ap.parse_args(argv)
    cases = {"F-4 (order 8)": f4_case()}
    sizes = {"F-4 (order 8)": 8}
    cases["f4 definition (order 8)"], f4_dev = f4_definition_case()
    sizes["f4 definition (order 8)"] = 8
    for name in ("f16-lofi", "f16-hifi"):
        cases[name], sizes[name] = f16_case(name)
    times = {(c, k): [] for c, fns in cases.items() for k in fns}
    for fns in cases.values():            # compile / load outside the timings
        for fn in fns.values():
            fn()
    for _ in range(a.repeat):
        for c, fns in cases.items():
            for k, fn in fns.items():
                n = max(a.number // 200, 5) if k == "Python rhs" else a.number
                times[(c, k)].append(rounds(fn, n))
    stat = {key: (min(v) * 1e6, float(np.median(v)) * 1e6) for key, v in times.items()}
    f4f, f4j = stat[("F-4 (order 8)", "f")], stat[("F-4 (order 8)", "jac_x")]
    try:
        load_avg = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        load_avg = "n/a"
    print("## Declarative aircraft, compiled (bench_aircraft.py)\n")
    print(f"{a.repeat} rounds of {a.number} calls, rounds of the models alternating; load average {load_avg}. "
          "Ratio: the model's time over the F-4's compiled f (for f) or jac_x (for the Jacobians), "
          "min / median.\n")
    print("| model | call | min µs | median µs | ratio to F-4 (min / median) |")
    print("| --- | --- | ---: | ---: | --- |")
    for (c, k), (mn, md) in stat.items():
        ref = f4f if k in ("f", "system f", "Python rhs") else f4j
        shape = {"jac_x": f" ({13 if c.startswith('f16') else sizes[c]}^2)",
                 "system dfdx": f" ({sizes[c]}^2)"}.get(k, "")
        ratio = "" if c.startswith("F-4") else f"{mn / ref[0]:.2f} / {md / ref[1]:.2f}"
        print(f"| {c} | {k}{shape} | {mn:.2f} | {md:.2f} | {ratio} |")
    worst = max(stat[("f4 definition (order 8)", k)][i] / (f4f if k in ("f", "system f") else f4j)[i]
                for k in ("f", "jac_x", "system f", "system dfdx") for i in (0, 1))
    print(f"| goal: f4 definition at order 8 within 1.5x of the built-in F-4 (f, jac_x, system f, system dfdx) "
          f"| largest ratio {worst:.2f} | | | {'met' if worst <= 1.5 else 'NOT met'} |")
    print(f"\nThe f4 definition at order 8 and the built-in F-4 at the timed state: f and jac_x differ by at most "
          f"{f4_dev:.1e} (absolute).")
    if not a.no_compile_cost:
        print()
        with tempfile.TemporaryDirectory() as d:
            for name in ("f4", "f16-lofi", "f16-hifi"):
                cold = first_call(name, d)
                warm = first_call(name, d)
                print(f"- {name}: definition loaded in {warm[0]:.2f} s; then FlightModel, kernel and a first f, "
                      f"complex f and jac_x: {cold[1]:.2f} s with an empty numba cache (generated and "
                      f"compiled), {warm[1]:.2f} s with the cache filled ({warm[2]})")


if __name__ == "__main__":
    main()
