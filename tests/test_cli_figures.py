"""The figures driver: discovery, selection by number, REPORT.md, non-zero exit when a module raises."""

from __future__ import annotations

import os
import pathlib
import re
import sys
import time
import types

import pytest

import f4bif.figures.__main__ as drv
from f4bif.figures import CASES_DIR
from f4bif.report import ReportRow, render


def _fake(monkeypatch, name, run):
    mod = types.ModuleType(f"f4bif.figures.{name}")
    mod.run = run
    monkeypatch.setitem(sys.modules, f"f4bif.figures.{name}", mod)


@pytest.fixture
def fakes(monkeypatch):
    calls = []

    def ok(results_dir):
        calls.append(("fig1_ok", results_dir))
        (results_dir / "fig1_ok.png").write_bytes(b"png")
        return [ReportRow("T1", "Hopf", "-8.5 deg", "-8.43 deg", "0.5 deg", True, 1.25, "calibrated"),
                ReportRow("T1b", "trim | alpha", "18.6", "19.9", "0.5", False)]

    def ten(results_dir):
        calls.append(("fig10_all", results_dir))
        return [ReportRow("T7", "steep spin", "partly stable", "n/a", passed=None)]

    def boom(results_dir):
        raise RuntimeError("no convergence")

    _fake(monkeypatch, "fig1_ok", ok)
    _fake(monkeypatch, "fig10_all", ten)
    _fake(monkeypatch, "fig2_boom", boom)
    monkeypatch.setattr(drv, "discover", lambda: ["fig1_ok", "fig2_boom", "fig10_all"])
    return calls


def test_select_by_number():
    names = ["fig1_a", "fig2_b", "fig10_c"]
    assert drv.select(names, ["fig1"]) == ["fig1_a"]
    assert drv.select(names, ["fig10", "fig2_b"]) == ["fig10_c", "fig2_b"]
    assert drv.select(names, []) == names
    with pytest.raises(SystemExit) as ei:
        drv.select(names, ["fig7"])
    assert ei.value.code == 2


def test_real_discovery_finds_only_figure_modules():
    for n in drv.discover():
        assert drv._NAME.match(n)


def test_run_all_reports_and_fails_loudly(fakes, tmp_path, capsys):
    rc = drv.main(["--results", str(tmp_path)])
    assert rc == 1
    err = capsys.readouterr().err
    assert "RuntimeError: no convergence" in err and "fig2_boom" in err
    text = (tmp_path / "REPORT.md").read_text()
    assert "reconstruction" in text and "Mitchell" in text
    assert "| T1 | Hopf | -8.5 deg | -8.43 deg | 0.5 deg | pass | 1.2 | calibrated |" in text
    assert "trim \\| alpha" in text and "**FAIL**" in text
    assert "1 passed, 1 failed, 1 not judged, 1 figure module(s) raised" in text
    assert "raised: RuntimeError: no convergence" in text


def test_single_figure_merges_with_earlier_rows(fakes, tmp_path):
    assert drv.main(["--results", str(tmp_path), "fig10", "--jobs", "1"]) == 0
    text = (tmp_path / "REPORT.md").read_text()
    assert "T7" in text and "T1 " not in text
    assert drv.main(["--results", str(tmp_path), "fig1", "-j", "1"]) == 0
    text = (tmp_path / "REPORT.md").read_text()
    assert "T7" in text and "| T1 |" in text              # fig10's rows kept
    assert [c[0] for c in fakes] == ["fig10_all", "fig1_ok"]


def test_render_empty():
    assert "no figure module has reported yet" in render({})


def _masked(text: str) -> str:
    """REPORT.md without what differs between any two runs: the date line and the run-time columns."""
    out = []
    for line in text.splitlines():
        if line.startswith("Generated "):
            continue
        cells = line.split(" | ")
        if line.startswith("| T") and len(cells) == 8:
            cells[6] = ""
        if line.startswith("| fig"):
            cells = cells[:1]
        out.append(" | ".join(cells))
    return "\n".join(out)


