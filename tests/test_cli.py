"""The CLI through click's test runner, on a toy system with a known Hopf point and fold."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from f4bif.continuation.system import ODESystem
from f4bif.units import DEG

C = 0.1      # fold of p' = mu + C - p^2 at mu = -C (rad)
OMEGA = 2.0  # Hopf of the (alpha, beta) normal form at mu = 0 with frequency OMEGA


class ToyAircraft:
    """Stand-in for Aircraft: p' = mu + C - p^2, Hopf normal form in (alpha, beta); mu = delta_stab."""

    state_names = ("p", "alpha", "beta")
    n = 3

    def as_system(self, free, controls, scale=1.0):
        names = ("delta_stab", "delta_a", "delta_r", "thrust", "delta_tv")
        jf = names.index(free)

        def f(x, par):
            mu = par[jf] * scale
            p, a, b = x[0], x[1], x[2]
            r2 = a * a + b * b
            return np.array([mu + C - p * p, mu * a - OMEGA * b - a * r2, OMEGA * a + mu * b - b * r2])

        par0 = np.array([controls[n] for n in names], float)
        par0[jf] /= scale
        return ODESystem(f, 3, 5, state_names=self.state_names, par_names=names,
                         meta={"par0": par0, "free": free, "scale": scale})


CASE = """\
name: toy
controls: {delta_stab: 3}
free_parameter: {name: delta_stab, min: -21, max: 9}
start: {trim: {guess: {p: 18}}}
continuation: {ds: 0.01, ds_max: 0.02, max_steps: 200, labels: {"0": A}}
output:
  plots: [{x: delta_stab, y: p}, {x: delta_stab, y: alpha}]
"""


@pytest.fixture
def toy(use_aircraft):
    use_aircraft(ToyAircraft)


def test_continue_points_plot(toy, write_case, tmp_path, run_cli):
    case = write_case(CASE)
    r = run_cli(["--quiet", "continue", str(case)], tmp_path)
    assert r.exit_code == 0, r.output
    h5 = tmp_path / "results" / "toy.h5"
    assert h5.is_file()
    assert (tmp_path / "results" / "toy_p_vs_delta_stab.png").stat().st_size > 1000
    assert (tmp_path / "results" / "toy_alpha_vs_delta_stab.png").is_file()

    r = run_cli(["points", str(h5), "--json"], tmp_path)
    assert r.exit_code == 0
    pts = json.loads(r.stdout)
    types = sorted(p["type"] for p in pts)
    assert "HB" in types and "LP" in types
    for p in pts:
        assert set(p) >= {"type", "branch", "index", "parameter", "state"}
        assert p["branch"] == "0" and p["label"] == "A"
        assert set(p["state"]) == {"p", "alpha", "beta"}
    # the branch passes the fold and crosses mu = 0 on both halves p = +-sqrt(C): two Hopf points
    hbs = [p for p in pts if p["type"] == "HB"]
    assert len(hbs) == 2 and len([p for p in pts if p["type"] == "LP"]) == 1
    assert sorted(np.sign(h["state"]["p"]) for h in hbs) == [-1, 1]
    for hb in hbs:
        assert hb["parameter"]["delta_stab"] == pytest.approx(0.0, abs=1e-6)          # degrees
        assert hb["frequency"] == pytest.approx(OMEGA, rel=1e-6)                       # rad/s
        assert abs(hb["state"]["p"]) == pytest.approx(math.sqrt(C) / DEG, rel=1e-6)    # deg/s
        assert hb["status"] == "located"
        assert hb["lyapunov"] < 0                                                      # supercritical
    lp = next(p for p in pts if p["type"] == "LP")
    assert lp["parameter"]["delta_stab"] == pytest.approx(-C / DEG, rel=1e-6)
    assert lp["state"]["p"] == pytest.approx(0.0, abs=1e-3)

    r = run_cli(["points", str(h5)], tmp_path)
    assert r.exit_code == 0
    lines = r.stdout.splitlines()
    assert lines[0].split()[:4] == ["BR", "PT", "TY", "LAB"]
    assert any(" HB " in ln and "omega=2" in ln for ln in lines)

    out = tmp_path / "d.png"
    r = run_cli(["plot", str(h5), "--x", "delta_stab", "--y", "p", "--y", "beta", "-o", str(out)], tmp_path)
    assert r.exit_code == 0 and out.stat().st_size > 1000


