"""Partial results survive: checkpoints during branch discovery, Ctrl-C and SIGTERM leave a valid result file
marked incomplete with what was computed so far, numerical stops are marked incomplete, and `kill -9` at
random moments leaves no file, the previous complete one or the last checkpoint -- never a broken one.

The kill -9 trials run 5 times by default; `F4BIF_FAULTS=long` runs 100 (README, "Testing")."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

from f4bif.cli import main
from f4bif.io.hdf5 import read_results
from f4bif.io.points import points_json
from f4bif.runs import continue_
from test_cli import CASE, ToyTwoBranches

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TESTS = os.path.join(ROOT, "tests")
DISCOVER = CASE.replace("labels: {\"0\": A}}", "labels: {\"0\": A, \"1\": B}, discover: true, "
                        "discovery: {n_seeds: 12, n_par: 2, bounds: {p: [-60, 180]}}}")
N_SEEDS = 24
LONG = os.environ.get("F4BIF_FAULTS", "") == "long"

# `f4bif continue` with discovery on the two-branch toy in a subprocess: every seed's Newton solve slowed by
# `sleep` s (so that signals land inside the discovery), a marker file touched at seed `mark_at`, a
# checkpoint at every seed where a branch is new (CHECKPOINT_EVERY_S = `every`).
SCRIPT = """
import os, signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)     # even where the parent ignores SIGINT
sys.path.insert(0, {tests!r})
from f4bif.runs import build, continue_
from f4bif.continuation import discovery
from test_cli import ToyTwoBranches
build.build_aircraft = lambda case: ToyTwoBranches()
continue_.CHECKPOINT_EVERY_S = {every}
real, calls = discovery.damped_newton, [0]
def slow(*a, **k):
    calls[0] += 1
    if calls[0] == {mark_at}:
        open({marker!r}, "w").close()
    time.sleep({sleep})
    return real(*a, **k)