@pytest.fixture
def chain(monkeypatch):
    """fig1 writes a file that fig3 reads (declared in NEEDS); fig2 and fig4 stand alone, fig5 dies."""

    def writer(results_dir):
        time.sleep(0.3)                        # so that a fig3 not waiting for fig1 would find nothing
        (results_dir / "fig1_w.txt").write_text("42")
        return [ReportRow("W", "writes", "1", "1", "", True, 0.3)]

    def reader(results_dir):
        value = (results_dir / "fig1_w.txt").read_text()
        return [ReportRow("R", "reads fig1's file", "42", value, "", value == "42")]

    def alone(results_dir):
        return [ReportRow("A", "stands alone", "-", "-", passed=None)]

    def other(results_dir):
        return [ReportRow("O", "another", "x", "x", "", True)]

    for name, run in (("fig1_w", writer), ("fig2_a", alone), ("fig3_r", reader), ("fig4_o", other)):
        _fake(monkeypatch, name, run)
    names = ["fig1_w", "fig2_a", "fig3_r", "fig4_o"]
    monkeypatch.setattr(drv, "discover", lambda: names)
    monkeypatch.setattr(drv, "NEEDS", {"fig3_r": ("fig1_w",)})
    return names


def test_parallel_report_equals_serial(chain, tmp_path, capsys):
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    assert drv.main(["--results", str(serial), "--jobs", "1"]) == 0
    assert drv.main(["--results", str(parallel), "--jobs", "3"]) == 0
    err = capsys.readouterr().err
    assert "3 worker(s)" in err and "[4/4]" in err and "fig3_r (started; " in err
    a, b = ((d / "REPORT.md").read_text() for d in (serial, parallel))
    assert "| R | reads fig1's file | 42 | 42 |  | pass |" in b
    assert _masked(a) == _masked(b)


def test_parallel_waits_for_what_a_module_reads(chain, tmp_path):
    for _ in range(3):
        (tmp_path / "fig1_w.txt").unlink(missing_ok=True)
        assert drv.main(["--results", str(tmp_path), "--jobs", "4"]) == 0
        assert "| R | reads fig1's file | 42 | 42 |  | pass |" in (tmp_path / "REPORT.md").read_text()


def test_parallel_reports_a_raising_and_a_dying_module(fakes, monkeypatch, tmp_path, capsys):
    def dies(results_dir):
        os._exit(3)

    _fake(monkeypatch, "fig3_dies", dies)
    monkeypatch.setattr(drv, "discover", lambda: ["fig1_ok", "fig2_boom", "fig3_dies", "fig10_all"])
    rc = drv.main(["--results", str(tmp_path), "--jobs", "2"])
    assert rc == 1
    err = capsys.readouterr().err
    assert "RAISED RuntimeError: no convergence" in err
    assert "fig3_dies" in err.split("error: figure module(s) raised:")[1]
    text = (tmp_path / "REPORT.md").read_text()
    assert "raised: RuntimeError: no convergence" in text and "raised: worker process died" in text
    assert "| T1 | Hopf |" in text and "| T7 | steep spin |" in text     # the others still ran


def test_jobs_must_be_positive(fakes, tmp_path, capsys):
    assert drv.main(["--results", str(tmp_path), "--jobs", "0"]) == 2
    assert capsys.readouterr().err.strip() == "error: --jobs 0: must be at least 1"


def test_priorities_follow_the_longest_chain():
    chosen = ["fig1_a", "fig2_b", "fig3_c", "fig4_d"]
    needs = {"fig3_c": ("fig1_a",), "fig4_d": ("fig3_c",)}
    old = drv.NEEDS
    try:
        drv.NEEDS = needs
        prio = drv.priorities(chosen, {"fig1_a": 1.0, "fig2_b": 4.0, "fig3_c": 2.0, "fig4_d": 3.0})
    finally:
        drv.NEEDS = old
    assert prio == {"fig1_a": 6.0, "fig2_b": 4.0, "fig3_c": 5.0, "fig4_d": 3.0}


_RESULT_FILE = re.compile(r"\bfig(\d+)_\w+\.(?:h5|csv)\b")


def _reads(name: str) -> set[int]:
    """Figure numbers of the result files named in a figure module's source and in the case files it loads."""
    src = pathlib.Path(drv.pkg.__file__).with_name(f"{name}.py").read_text()
    texts = [src] + [(CASES_DIR / f"{c}.yaml").read_text() for c in re.findall(r'case_path\("(\w+)"\)', src)]
    return {int(n) for t in texts for n in _RESULT_FILE.findall(t)}


