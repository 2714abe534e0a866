"""Hostile input and a hostile environment: bounded case files, output paths checked before any work,
validating readers, disk full, signals, file modes, stale temporaries and locks, honest exit codes."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

from f4bif import files
from f4bif.errors import CaseError
from f4bif.io.case import load_case, load_case_text
from f4bif.io.hdf5 import write_results
from test_cli import CASE, ToyAircraft
from test_hdf5 import make_branch, make_periodic

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def toy(use_aircraft):
    use_aircraft(ToyAircraft)


def _one_line(r, code=2):
    assert r.exit_code == code, r.output
    assert "Traceback" not in r.output
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    return r.stderr


# ---------------------------------------------------------------- 1. bounded input
def _laughs() -> str:
    lines = ['a0: &a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\ndescription: *a9\n"


HOSTILE = {
    "laughs": (_laughs(), "aliases expand to more than"),
    "recursive": ("description: &a [*a]\n", "recursive YAML alias"),
    "deep": ("description: " + "[" * 20000 + "]" * 20000 + "\n", "nesting"),
    "deep_block": ("description:\n" + "".join(" " * i + f"k{i}:\n" for i in range(1, 80)), "nesting deeper"),
    "wide": ("description: [" + ",".join(["1"] * 20000) + "]\n", "more than 10,000 items"),
    "wide_map": ("description: {" + ",".join(f"k{i}: 1" for i in range(20000)) + "}\n", "more than 10,000"),
    "huge_string": ("description: '" + "x" * 60_000_000 + "'\n", "larger than 1,000,000 bytes"),
    "binary": (b"name: \xff\xfe\x00\x01\n", "not UTF-8 text"),
}


@pytest.mark.parametrize("kind", sorted(HOSTILE))
def test_hostile_yaml_refused_quickly(kind, tmp_path, run_cli):
    text, msg = HOSTILE[kind]
    p = tmp_path / "bad.yaml"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    t0 = time.process_time()              # CPU time: the machine may be shared
    with pytest.raises(CaseError, match=msg) as ei:
        load_case(p)
    assert time.process_time() - t0 < 1.0
    assert str(p) in str(ei.value) and len(str(ei.value)) < 400
    r = run_cli(["check", "--no-model", str(p)], tmp_path)
    assert msg in _one_line(r)


def test_long_wrong_value_is_cut_in_the_message():
    with pytest.raises(CaseError) as ei:
        load_case_text("name: [" + ",".join(["1"] * 5000) + "]\n", file="c.yaml")
    assert len(str(ei.value)) < 300 and "5000 items" in str(ei.value)


def test_aliases_within_the_bound_still_work():
    c = load_case_text("controls: &c {delta_stab: -3}\nfree_parameter: {name: delta_stab, min: -10, max: 0}\n"
                       "start: {trim: {alpha_guess_deg: 5}}\n", file="c.yaml")
    assert c.controls["delta_stab"] == pytest.approx(-3 * np.pi / 180)


# ---------------------------------------------------------------- 2. paths before work
@pytest.mark.parametrize("output, key", [
    ("{dir: ../../etc}", "output.dir"),
    ("{h5: /etc/evil.h5}", "output.h5"),
    ("{h5: ../../evil.h5}", "output.h5"),
])
def test_outside_paths_refused_unless_allowed(output, key, write_case, tmp_path, run_cli):
    sub = tmp_path / "a" / "b"
    sub.mkdir(parents=True)
    case = sub / "case.yaml"
    case.write_text(CASE.replace("output:\n", f"output: {output}\n").split("\n  plots")[0] + "\n")
    r = run_cli(["check", "--no-model", str(case)], sub)
    assert f"`{key}`" in _one_line(r) and "--allow-outside" in r.stderr
    r = run_cli(["check", "--no-model", "--allow-outside", str(case)], sub)
    assert r.exit_code == 0, r.output
    r = run_cli(["check", "--no-model", "--output-dir", str(tmp_path / "out"), str(case)], sub)
    assert r.exit_code == 0, r.output


def test_name_is_sanitised(tmp_path):
    c = load_case_text(CASE.replace("name: toy", "name: ../../evil"), file=str(tmp_path / "c.yaml"))
    assert os.path.dirname(c.output_h5) == "results" and "/" not in os.path.basename(c.output_h5)
    assert not os.path.basename(c.output_h5).startswith(".")


def test_result_path_a_directory_refused_before_work(toy, write_case, tmp_path, run_cli, monkeypatch):
    case = write_case(CASE)
    (tmp_path / "results" / "toy.h5").mkdir(parents=True)
    assert "is a directory" in _one_line(run_cli(["check", "--no-model", str(case)], tmp_path))
    from f4bif.runs import continue_

    def never(*a, **k):
        raise AssertionError("computed before the output path was checked")

    monkeypatch.setattr(continue_, "continue_equilibrium", never)
    assert "is a directory" in _one_line(run_cli(["continue", str(case)], tmp_path))


def test_bad_plot_suffix_refused_before_anything_is_written(toy, write_case, tmp_path, run_cli):
    case = write_case(CASE.replace("{x: delta_stab, y: p}", "{x: delta_stab, y: p, file: p.bogusext}")
                      .replace("output:\n", "output:\n  h5: out.h5\n"))
    assert "p.bogusext" in _one_line(run_cli(["check", "--no-model", str(case)], tmp_path))
    assert "plot file must end" in _one_line(run_cli(["continue", str(case)], tmp_path))
    assert sorted(os.listdir(tmp_path)) == ["case.yaml"]


def test_plot_command_checks_its_output_first(tmp_path, run_cli):
    h5 = tmp_path / "r.h5"
    write_results(h5, branches=[make_branch("0")])
    assert "--output" in _one_line(run_cli(["plot", str(h5), "--x", "delta_stab", "--y", "alpha", "-o",
                                            "x.bogusext"], tmp_path))


# ---------------------------------------------------------------- 3. disk full / file-size limit
SCRIPT = """
import os, resource, sys
sys.path.insert(0, {tests!r})
from f4bif.runs import build
from test_cli import ToyAircraft
build.build_aircraft = lambda case: ToyAircraft()
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
from f4bif.cli import main
main(["--quiet", "continue", {case!r}, "--no-plots"])
"""


def test_file_size_limit_one_line_exit_3_old_file_kept(toy, write_case, tmp_path, run_cli):
    case = write_case(CASE.replace("max_steps: 200", "max_steps: 400"))
    assert run_cli(["--quiet", "continue", str(case), "--no-plots"], tmp_path).exit_code == 0
    h5 = tmp_path / "results" / "toy.h5"
    before = h5.read_bytes()
    limit = 16 * 1024
    assert len(before) > limit
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.run([sys.executable, "-c", SCRIPT.format(tests=os.path.join(ROOT, "tests"), limit=limit,
                                                            case=str(case))],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 3, (p.returncode, p.stderr[-2000:])
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert p.stderr.startswith("error: ")
    assert h5.read_bytes() == before
    assert sorted(os.listdir(h5.parent)) == ["toy.h5"]


def test_os_error_while_writing_exit_3(toy, write_case, tmp_path, run_cli, monkeypatch):
    case = write_case(CASE)
    from f4bif.io import hdf5

    def full(root, b):
        raise OSError(28, "No space left on device", "results/toy.h5")

    monkeypatch.setattr(hdf5, "_write_branch", full)
    err = _one_line(run_cli(["continue", str(case), "--no-plots"], tmp_path), code=3)
    assert "No space left on device" in err
    assert not (tmp_path / "results").exists() or os.listdir(tmp_path / "results") == []


# ---------------------------------------------------------------- 4. readers that validate
def _damage(path, how):
    with h5py.File(path, "a") as f:
        b = f["branches/0"]
        if how == "no_states":
            del b["states"]
        elif how == "no_attr":
            del b.attrs["state_names"]
        elif how == "bad_json":
            b.attrs["options"] = "{not json"
        elif how == "bad_order":
            f["branches"].attrs["order"] = np.array(["0", "nope"], dtype=h5py.string_dtype())
        elif how == "bad_type":
            del b["special_points/type"]
            b["special_points"].create_dataset("type", data=["XX", "LP"], dtype=h5py.string_dtype())
        elif how == "short_states":
            s = b["states"][()]
            del b["states"]
            b.create_dataset("states", data=s[:3])
        elif how == "no_case":
            del f["case"]
        elif how == "periodic_profiles":
            del f["periodic"][list(f["periodic"])[0]]["profiles"]
        elif how == "count":
            b["special_points"].attrs["count"] = 9


DAMAGE = {"no_states": "branches/0/states", "no_attr": "state_names", "bad_json": "bad JSON",
          "bad_order": "nope", "bad_type": "unknown point type", "short_states": "shape",
          "no_case": "case", "periodic_profiles": "/profiles", "count": "shape"}


@pytest.mark.parametrize("how", sorted(DAMAGE))
@pytest.mark.parametrize("command", ["points", "plot"])
def test_damaged_result_one_line_exit_2(how, command, tmp_path, run_cli):
    h5 = tmp_path / "r.h5"
    write_results(h5, branches=[make_branch("0")], periodic=[make_periodic()])
    _damage(h5, how)
    args = [command, str(h5)] + (["--x", "delta_stab", "--y", "alpha"] if command == "plot" else [])
    err = _one_line(run_cli(args, tmp_path))
    assert str(h5) in err and DAMAGE[how] in err
    assert sorted(os.listdir(tmp_path)) == ["r.h5"]


def test_damaged_equilibria_for_periodic_and_simulate(tmp_path, run_cli):
    h5 = tmp_path / "eq.h5"
    write_results(h5, branches=[make_branch("0")], periodic=[make_periodic()])
    _damage(h5, "no_states")
    case = tmp_path / "c.yaml"
    case.write_text(textwrap.dedent(f"""\
        controls: {{delta_stab: -3}}
        free_parameter: {{name: delta_stab, min: -10, max: 0}}
        start: {{from_result: {{file: {h5}}}}}
        periodic: {{equilibria: {h5}}}
        """))
    err = _one_line(run_cli(["periodic", str(case), "--no-plots"], tmp_path))
    assert "branches/0/states" in err
    assert sorted(os.listdir(tmp_path)) == ["c.yaml", "eq.h5"]


def test_binary_schedule_table_one_line(tmp_path, run_cli):
    (tmp_path / "s.csv").write_bytes(b"alpha,delta_tv\n\xff\xfe\x00\n")
    case = tmp_path / "c.yaml"
    case.write_text(CASE + "schedules: [{control: delta_tv, state: alpha, table: s.csv}]\n")
    assert "not UTF-8" in _one_line(run_cli(["check", "--no-model", str(case)], tmp_path))


@pytest.mark.parametrize("content", [b"mass: [1, 2\n", b"\xff\xfe\x00binary"])
def test_bad_aircraft_yaml_one_line(content, tables, tmp_path, run_cli):
    import shutil
    t = tmp_path / "tables"
    shutil.copytree(tables, t)
    (t / "aircraft.yaml").write_bytes(content)
    case = tmp_path / "c.yaml"
    case.write_text(f"model: {{aero_tables: {t}}}\n")
    err = _one_line(run_cli(["check", str(case)], tmp_path))
    assert "aircraft" in err or "UTF-8" in err


# ---------------------------------------------------------------- 5. signals, modes, stale temporaries
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_hdf5_write_stops_cleanly(sig, code, toy, write_case, tmp_path, run_cli, monkeypatch):
    case = write_case(CASE)
    assert run_cli(["--quiet", "continue", str(case), "--no-plots"], tmp_path).exit_code == 0
    h5 = tmp_path / "results" / "toy.h5"
    before = h5.read_bytes()
    from f4bif.io import hdf5
    real = hdf5._write_branch

    def signalled(root, b):
        signal.raise_signal(sig)         # to this thread (not to a helper thread), in the middle of the write
        real(root, b)

    monkeypatch.setattr(hdf5, "_write_branch", signalled)
    r = run_cli(["continue", str(case), "--no-plots"], tmp_path)
    assert r.exit_code == code and ("interrupted" in r.stderr or "terminated" in r.stderr), r.output
    assert "Exception ignored" not in r.output
    assert h5.read_bytes() == before
    assert sorted(p.name for p in h5.parent.iterdir()) == ["toy.h5"]


def test_replaced_file_keeps_its_mode_new_file_gets_umask(tmp_path):
    p = tmp_path / "a.txt"
    files.write_text(p, "x")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o666 & ~mask
    os.chmod(p, 0o640)
    files.write_text(p, "y")
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o640


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_stale_temporaries_and_lock_of_a_dead_writer_are_cleaned(tmp_path):
    p = tmp_path / "r.h5"
    dead = _dead_pid()
    for n in (f".r.h5.{dead}.abc123.h5.tmp", ".r.h5.lock"):
        (tmp_path / n).write_text(f"{dead}\n")
    (tmp_path / f".r.h5.{os.getppid()}.keep.h5.tmp").write_text("live writer")
    write_results(p, branches=[make_branch("0")])
    assert sorted(os.listdir(tmp_path)) == [f".r.h5.{os.getppid()}.keep.h5.tmp", "r.h5"]


# ---------------------------------------------------------------- 6. exit codes, absurd settings
def test_numerical_stop_exit_4_result_written(toy, write_case, tmp_path, run_cli, monkeypatch):
    case = write_case(CASE)
    from f4bif.runs import continue_
    real = continue_.continue_equilibrium

    def stalls(*a, **k):
        b = real(*a, **k)
        b.stop_reason = "-1: p_min (-0.366519) reached; +1: step below ds_min (1e-06): Newton did not converge"
        return b

    monkeypatch.setattr(continue_, "continue_equilibrium", stalls)
    r = run_cli(["--quiet", "continue", str(case), "--no-plots"], tmp_path)
    assert r.exit_code == 4 and "numerical stop" in r.stderr, r.output
    from f4bif.io.hdf5 import read_results
    res = read_results(tmp_path / "results" / "toy.h5")
    assert not res.complete
    assert res.incomplete_reason == ("numerical stop on branch A: -1: p_min (-0.366519) reached; "
                                     "+1: step below ds_min (1e-06): Newton did not converge")


@pytest.mark.parametrize("reason, numerical", [
    ("+1: step below ds_min (1e-06): Newton failed", True),
    ("+1: step below ds_min (1e-06) at the bound of alpha", False),
    ("-1: p_min (-0.3) reached; +1: max_steps (500) reached", False),
    ("period became non-positive (-0.1)", True),
    ("closed loop", False),
])
def test_numerical_stop_classification(reason, numerical):
    from f4bif.runs.common import numerical_stop
    assert numerical_stop(reason) is numerical


@pytest.mark.parametrize("edit, key", [
    ("continuation: {ds: 1.0e-300, ds_min: 1.0e-301}", "continuation.ds"),
    ("model: {order: 10, sas: {yaw_rate_gain: 1.0e300}}", "model.sas.yaw_rate_gain"),
])
def test_absurd_settings_rejected(edit, key):
    text = CASE.split("continuation:")[0] + edit + "\n"
    with pytest.raises(CaseError, match=key.replace(".", r"\.")):
        load_case_text(text, file="c.yaml")


# ---------------------------------------------------------------- 7. a lock on the output
def test_second_writer_refused_while_the_first_holds_the_lock(toy, write_case, tmp_path, run_cli):
    case = write_case(CASE)
    (tmp_path / "results").mkdir()
    lock = tmp_path / "results" / ".toy.h5.lock"
    lock.write_text(f"{os.getppid()}\n")                  # a live process
    err = _one_line(run_cli(["continue", str(case), "--no-plots"], tmp_path))
    assert "being written by another f4bif process" in err
    with pytest.raises(files.OutputLocked):
        write_results(tmp_path / "results" / "toy.h5", branches=[make_branch("0")])
    lock.write_text(f"{_dead_pid()}\n")                    # stale: its writer died
    assert run_cli(["--quiet", "continue", str(case), "--no-plots"], tmp_path).exit_code == 0
    assert sorted(os.listdir(tmp_path / "results")) == ["toy.h5"]


def test_tailor_curve_and_modal_outputs_checked_before_work(tmp_path, run_cli):
    """`tailor --curve` and `--modal` refuse an output path that is a directory before computing anything."""
    from f4bif.io.hdf5 import write_results
    from f4bif.results import Branch
    import numpy as np
    res = tmp_path / "r.h5"
    write_results(res, branches=[Branch(id="0", parameter_name="delta_stab", state_names=("p",),
                                        parameter=np.zeros(2), states=np.zeros((2, 1)), arclength=np.zeros(2))])
    case = tmp_path / "c.yaml"
    case.write_text("name: c\ncontrols: {delta_stab: -2}\n")
    (tmp_path / "r_curve1.h5").mkdir()
    r = run_cli(["tailor", str(case), "--curve", str(res), "--label", "1"], tmp_path)
    assert r.exit_code == 2 and "directory" in r.output
    (tmp_path / "r_mode1.png").mkdir()
    r = run_cli(["tailor", str(case), "--modal", str(res), "--label", "1"], tmp_path)
    assert r.exit_code == 2 and "directory" in r.output
