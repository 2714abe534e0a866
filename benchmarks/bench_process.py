"""Whole process, f4bif against AUTO-07p: the F-4 symmetric branch from a case file to the branch on disk.

Run: OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_process.py [--repeat 5]

f4bif: a fresh `f4bif continue CASE --no-plots -o FILE` process (start-up, case check, trim, continuation in
both directions with LP/HB/BP located, HDF5 written), no discovery and no eigenvectors. AUTO-07p: what its user
runs for the same branch: compile and link the exported C model, then its two runs (one per direction), with
the same step sizes, step count, parameter range and detection (IPS 1, ISP 2). The export itself (writing the
C file) is not counted for either code. Wall time, `repeat` side-by-side rounds (an AUTO-07p compile + runs,
then an f4bif process with the ahead-of-time kernels of `make aot`, then one with F4BIF_AOT=0, numba's cached
kernels); the ratio of each pair, min / median. Prints a Markdown section.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from f4bif.auto07p.runner import AutoSession, auto_available  # noqa: E402
from f4bif.io.case import load_case  # noqa: E402
from f4bif.runs.export_auto import run_export_auto  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

CASE = """\
name: bench_symmetric
model: {order: 8, interpolation: cubic}
controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
free_parameter: {name: delta_stab, min: -21, max: 9}
start:
  trim: {alpha_guess_deg: 8, guess: {V: 120}}
continuation:
  ds: 0.01
  ds_max: 0.1
  max_steps: 3000
  detect: [LP, HB, BP]
  discover: false
  eigenvectors: false
  sensitivities: false
output:
  h5: bench_symmetric.h5
"""


def _f4bif_cli() -> list[str]:
    exe = Path(sys.executable).with_name("f4bif")
    return [str(exe)] if exe.exists() else [sys.executable, "-c", "from f4bif.cli import main; main()"]


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_f4bif(case: Path, out: Path, aot: bool = True) -> tuple[float, float]:
    """(wall, CPU) seconds of one `f4bif continue` process; `aot` False: with F4BIF_AOT=0 (numba's kernels)."""
    out.unlink(missing_ok=True)
    c0 = _children_cpu()
    t0 = time.perf_counter()
    proc = subprocess.run([*_f4bif_cli(), "continue", str(case), "--no-plots", "-o", str(out)],
                          capture_output=True, text=True, cwd=case.parent,
                          env=dict(os.environ, OMP_NUM_THREADS="1", MPLBACKEND="Agg", F4BIF_AOT="1" if aot else "0"))
    wall = time.perf_counter() - t0
    if proc.returncode != 0 or not out.exists():
        raise RuntimeError(f"f4bif continue failed ({proc.returncode}): {proc.stderr[-2000:]}")
    return wall, _children_cpu() - c0


def run_auto(exp) -> tuple[float, float, int]:
    """(wall, CPU) seconds of compile + both runs, and the number of points AUTO-07p computed."""
    c0 = _children_cpu()
    t0 = time.perf_counter()
    with AutoSession(exp.name, exp.source, language="c") as session:
        runs = [session.run(exp.constants[s], run_name=f"eq{s}") for s in ("", "m")]
    wall = time.perf_counter() - t0
    return wall, _children_cpu() - c0, sum(len(r.output.branches[0].pt) for r in runs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="side-by-side pairs")
    args = ap.parse_args(argv)
    print("## Whole process: F-4 symmetric branch, `f4bif continue` against AUTO-07p compile + runs\n")
    if not auto_available():
        print("skipped: AUTO-07p is not installed (`make bench` installs it).")
        return 0
    with tempfile.TemporaryDirectory(prefix="f4bif-bench-process-") as tmp:
        tmp = Path(tmp)
        case_path = tmp / "bench_symmetric.yaml"
        case_path.write_text(CASE)
        exp = run_export_auto(load_case(case_path), tmp / "auto")
        out = tmp / "bench_symmetric.h5"
        run_f4bif(case_path, out)                    # fills the byte-code and numba caches: a warm start
        run_f4bif(case_path, out, aot=False)
        load0 = os.getloadavg()
        walls, cpus, n_auto = [], [], 0
        for _ in range(args.repeat):
            a_wall, a_cpu, n_auto = run_auto(exp)
            f_wall, f_cpu = run_f4bif(case_path, out)
            j_wall, j_cpu = run_f4bif(case_path, out, aot=False)
            walls.append((a_wall, f_wall, j_wall))
            cpus.append((a_cpu, f_cpu, j_cpu))
        load1 = os.getloadavg()
        from f4bif.io.hdf5 import read_results
        n_f4 = sum(br.n_points for br in read_results(out).branches)

    def minmed(v):
        v = sorted(v)
        return v[0], v[len(v) // 2]

    print(f"{args.repeat} side-by-side rounds (AUTO-07p compile + 2 runs, then one `f4bif continue` process with "
          f"the ahead-of-time kernels and one with numba's, warm caches); wall seconds, and CPU seconds of the child processes. Load average before "
          f"{', '.join(f'{v:.2f}' for v in load0)}, after {', '.join(f'{v:.2f}' for v in load1)} (2 shared "
          "cores).\n")
    from f4bif.model import aot
    kernels = "ahead-of-time kernels" if aot.load() is not None else "numba kernels: the ahead-of-time module is not built"
    print("| code | wall best / median s | CPU best / median s | points |")
    print("| --- | ---: | ---: | ---: |")
    for k, label, n in ((0, "AUTO-07p (gcc + link + 2 runs)", n_auto),
                        (1, f"f4bif continue (whole process, {kernels})", n_f4),
                        (2, "f4bif continue (whole process, F4BIF_AOT=0: numba's cached kernels)", n_f4)):
        w, c = minmed([p[k] for p in walls]), minmed([p[k] for p in cpus])
        print(f"| {label} | {w[0]:.3f} / {w[1]:.3f} | {c[0]:.3f} / {c[1]:.3f} | {n} |")
    print()
    rw = minmed([f / a for a, f, _ in walls])
    rc = minmed([f / a for a, f, _ in cpus])
    rj = minmed([j / a for a, _, j in walls])
    print(f"Ratio f4bif / AUTO-07p per pair, CPU time: {rc[0]:.2f} / {rc[1]:.2f} (min / median); wall with numba's "
          f"kernels (F4BIF_AOT=0): {rj[0]:.2f} / {rj[1]:.2f}.\n")
    print(f"| goal: whole process, F-4 symmetric branch vs AUTO-07p compile + runs (wall) | {rw[0]:.2f} / "
          f"{rw[1]:.2f} (min / median, {args.repeat} pairs) | <= 1.0 | {'met' if rw[1] <= 1.0 else 'MISSED'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