discovery.damped_newton = slow
{pre}
from f4bif.cli import main
main(["--quiet", "continue", {case!r}, "--no-plots"])
"""


def _start(tmp_path, case, *, every=0.0, sleep=0.03, mark_at=10**9, pre="") -> tuple[subprocess.Popen, str]:
    marker = str(tmp_path / "marker")
    code = SCRIPT.format(tests=TESTS, every=every, sleep=sleep, mark_at=mark_at, marker=marker, case=str(case),
                         pre=pre)
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""),
               OMP_NUM_THREADS="1", MPLBACKEND="Agg")
    p = subprocess.Popen([sys.executable, "-c", code], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    return p, marker


def _wait_for(path: str, p: subprocess.Popen, timeout: float = 120.0) -> None:
    t_end = time.monotonic() + timeout
    while not os.path.exists(path):
        assert p.poll() is None, p.communicate()
        assert time.monotonic() < t_end, "marker never written"
        time.sleep(0.01)


def _valid(h5) -> object:
    """The result file read back (it must read), with its completeness consistent."""
    res = read_results(h5)
    assert res.branches and res.branches[0].id == "0"
    if res.complete:
        assert "incomplete_reason" not in res.meta
    else:
        assert res.incomplete_reason
    return res


# ---------------------------------------------------------------- Ctrl-C and SIGTERM during discovery
@pytest.mark.parametrize("sig, code, words", [(signal.SIGINT, 130, "interrupted by Ctrl-C"),
                                              (signal.SIGTERM, 143, "terminated (SIGTERM)")])
def test_signal_during_discovery_keeps_the_branches_found(sig, code, words, write_case, tmp_path):
    case = write_case(DISCOVER)
    p, marker = _start(tmp_path, case, every=1e9, mark_at=N_SEEDS - 2)   # no checkpoint: only the interrupt writes
    _wait_for(marker, p)
    p.send_signal(sig)
    out, err = p.communicate(timeout=120)
    assert p.returncode == code, (p.returncode, err[-3000:])
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "written to" in err and "marked incomplete" in err, err
    h5 = tmp_path / "results" / "toy.h5"
    res = _valid(h5)
    assert not res.complete
    assert res.incomplete_reason.startswith(f"{words} after ")
    assert f"of {N_SEEDS} seeds of branch discovery" in res.incomplete_reason
    assert [b.id for b in res.branches] == ["0", "1"]                   # the isolated branch was found before
    assert res.branch("B").n_points > 10
    assert sorted(os.listdir(h5.parent)) == ["toy.h5"]                 # no temporary file, no lock left


def test_checkpoints_during_discovery_then_a_complete_file(use_aircraft, write_case, tmp_path, monkeypatch):
    use_aircraft(ToyTwoBranches)
    case = write_case(DISCOVER)
    monkeypatch.chdir(tmp_path)
    assert CliRunner().invoke(main, ["--quiet", "continue", str(case), "--no-plots"]).exit_code == 0
    plain = read_results(tmp_path / "results" / "toy.h5")
    assert plain.complete and plain.meta["complete"]

    seen = []
    real = continue_.write_results

    def recorded(path, **kw):
        out = real(path, **kw)
        res = read_results(path)
        seen.append((res.complete, res.incomplete_reason, [b.id for b in res.branches]))
        return out

    monkeypatch.setattr(continue_, "CHECKPOINT_EVERY_S", 0.0)
    monkeypatch.setattr(continue_, "write_results", recorded)
    r = CliRunner().invoke(main, ["--quiet", "continue", str(case), "--no-plots"])
    assert r.exit_code == 0, r.output
    assert len(seen) >= 3
    for complete, reason, ids in seen[:-1]:
        assert not complete and reason.startswith("checkpoint: after ") and "seeds of branch discovery" in reason
        assert ids[0] == "0"
    assert seen[0][2] == ["0"] and seen[-2][2] == ["0", "1"]
    assert seen[-1] == (True, "", ["0", "1"])
    final = read_results(tmp_path / "results" / "toy.h5")
    assert points_json(final.branches, final.periodic) == points_json(plain.branches, plain.periodic)
    for a, b in zip(final.branches, plain.branches):
        np.testing.assert_array_equal(a.states, b.states)


def test_file_size_limit_during_a_checkpoint_one_line_exit_3_old_file_kept(write_case, tmp_path):
    case = write_case(DISCOVER)
    p, _ = _start(tmp_path, case, sleep=0.0)
    assert p.wait(timeout=300) == 0
    h5 = tmp_path / "results" / "toy.h5"
    before = h5.read_bytes()
    p, _ = _start(tmp_path, case, sleep=0.0,
                  pre="import resource; resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))")
    _, err = p.communicate(timeout=300)
    assert p.returncode == 3, (p.returncode, err[-3000:])
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1 and err.startswith("error: "), err
    assert "file-size limit" in err
    assert h5.read_bytes() == before
    assert sorted(os.listdir(h5.parent)) == ["toy.h5"]


# ---------------------------------------------------------------- kill -9 at random moments
def test_kill_9_at_random_moments_never_leaves_a_broken_file(write_case, tmp_path):
    case = write_case(DISCOVER)
    h5 = tmp_path / "results" / "toy.h5"
    t0 = time.monotonic()
    p, _ = _start(tmp_path, case)
    _, err = p.communicate(timeout=300)
    span = time.monotonic() - t0
    assert p.returncode == 0, err[-3000:]
    assert _valid(h5).complete
    rng = random.Random(20261217)
    outcomes = {"absent": 0, "complete": 0, "checkpoint": 0}
    for trial in range(100 if LONG else 5):
        if trial % 2 == 0 and h5.exists():
            h5.unlink()                        # half the trials start without a previous result
        before = h5.read_bytes() if h5.exists() else None
        p, _ = _start(tmp_path, case)
        time.sleep(rng.uniform(0.2, span))
        p.kill()
        p.communicate(timeout=60)
        if not h5.exists():
            assert before is None
            outcomes["absent"] += 1
            continue
        res = _valid(h5)
        if res.complete:
            outcomes["complete"] += 1          # the previous file, or this run's final one
        else:
            assert res.incomplete_reason.startswith("checkpoint: ")
            outcomes["checkpoint"] += 1
    # the next run cleans what the killed ones left (temporary files, a lock of a dead process)
    p, _ = _start(tmp_path, case, sleep=0.0)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err[-3000:]
    assert _valid(h5).complete
    print("kill -9 outcomes:", outcomes)
    assert sorted(os.listdir(h5.parent)) == ["toy.h5"], outcomes


# ---------------------------------------------------------------- periodic and simulate
PERIODIC_CASE = """\
name: toy
controls: {delta_stab: 3}
free_parameter: {name: delta_stab, min: -21, max: 9}
start: {trim: {guess: {p: 0}}}
continuation: {ds: 0.01, ds_max: 0.05, max_steps: 100, labels: {"0": A}}
periodic:
  ntst: 20
  ds: 0.05
  ds_max: 0.2
  max_steps: 60