def _snapshot(d):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


@pytest.mark.parametrize("snippet,expect", [
    ("continuation: {ds: 0.01, ds_mx: 0.02}", "did you mean 'ds_max'"),
    ("continuation: {ds: 0.01, max_steps: many}", "must be an integer"),
    ("controls: {delta_stab: 30}", "outside its travel"),
    ("model: {aero_tables: missing_tables}", "not found"),
    ("continuation: {ds: [0.01", "YAML syntax error at line"),
])
def test_bad_case_exit_2_nothing_written(toy, write_case, tmp_path, snippet, expect, run_cli):
    base = CASE.replace('continuation: {ds: 0.01, ds_max: 0.02, max_steps: 200, labels: {"0": A}}\n', "")
    base = base.replace("controls: {delta_stab: 3}\n", "")
    case = write_case(base + snippet + "\n")
    before = _snapshot(tmp_path)
    for cmd in (["continue", str(case)], ["check", str(case)]):
        r = run_cli(cmd, tmp_path)
        assert r.exit_code == 2, r.output
        assert expect in r.stderr and str(case) in r.stderr
        assert "Traceback" not in r.output
        assert len(r.stderr.strip().splitlines()) == 1
        assert r.stdout == ""
    assert _snapshot(tmp_path) == before


def test_continue_needs_sections(toy, write_case, tmp_path, run_cli):
    case = write_case("model: {order: 8}\n")
    r = run_cli(["continue", str(case)], tmp_path)
    assert r.exit_code == 2 and "`free_parameter`: is required by `f4bif continue`" in r.stderr


def test_points_bad_file(tmp_path, run_cli):
    r = run_cli(["points", str(tmp_path / "none.h5")], tmp_path)
    assert r.exit_code == 2 and "result file not found" in r.stderr


def test_check_ok_and_help(write_case, tmp_path, run_cli):
    case = write_case(CASE)
    r = run_cli(["check", "--no-model", str(case)], tmp_path)
    assert r.exit_code == 0 and "ok (order 8" in r.stdout and "free delta_stab -21 ... 9 deg" in r.stdout
    for cmd in ("check", "continue", "points", "plot", "info"):
        r = run_cli([cmd, "--help"], tmp_path)
        assert r.exit_code == 0 and "Example: f4bif" in r.stdout


def test_info_states_reconstruction(tmp_path, run_cli):
    r = run_cli(["info", "--order", "7"], tmp_path)
    assert r.exit_code == 0, r.output
    assert "reconstruction" in r.stdout and "Mitchell" in r.stdout
    r = run_cli(["info", "--tables", str(tmp_path / "nope")], tmp_path)
    assert r.exit_code == 2 and "--tables" in r.stderr


def test_bad_table_file_named_by_check_and_info(tables, write_case, tmp_path, run_cli):
    """A table error from the model (a DataError) reaches the user as the same one line from `check` and
    `info`: the table file, its key and the value, exit status 2, no traceback."""
    import shutil
    d = tmp_path / "tabs"
    shutil.copytree(tables, d)
    f = d / "Cl_p.csv"
    f.write_text(f.read_text().replace("# units: 1/rad", "# units: furlongs", 1))
    line = (f"error: {f}: `units`: header `units` not understood for Cl_p (use 1/rad, 1/deg or 1) "
            "(got 'furlongs')")
    case = write_case(CASE + f"model: {{order: 8, aero_tables: {d}}}\n")
    for args in (["check", str(case)], ["info", "--tables", str(d)]):
        r = run_cli(args, tmp_path)
        assert r.exit_code == 2 and r.stderr.strip() == line, r.output
        assert "Traceback" not in r.output


class ToyTwoBranches(ToyAircraft):
    """p' = (mu + C - p^2)(p - P2): besides the fold branch, an isolated branch p = P2 for every mu."""

    P2 = 2.0

    def as_system(self, free, controls, scale=1.0):
        sys_ = super().as_system(free, controls, scale)
        f0 = sys_.f

        def f(x, par):
            out = f0(x, par)
            return np.array([out[0] * (x[0] - self.P2), out[1], out[2]])

        return ODESystem(f, 3, 5, state_names=sys_.state_names, par_names=sys_.par_names, meta=sys_.meta)


