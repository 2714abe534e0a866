"""`f4bif export-auto CASE DIR` from the command line: files written, AUTO-07p runs them as the README says."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.auto07p.parser import read_b
from f4bif.auto07p.runner import AUTO_DIR, auto_available
from f4bif.cli import main

pytestmark = pytest.mark.auto07p
needs_auto = pytest.mark.skipif(not auto_available(),
                                reason="AUTO-07p not installed (auto-07p, gfortran; `make test` installs them)")
ROOT = Path(__file__).resolve().parent.parent

CASE = """name: {name}
model: {{order: 8, interpolation: cubic}}
controls: {{delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}}
free_parameter: {{name: delta_stab, min: -21, max: 9}}
start:
  trim: {{alpha_guess_deg: 8, guess: {{V: 120}}}}
continuation: {{ds: 0.01, ds_max: 0.1, max_steps: 600}}
{extra}"""


def _export(tmp_path, name="sym", extra=""):
    case = tmp_path / f"{name}.yaml"
    case.write_text(CASE.format(name=name, extra=extra))
    res = CliRunner().invoke(main, ["export-auto", str(case), str(tmp_path / "auto")])
    return res


def _run_like_readme(d: Path, name: str, suffix: str = "") -> list:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    subprocess.run(["gcc", "-O2", f"-I{AUTO_DIR}/include", "-c", f"{name}.c"], cwd=d, check=True)
    objs = [str(p) for p in sorted((AUTO_DIR / "lib").glob("*.o"))]
    subprocess.run(["gfortran", "-fopenmp", f"{name}.o", "-o", f"{name}.exe", *objs, f"-L{AUTO_DIR}/lib", "-lauto_c"],
                   cwd=d, check=True)
    cfile = d / (f"c.{name}" + (f".{suffix}" if suffix else ""))
    subprocess.run([f"./{name}.exe"], stdin=cfile.open(), cwd=d, env=env, check=True, capture_output=True)
    return read_b(d / "fort.7")


@needs_auto
def test_export_auto_cli_writes_a_runnable_model(tmp_path):
    res = _export(tmp_path)
    assert res.exit_code == 0, res.output
    d = tmp_path / "auto"
    assert sorted(p.name for p in d.iterdir()) == ["README.txt", "c.sym", "c.sym.m", "sym.c"]
    assert "ICP=[1, 6, 7]" in (d / "c.sym").read_text()
    assert "DS=-0.01" in (d / "c.sym.m").read_text()
    br = _run_like_readme(d, "sym", "m")[0]
    assert br.code[0] == 9 and br.column("PAR(7)")[0] == pytest.approx(-2.0, abs=1e-9)
    hb = [i for i, c in enumerate(br.code) if c == 3]
    assert len(hb) == 1
    # the Hopf point of the symmetric branch, with alpha in degrees in PAR(6)
    assert -21.0 < br.column("PAR(7)")[hb[0]] < -2.0
    assert br.column("PAR(6)")[hb[0]] == pytest.approx(np.degrees(br.column("U(4)")[hb[0]]), rel=1e-8)


def test_export_auto_cli_bad_input(tmp_path):
    case = tmp_path / "nofree.yaml"
    case.write_text("name: nofree\nmodel: {order: 8}\nstart: {trim: {alpha_guess_deg: 8}}\n")
    res = CliRunner().invoke(main, ["export-auto", str(case), str(tmp_path / "out")])
    assert res.exit_code == 2
    assert "free_parameter" in res.output
    assert not (tmp_path / "out").exists()


@needs_auto
def test_export_auto_cli_with_schedule(tmp_path):
    sched = tmp_path / "sched.csv"
    a = np.linspace(18.6, 40.0, 12)
    rows = "".join(f"{float(x)!r},{float(0.5 * (x - 18.6))!r}\n" for x in a)
    sched.write_text("# kind: cubic\nalpha,delta_tv\n" + rows)
    extra = f"schedules:\n  - {{control: delta_tv, state: alpha, table: {sched}}}\n"
    res = _export(tmp_path, "sch", extra)
    assert res.exit_code == 0, res.output
    src = (tmp_path / "auto" / "sch.c").read_text()
    assert "schedule delta_tv(alpha)" in src and "Schedules: delta_tv(alpha)" in src
    br = _run_like_readme(tmp_path / "auto", "sch", "m")[0]
    assert br.code[0] == 9 and len(br.pt) > 10
