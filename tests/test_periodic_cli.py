"""`f4bif periodic` end to end on a toy model with a subcritical Hopf point and a known fold of cycles."""

from __future__ import annotations

import json

import numpy as np
import pytest

from f4bif.continuation.system import ODESystem
from f4bif.io.hdf5 import read_results
from f4bif.units import DEG

OMEGA = 2.0   # (alpha, beta): r' = r (mu + r^2 - r^4), theta' = OMEGA; LPC at mu = -1/4 rad, r^2 = 1/2


class _ControlledAircraft:
    """Stand-in for Aircraft with states (p, alpha, beta) and `rhs(x, mu)`, mu the free control (rad)."""

    state_names = ("p", "alpha", "beta")
    n = 3

    def as_system(self, free, controls, scale=1.0):
        names = ("delta_stab", "delta_a", "delta_r", "thrust", "delta_tv")
        jf = names.index(free)

        def f(x, par):
            return self.rhs(np.asarray(x), par[jf] * scale)

        par0 = np.array([controls[n] for n in names], float)
        par0[jf] /= scale
        return ODESystem(f, 3, 5, state_names=self.state_names, par_names=names,
                         meta={"par0": par0, "free": free, "scale": scale})


class ToyAircraft(_ControlledAircraft):
    """p' = -p and the quintic Hopf normal form in (alpha, beta) with mu = delta_stab (rad)."""

    @staticmethod
    def rhs(x, mu):
        a, b = x[..., 1], x[..., 2]
        r2 = a * a + b * b
        g = mu + r2 - r2 * r2
        return np.stack([-x[..., 0], g * a - OMEGA * b, OMEGA * a + g * b], axis=-1)


CASE = """\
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
  portraits: [{x: beta, y: alpha}]
"""


@pytest.fixture
def toy(use_aircraft):
    use_aircraft(ToyAircraft)


def test_periodic_command_writes_branch_points_and_plots(toy, write_case, tmp_path, run_cli):
    case = write_case(CASE)
    r = run_cli(["--quiet", "periodic", str(case)], tmp_path)
    assert r.exit_code == 0, r.output
    assert "LPC" in r.output and "parameter left" in r.output
    h5 = tmp_path / "results" / "toy.h5"
    res = read_results(h5)
    assert len(res.branches) == 1 and len(res.periodic) == 1
    pb = res.periodic[0]
    assert pb.parameter_name == "delta_stab" and pb.source.endswith("HB0")
    np.testing.assert_allclose(pb.period, 2 * np.pi / OMEGA, rtol=1e-8)
    assert np.max(pb.trivial_multiplier_error) < 1e-6
    for k in (tmp_path / "results" / "toy_amplitude.png", tmp_path / "results" / "toy_alpha_vs_beta.png"):
        assert k.stat().st_size > 1000
    r = run_cli(["points", str(h5), "--json"], tmp_path)
    pts = json.loads(r.stdout)
    lpc = [p for p in pts if p["type"] == "LPC"]
    assert len(lpc) == 1 and lpc[0]["status"] == "located" and lpc[0]["branch"] == "P0"
    assert lpc[0]["parameter"]["delta_stab"] == pytest.approx(-0.25 / DEG, abs=1e-4)      # degrees
    assert lpc[0]["period"] == pytest.approx(np.pi, rel=1e-8)
    mu = [complex(*m) if isinstance(m, list) else complex(m) for m in lpc[0]["multipliers"]]
    assert abs(mu[0] - 1) < 1e-6 and abs(mu[1] - 1) < 1e-3       # trivial, and the fold's second +1


@pytest.mark.parametrize("snippet,expect", [
    ("  ntst: 1\n", "periodic.ntst"),
    ("  stop_on: [PD]\n  detect: [NS]\n", "periodic.stop_on"),
    ("  hopf: 3\n", "1 Hopf point"),
    ("  nstt: 3\n", "did you mean 'ntst'"),
    ("  min: 5\n  max: 2\n", "periodic.max"),
])
def test_bad_periodic_section_exits_2_and_writes_nothing(toy, write_case, tmp_path, snippet, expect, run_cli):
    text = CASE.replace("  ntst: 20\n", "") + snippet
    case = write_case(text)
    r = run_cli(["--quiet", "periodic", str(case)], tmp_path)
    assert r.exit_code == 2
    assert expect in r.output
    assert not (tmp_path / "results" / "toy.h5").exists()


def test_periodic_from_a_saved_equilibrium_result(toy, write_case, tmp_path, run_cli):
    eq_case = write_case(CASE.split("periodic:")[0].replace("name: toy", "name: eq"), name="eq.yaml")
    r = run_cli(["--quiet", "continue", str(eq_case), "--no-plots"], tmp_path)
    assert r.exit_code == 0, r.output
    saved = tmp_path / "results" / "eq.h5"
    text = CASE.replace("name: toy", "name: po").replace("periodic:\n", f"periodic:\n  equilibria: {saved}\n  branch: '0'\n")
    case = write_case(text, name="po.yaml")
    r = run_cli(["--quiet", "periodic", str(case), "--no-plots"], tmp_path)
    assert r.exit_code == 0, r.output
    pb = read_results(tmp_path / "results" / "po.h5").periodic[0]
    lpc = [sp for sp in pb.special_points if sp.type.value == "LPC"]
    assert len(lpc) == 1 and lpc[0].parameter["delta_stab"] == pytest.approx(-0.25, abs=1e-6)
    bad = write_case(CASE.replace("periodic:\n", "periodic:\n  branch: '0'\n"), name="bad.yaml")
    r = run_cli(["--quiet", "periodic", str(bad)], tmp_path)
    assert r.exit_code == 2 and "periodic.branch" in r.output


class RosslerAircraft(_ControlledAircraft):
    """Rossler (b = 0.2, c = 5.7) with a = delta_stab (rad): Hopf near a = 0.006, PD near a = 0.11."""

    @staticmethod
    def rhs(x, a):
        return np.stack([-x[..., 1] - x[..., 2], x[..., 0] + a * x[..., 1],
                         0.2 + x[..., 2] * (x[..., 0] - 5.7)], axis=-1)


def test_pd_branches_continue_the_doubled_family(use_aircraft, write_case, tmp_path, run_cli):
    use_aircraft(RosslerAircraft)
    case = write_case("""\
name: ros
controls: {delta_stab: 1}
free_parameter: {name: delta_stab, min: 0.05, max: 9}
start: {trim: {guess: {p: 0, alpha: -0.035, beta: 0.035}}}
continuation: {ds: 0.01, ds_max: 0.05, max_steps: 200}
periodic: {ntst: 40, ds: 0.1, ds_max: 1.0, max_steps: 200, max: 8, detect: [PD], pd_branches: true}
""")
    r = run_cli(["--quiet", "periodic", str(case), "--no-plots"], tmp_path)
    assert r.exit_code == 0, r.output
    res = read_results(tmp_path / "results" / "ros.h5")
    assert [p.id for p in res.periodic] == ["P0", "P1"]
    p0, p1 = res.periodic
    pd = [sp for sp in p0.special_points if sp.type.value == "PD"][0]
    assert p1.source == f"P0:PD{pd.index}"
    assert p1.parameter[0] == pytest.approx(pd.parameter["delta_stab"], abs=1e-12)
    assert p1.period[0] == pytest.approx(2 * pd.data["period"], rel=1e-12)
    assert p1.n_points > 5 and p1.stable[1:4].all()