def test_continue_discover_finds_isolated_branch(use_aircraft, write_case, tmp_path, run_cli):
    use_aircraft(ToyTwoBranches)
    case = write_case(CASE.replace("labels: {\"0\": A}}", "labels: {\"0\": A, \"1\": B}, discover: true, "
                                   "discovery: {n_seeds: 12, n_par: 2, bounds: {p: [-60, 180]}}}"))
    r = run_cli(["--quiet", "continue", str(case), "--no-plots"], tmp_path)
    assert r.exit_code == 0, r.output
    from f4bif.io.hdf5 import read_results
    res = read_results(tmp_path / "results" / "toy.h5")
    assert [b.id for b in res.branches] == ["0", "1"]
    b = res.branch("B")
    np.testing.assert_allclose(b.states[:, 0], ToyTwoBranches.P2, rtol=1e-9)
    assert b.parameter.min() == pytest.approx(-21 * DEG) and b.parameter.max() == pytest.approx(9 * DEG)
    assert [sp.type.value for sp in b.special_points if sp.type.value == "HB"] == ["HB"]


class ToyTrimFails(ToyAircraft):
    def trim(self, u, x_guess=None):
        from f4bif.model import TrimError
        raise TrimError("trim (order 3): Newton stalled at residual 0.3")


def test_trim_error_exit_2_nothing_written(use_aircraft, write_case, tmp_path, run_cli):
    use_aircraft(ToyTrimFails)
    case = write_case(CASE)
    before = _snapshot(tmp_path)
    r = run_cli(["continue", str(case)], tmp_path)
    assert r.exit_code == 2 and r.stderr.startswith("error: trim (order 3): Newton stalled")
    assert _snapshot(tmp_path) == before


def test_start_from_result(toy, write_case, tmp_path, run_cli):
    case = write_case(CASE)
    assert run_cli(["--quiet", "continue", str(case), "--no-plots"], tmp_path).exit_code == 0
    h5 = tmp_path / "results" / "toy.h5"
    from f4bif.io.hdf5 import read_results
    first = read_results(h5).branches[0]
    text = CASE.replace("start: {trim: {guess: {p: 18}}}",
                        f"start: {{from_result: {{file: {h5}, branch: A, index: 7}}}}").replace("name: toy",
                                                                                          "name: toy2")
    case2 = write_case(text, "case2.yaml")
    r = run_cli(["--quiet", "continue", str(case2), "--no-plots"], tmp_path)
    assert r.exit_code == 0, r.output
    second = read_results(tmp_path / "results" / "toy2.h5").branches[0]
    assert second.options.get("scale") == 1.0
    # the second run starts at point 7 of the first: it is on the branch
    d = np.min(np.abs(second.parameter - first.parameter[7]) + np.abs(second.states[:, 0] - first.states[7, 0]))
    assert d < 1e-9
    bad = write_case(text.replace("index: 7", "index: 100000"), "case3.yaml")
    r = run_cli(["continue", str(bad)], tmp_path)
    assert r.exit_code == 2 and "start.from_result.index" in r.stderr


def test_plot_with_cycles_and_progress_off(tmp_path, run_cli):
    from test_hdf5 import make_branch, make_periodic
    from f4bif.cli._common import Progress
    from f4bif.io import hdf5
    from f4bif.plot import diagrams
    h5 = tmp_path / "r.h5"
    b = make_branch("0")
    b.stable = np.arange(b.n_points) < 3
    hdf5.write_results(h5, branches=[b], periodic=[make_periodic()])
    r = run_cli(["plot", str(h5), "--x", "delta_stab", "--y", "phi"], tmp_path)
    assert r.exit_code == 0, r.output
    assert (tmp_path / "r_phi_vs_delta_stab.png").stat().st_size > 1000
    r = run_cli(["plot", str(h5), "--x", "delta_stab", "--y", "alpah"], tmp_path)
    assert r.exit_code == 2 and "did you mean 'alpha'" in r.stderr
    res = hdf5.read_results(h5)
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    assert diagrams.draw(ax, res.branches, "delta_stab", "phi", res.periodic) == 2
    styles = {ln.get_linestyle() for ln in ax.lines if len(ln.get_xdata()) > 1}
    assert "-" in styles and "--" in styles          # stable solid, unstable dashed
    faces = [ln.get_markerfacecolor() for ln in ax.lines if ln.get_marker() == "o"]
    assert "none" in faces                           # open circles (HB, unstable cycles)
    plt.close(fig)
    assert Progress(3)._bar is None                  # stderr is not a terminal under pytest
    assert Progress(3, enabled=False)._bar is None