"""


def test_ctrl_c_during_a_periodic_family_keeps_its_orbits(use_aircraft, write_case, tmp_path, monkeypatch):
    from test_periodic_cli import ToyAircraft as PeriodicToy
    from f4bif.periodic import continue_ as pc

    use_aircraft(PeriodicToy)
    case = write_case(PERIODIC_CASE)
    real, calls = pc.OrbitTracer.after_step, [0]

    def interrupted(self, points, ds):
        calls[0] += 1
        if calls[0] == 7:
            raise KeyboardInterrupt
        return real(self, points, ds)

    monkeypatch.setattr(pc.OrbitTracer, "after_step", interrupted)
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(main, ["--quiet", "periodic", str(case), "--no-plots"])
    assert r.exit_code == 130, r.output
    assert "interrupted: the equilibrium branch and 1 periodic family written to" in r.stderr, r.stderr
    res = read_results(tmp_path / "results" / "toy.h5")
    assert not res.complete
    assert res.incomplete_reason == "interrupted by Ctrl-C after 0 periodic families and 8 orbits of family P0"
    assert [b.id for b in res.branches] == ["0"] and [f.id for f in res.periodic] == ["P0"]
    assert res.periodic[0].n_points == 8 and res.periodic[0].stop_reason == "interrupted"


def test_ctrl_c_during_a_simulation_keeps_the_finished_segments(write_case, tmp_path, monkeypatch):
    from test_simulate_cli import CASE as SIM_CASE
    from f4bif.simulate import integrate
    from f4bif.simulate.store import read_simulation

    case = write_case(SIM_CASE.replace("OUT", str(tmp_path / "sim.h5")))
    real, calls = integrate._SingleRun._segment, [0]

    def interrupted(self, t_end):
        calls[0] += 1
        if calls[0] == 3:
            raise KeyboardInterrupt
        return real(self, t_end)

    monkeypatch.setattr(integrate._SingleRun, "_segment", interrupted)
    r = CliRunner().invoke(main, ["--quiet", "simulate", str(case), "--no-plots"])
    assert r.exit_code == 130, r.output
    assert "interrupted: the time history so far written to" in r.stderr, r.stderr
    res = read_results(tmp_path / "sim.h5")
    assert not res.complete and res.incomplete_reason.startswith("interrupted by Ctrl-C at t = ")
    back = read_simulation(res)
    assert back.status == -3 and back.message.startswith("interrupted at t = ")
    assert 0 < back.t[-1] < 3 and back.t.size > 2


def test_ctrl_c_during_the_main_continuation_keeps_its_points(toy_two, write_case, tmp_path, monkeypatch):
    from f4bif.continuation import curve

    case = write_case(CASE)
    real, calls = curve.CurveTracer.after_step, [0]

    def interrupted(self, points, ds):
        calls[0] += 1
        if calls[0] == 30:
            raise KeyboardInterrupt
        return real(self, points, ds)

    monkeypatch.setattr(curve.CurveTracer, "after_step", interrupted)
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(main, ["--quiet", "continue", str(case), "--no-plots"])
    assert r.exit_code == 130, r.output
    assert "interrupted: the 32 points of branch 0 so far written to" in r.stderr, r.stderr
    res = read_results(tmp_path / "results" / "toy.h5")
    assert not res.complete
    assert res.incomplete_reason == "interrupted by Ctrl-C during the continuation of branch 0 (32 points)"
    b = res.branches[0]
    assert b.n_points == 32 and b.label == "A" and "-1: interrupted" in b.stop_reason


@pytest.fixture
def toy_two(use_aircraft):
    use_aircraft(ToyTwoBranches)
