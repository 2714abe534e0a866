"""The figures driver: discovery, selection by number, REPORT.md, non-zero exit when a module raises."""

from __future__ import annotations

import sys
import types

import pytest

import f4bif.figures.__main__ as drv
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
    assert drv.main(["--results", str(tmp_path), "fig10"]) == 0
    text = (tmp_path / "REPORT.md").read_text()
    assert "T7" in text and "T1 " not in text
    assert drv.main(["--results", str(tmp_path), "fig1"]) == 0
    text = (tmp_path / "REPORT.md").read_text()
    assert "T7" in text and "| T1 |" in text              # fig10's rows kept
    assert [c[0] for c in fakes] == ["fig10_all", "fig1_ok"]


def test_render_empty():
    assert "no figure module has reported yet" in render({})
