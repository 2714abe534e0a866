"""`make bench`: run every benchmarks/bench_*.py in turn, print their figures and write results/BENCH.md with the machine.

Each benchmark is a script that prints a Markdown section on stdout (and exits 0); it runs in its own
process with OMP_NUM_THREADS=1. Rows `| goal: <what> | <measured> | <target> | met/MISSED |` of any
benchmark are gathered into the goals table at the top of BENCH.md. Usage: python benchmarks/run_all.py [--only NAME ...] [--timeout S]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BENCH_DIR = ROOT / "benchmarks"


def _cmd(args: list[str]) -> str:
    try:
        out = subprocess.run(args, capture_output=True, text=True, timeout=20)
        return (out.stdout or out.stderr).strip().splitlines()[0] if (out.stdout or out.stderr).strip() else ""
    except (OSError, subprocess.SubprocessError):
        return ""


def machine() -> list[str]:
    """Lines describing the machine and the software versions the figures depend on."""
    cpu = platform.processor() or platform.machine()
    try:
        for ln in Path("/proc/cpuinfo").read_text().splitlines():
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        for ln in Path("/proc/meminfo").read_text().splitlines():
            if ln.startswith("MemTotal"):
                mem = f"{int(ln.split()[1]) / 1024 ** 2:.1f} GiB"
                break
    except OSError:
        pass
    try:
        load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        load = "n/a"
    import numpy
    import scipy
    auto = _cmd(["dpkg-query", "-W", "-f", "${Version}", "auto-07p"]) if shutil.which("dpkg-query") else ""
    return [
        f"- date: {_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}",
        f"- CPU: {cpu}; {os.cpu_count()} logical cores; memory {mem or 'n/a'}; load average {load}",
        f"- OS: {platform.platform()}",
        f"- Python {platform.python_version()}, NumPy {numpy.__version__}, SciPy {scipy.__version__}",
        f"- AUTO-07p (Debian package): {auto or 'not installed'}; gcc: {_cmd(['gcc', '--version']) or 'n/a'}; "
        f"gfortran: {_cmd(['gfortran', '--version']) or 'n/a'}",
        "- OMP_NUM_THREADS=1 for every benchmark",
    ]


def run_one(path: Path, timeout: float) -> tuple[str, int, float]:
    env = dict(os.environ, OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, str(path)], cwd=ROOT, env=env, capture_output=True, text=True,
                              timeout=timeout)
        out, rc = proc.stdout, proc.returncode
        if rc != 0:
            out += f"\n\n(exit status {rc})\n```\n{proc.stderr[-3000:]}\n```\n"
    except subprocess.TimeoutExpired as err:
        out = (err.stdout or b"").decode() if isinstance(err.stdout, bytes) else (err.stdout or "")
        out += f"\n\n(stopped after {timeout:g} s)\n"
        rc = 124
    return out.strip(), rc, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None, help="bench names (e.g. vs_auto) to run")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per benchmark")
    ap.add_argument("--out", default=str(ROOT / "results" / "BENCH.md"))
    args = ap.parse_args(argv)
    benches = sorted(BENCH_DIR.glob("bench_*.py"))
    if args.only:
        wanted = {n.removeprefix("bench_").removesuffix(".py") for n in args.only}
        unknown = wanted - {b.stem.removeprefix("bench_") for b in benches}
        if unknown:
            raise SystemExit(f"unknown benchmark(s) {sorted(unknown)}; have "
                             f"{[b.stem.removeprefix('bench_') for b in benches]}")
        benches = [b for b in benches if b.stem.removeprefix("bench_") in wanted]
    doc = ["# f4bif benchmarks", "", "Machine:", "", *machine(), ""]
    body, goals = [], []
    status = 0
    for b in benches:
        print(f"== {b.name}", flush=True)
        out, rc, dt = run_one(b, args.timeout)
        print(out, flush=True)
        print(f"({b.name}: {dt:.1f} s, exit {rc})\n", flush=True)
        body += [out, "", f"*{b.name}: {dt:.1f} s wall, exit status {rc}.*", ""]
        goals += [ln.replace("| goal: ", "| ", 1) for ln in out.splitlines() if ln.startswith("| goal: ")]
        status = status or rc
    if goals:      # each benchmark's `| goal: ... |` rows, gathered at the top
        doc += ["## Goals", "", "| goal | measured | target | status |", "| --- | --- | --- | --- |", *goals, ""]
    doc += body
    out_path = Path(args.out)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_path.with_suffix(".md.tmp")
    tmp.write_text("\n".join(doc) + "\n")
    tmp.replace(out_path)
    print(f"wrote {out_path}")
    return status


if __name__ == "__main__":
    sys.exit(main())
