"""`python -m f4bif.figures [figN ...]`: run the figure modules, collect their rows, write REPORT.md."""

from __future__ import annotations

import argparse
import importlib
import pathlib
import pkgutil
import re
import sys
import time
import traceback

import f4bif.figures as pkg
from f4bif.io.hdf5 import git_commit
from f4bif.report import ReportRow, load_figure_rows, save_figure_rows, write_report

_NAME = re.compile(r"^fig(\d+)_\w+$")


def discover() -> list[str]:
    """Figure module names (fig1_baseline, fig2_..., ...) in figure order."""
    names = [m.name for m in pkgutil.iter_modules(pkg.__path__) if _NAME.match(m.name)]
    return sorted(names, key=lambda n: (int(_NAME.match(n).group(1)), n))


def select(names: list[str], wanted: list[str]) -> list[str]:
    """Modules matching 'fig3' (by number) or a full module name; unknown requests raise SystemExit(2)."""
    if not wanted:
        return names
    out = []
    for w in wanted:
        m = re.fullmatch(r"fig(\d+)", w)
        hit = [n for n in names if (m and int(_NAME.match(n).group(1)) == int(m.group(1))) or n == w]
        if not hit:
            print(f"error: no figure module {w!r}; have: {', '.join(names) or 'none'}", file=sys.stderr)
            raise SystemExit(2)
        out += [h for h in hit if h not in out]
    return out


def run_module(name: str, results_dir: pathlib.Path) -> tuple[list[ReportRow], float, str | None]:
    t0 = time.perf_counter()
    try:
        mod = importlib.import_module(f"f4bif.figures.{name}")
        rows = list(mod.run(results_dir) or [])
        for r in rows:
            if not isinstance(r, ReportRow):
                raise TypeError(f"{name}.run returned a {type(r).__name__}, not a ReportRow")
        return rows, time.perf_counter() - t0, None
    except Exception as err:  # a figure that raises is reported and makes the run fail
        traceback.print_exc()
        return [], time.perf_counter() - t0, f"{type(err).__name__}: {err}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m f4bif.figures", description=__doc__)
    ap.add_argument("figures", nargs="*", help="figN or module names (default: all)")
    ap.add_argument("--results", default="results", help="output directory (default: results)")
    ap.add_argument("--list", action="store_true", help="list the figure modules and exit")
    a = ap.parse_args(argv)
    names = discover()
    if a.list:
        print("\n".join(names))
        return 0
    chosen = select(names, a.figures)
    results = pathlib.Path(a.results)
    results.mkdir(parents=True, exist_ok=True)
    failed = []
    for name in chosen:
        print(f"== {name}", file=sys.stderr, flush=True)
        rows, dt, err = run_module(name, results)
        save_figure_rows(results, name, rows, dt, err)
        verdicts = [r.passed for r in rows]
        print(f"   {name}: {len(rows)} row(s), {verdicts.count(True)} passed, {verdicts.count(False)} failed, "
              f"{dt:.1f} s" + (f"; RAISED {err}" if err else ""), file=sys.stderr, flush=True)
        if err:
            failed.append(name)
    path = write_report(results / "REPORT.md", load_figure_rows(results, names), commit=git_commit())
    print(f"wrote {path}", file=sys.stderr)
    if failed:
        print(f"error: figure module(s) raised: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