def test_continue_real_aircraft_short(write_case, tmp_path, run_cli):
    """The real path: Aircraft.from_config -> as_system -> trim -> continue_equilibrium -> HDF5."""
    case = write_case("""\
        name: short
        controls: {delta_stab: -2}
        free_parameter: {name: delta_stab, min: -21, max: 9}
        start: {trim: {alpha_guess_deg: 6, guess: {V: 150}}}
        continuation: {ds: 0.02, ds_max: 0.05, max_steps: 15}
        """)
    assert run_cli(["check", str(case)], tmp_path).exit_code == 0
    r = run_cli(["--quiet", "continue", str(case), "--no-plots"], tmp_path)
    assert r.exit_code == 0, r.output
    from f4bif.io.hdf5 import read_results
    from f4bif.model import Aircraft
    res = read_results(tmp_path / "results" / "short.h5")
    b = res.branches[0]
    assert b.n_points == 31 and b.state_names[3] == "alpha"
    # every point is an equilibrium of the aircraft at its control setting
    ac = Aircraft.from_config()
    for k in (0, 15, 30):
        u = ac.controls({"delta_stab": b.parameter[k]})
        assert np.max(np.abs(ac.f(b.states[k], u))) < 1e-8
    assert res.settings["controls"]["delta_stab"] == -2.0 and "name: short" in res.case_text


def test_check_schedule_file(write_case, tmp_path, run_cli):
    (tmp_path / "s.csv").write_text("# kind: cubic\n# start: 18.6\nalpha,delta_tv\n18.6,0\n30,9\n40,17.84\n")
    case = write_case(CASE + "schedules: [{control: delta_tv, state: alpha, table: s.csv}]\n")
    r = run_cli(["check", str(case)], tmp_path)
    assert r.exit_code == 0, r.output
    assert "1 schedule(s)" in r.stdout
    (tmp_path / "s.csv").write_text("# start: 50\nalpha,delta_tv\n18.6,0\n30,9\n40,17.84\n")
    r = run_cli(["check", str(case)], tmp_path)
    assert r.exit_code == 2 and "schedules[0]" in r.stderr and "start" in r.stderr


def test_check_reports_every_case(write_case, tmp_path, run_cli):
    good = write_case(CASE, "good.yaml")
    bad = write_case("model: {order: 9}\n", "bad.yaml")
    r = run_cli(["check", "--no-model", str(bad), str(good)], tmp_path)
    assert r.exit_code == 2
    assert "good.yaml: ok" in r.stdout
    assert "bad.yaml:1: `model.order`" in r.stderr and "(got 9)" in r.stderr


def test_mirror_branches_share_colour():
    from test_hdf5 import make_branch
    from f4bif.plot.diagrams import _mirror_groups
    bs = [make_branch("0"), make_branch("1", label=None), make_branch("2", label=None)]
    bs[2].id = "1m"
    g = _mirror_groups(bs)
    assert g["0"] == (0, "A") and g["1"] == (1, "1 (and mirror)") and g["1m"] == g["1"]


def test_interrupt_leaves_old_result(monkeypatch, toy, write_case, tmp_path, run_cli):
    case = write_case(CASE)
    assert run_cli(["--quiet", "continue", str(case), "--no-plots"], tmp_path).exit_code == 0
    h5 = tmp_path / "results" / "toy.h5"
    before = h5.read_bytes()
    from f4bif.io import hdf5

    def interrupted(root, b):
        raise KeyboardInterrupt

    monkeypatch.setattr(hdf5, "_write_branch", interrupted)
    r = run_cli(["continue", str(case), "--no-plots"], tmp_path)
    assert r.exit_code == 130 and "interrupted" in r.stderr
    assert h5.read_bytes() == before
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["toy.h5"]


def test_progress_bar_enabled(capsys):
    from f4bif.cli._common import Progress
    with Progress(3, desc="run", enabled=True) as bar:
        for stage in ("model", "continuation", "writing"):
            bar(stage)
        bar.close()
    err = capsys.readouterr().err
    assert "run" in err and "writing" in err