def test_needs_names_every_result_file_a_module_reads():
    names = drv.discover()
    number = {n: int(drv._NAME.match(n).group(1)) for n in names}
    by_number = {v: k for k, v in number.items()}
    drv._check_order(names)                     # real modules, each needed one earlier in figure order
    for n, ds in drv.NEEDS.items():
        assert n in names and set(ds) <= set(names), (n, ds)
    for n in names:
        closure, todo = set(), list(drv.NEEDS.get(n, ()))
        while todo:
            d = todo.pop()
            if d not in closure:
                closure.add(d)
                todo += drv.NEEDS.get(d, ())
        read = {by_number[k] for k in _reads(n) if k in by_number and by_number[k] != n}
        assert read <= closure, f"{n} reads results of {sorted(read - closure)}, not in NEEDS"


def test_compiled_cache_empty(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert drv.compiled_cache_empty()
    (tmp_path / "model_0").mkdir()
    (tmp_path / "model_0" / "fast._point-1.py311.nbi").write_bytes(b"")
    assert not drv.compiled_cache_empty()


def test_cold_cache_runs_the_first_module_alone(chain, monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "empty-cache"))
    (tmp_path / "empty-cache").mkdir()
    assert drv.main(["--results", str(tmp_path / "r"), "--jobs", "3"]) == 0
    lines = [ln.strip() for ln in capsys.readouterr().err.splitlines() if ln.strip().startswith(("==", "["))]
    assert lines[0].startswith("== ") and lines[1].startswith("[1/4] ")     # nothing else started before it ended
    assert sum(ln.startswith("== ") for ln in lines[2:5]) >= 2                 # then the others together


def test_default_workers_are_the_usable_cpus_whatever_the_load(monkeypatch):
    monkeypatch.setattr(drv.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3}, raising=False)
    for load in (0.0, 1.2, 9.0):
        monkeypatch.setattr(drv.os, "getloadavg", lambda load=load: (load, load, load), raising=False)
        assert drv._workers(None) == 4, load
    monkeypatch.setattr(drv.os, "sched_getaffinity", lambda pid: {0}, raising=False)
    assert drv._workers(None) == 1
    assert drv._workers(3) == 3 and drv._workers(1) == 1 and drv._workers(0) == 1


def test_cold_cache_compiles_the_kernel_groups_beside_the_first_module(chain, monkeypatch, tmp_path, capsys):
    """With the cache empty, a kernel group the chosen modules use compiles in a worker of its own while
    the first module runs alone (one of AFTER_FIRST after it); the module that uses it starts only after it."""
    mark = tmp_path / "compiled"

    def group():
        time.sleep(0.5)
        mark.write_text("yes")

    def user(results_dir):
        ok = mark.exists()
        return [ReportRow("U", "uses the group", "yes", "yes" if ok else "no", "", ok)]

    _fake(monkeypatch, "fig5_u", user)
    monkeypatch.setattr(drv, "discover", lambda: chain + ["fig5_u"])
    monkeypatch.setattr(drv, "KERNELS", {"fig5_u": ("g",), "fig4_o": ("h",)})
    monkeypatch.setattr(drv, "AFTER_FIRST", frozenset({"h"}))
    monkeypatch.setattr(drv.compile_pass, "GROUPS", {"g": group, "h": lambda: None})
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "empty-cache"))
    (tmp_path / "empty-cache").mkdir()
    assert drv.main(["--results", str(tmp_path / "r"), "--jobs", "3"]) == 0
    lines = [ln.strip() for ln in capsys.readouterr().err.splitlines() if ln.strip().startswith(("==", "[", "kernels"))]
    assert lines[0] == "== kernels g (compiling)" and lines[1].startswith("== fig1_w")   # together, first
    assert lines[2].startswith("[1/5] fig1_w")              # no other module started before the first ended
    assert lines.index("== kernels h (compiling)") > 2                     # a group of AFTER_FIRST: after it
    assert next(i for i, ln in enumerate(lines) if ln.startswith("== fig4_o")) > lines.index("kernels h: 0.0 s")
    started = next(i for i, ln in enumerate(lines) if ln.startswith("== fig5_u"))
    assert started > next(i for i, ln in enumerate(lines) if ln.startswith("kernels g: "))
    assert "| U | uses the group | yes | yes |  | pass |" in (tmp_path / "r" / "REPORT.md").read_text()
    # with the cache filled there is no compile pass: the module runs without the group's work
    (tmp_path / "empty-cache" / "x.nbi").write_bytes(b"")
    mark.unlink()
    assert drv.main(["--results", str(tmp_path / "r"), "--jobs", "3"]) == 0
    assert "== kernels" not in capsys.readouterr().err
    assert "| U | uses the group | yes | no |  | **FAIL** |" in (tmp_path / "r" / "REPORT.md").read_text()
