"""`f4bif sweep`: a toy whose Hopf point moves with thrust, repeated over thrust values; the gathered HDF5,
the plot, bad keys and values (exit 2), resume, and the same result on two Dask workers."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.continuation.system import ODESystem
from f4bif.io.hdf5 import read_results
from f4bif.units import DEG

K = 1e-5     # the Hopf point sits at delta_stab = K (thrust - 60000) rad


class ThrustToy:
    """Hopf normal form in (alpha, beta) with mu = delta_stab - K (thrust - 60000)."""

    state_names = ("alpha", "beta")
    n = 2

    def as_system(self, free, controls, scale=1.0):
        names = ("delta_stab", "delta_a", "delta_r", "thrust", "delta_tv")
        jf = names.index(free)

        def f(x, par):
            mu = par[jf] * scale - K * (par[3] - 60000.0)
            a, b = x[0], x[1]
            r2 = a * a + b * b
            return np.array([mu * a - 2.0 * b - a * r2, 2.0 * a + mu * b - b * r2])

        par0 = np.array([controls[n] for n in names], float)
        par0[jf] /= scale
        return ODESystem(f, 2, 5, state_names=self.state_names, par_names=names,
                         meta={"par0": par0, "free": free, "scale": scale})


CASE = """\
name: toy
controls: {delta_stab: -15, thrust: 60000}
free_parameter: {name: delta_stab, min: -20, max: 9}
start: {trim: {guess: {alpha: 0}}}
continuation: {ds: 0.02, ds_max: 0.05, max_steps: 100, detect: [HB]}
output: {h5: results/toy.h5}
"""


@pytest.fixture
def toy_case(use_aircraft, write_case):
    use_aircraft(ThrustToy)
    return write_case(CASE)


def _hb(h5):
    g = read_results(h5).extra["sweep"]["points"]
    return [(int(r), float(p)) for r, t, p in zip(g["run"], g["type"], g["parameter"]) if t == "HB"]


def test_sweep_moves_the_hopf_point(toy_case, tmp_path, run_cli):
    r = run_cli(["sweep", str(toy_case), "--param", "controls.thrust=50000:70000:3"], tmp_path)
    assert r.exit_code == 0, r.output
    h5 = tmp_path / "results" / "toy_sweep.h5"
    res = read_results(h5)
    assert res.extra["sweep"]["values"][:, 0].tolist() == [50000, 60000, 70000]
    hb = _hb(h5)
    assert [i for i, _ in hb] == [0, 1, 2]
    for i, p in hb:
        assert p == pytest.approx(K * (10000.0 * (i - 1)) / DEG, abs=1e-5)
    assert (tmp_path / "results" / "toy_sweep.png").stat().st_size > 1000
    assert len(res.branches) == 3 and res.branches[1].id == "001:0"
    assert "HB at" in r.output


@pytest.mark.parametrize("param, needle", [
    ("controls.thrus=1,2", "controls.thrus"),
    ("controls.thrust=", "no values"),
    ("controls.thrust=1:2", "lo:hi:n"),
    ("thrust", "KEY=VALUES"),
])
def test_bad_param_is_exit_2(toy_case, tmp_path, run_cli, param, needle):
    r = run_cli(["sweep", str(toy_case), "--param", param], tmp_path)
    assert r.exit_code == 2 and needle in r.output and len(r.output.strip().splitlines()) == 1, r.output
    assert not (tmp_path / "results").exists()


def test_resume_skips_finished_runs(toy_case, tmp_path):
    from f4bif.io.case import load_case
    from f4bif.runs.sweep import run_sweep
    case = load_case(toy_case)
    out = str(tmp_path / "s.h5")
    a = run_sweep(case, {"controls.thrust": [50000.0, 70000.0]}, output=out, plots=False)
    b = run_sweep(case, {"controls.thrust": [50000.0, 70000.0]}, output=out, plots=False, resume=True)
    assert b.resumed == 2 and a.runs == b.runs


def test_same_result_on_two_dask_workers(toy_case, tmp_path):
    pytest.importorskip("distributed")
    from f4bif.io.case import load_case
    from f4bif.runs.sweep import run_sweep
    case = load_case(toy_case)
    p = {"controls.thrust": [50000.0, 60000.0, 70000.0]}
    here = run_sweep(case, p, output=str(tmp_path / "a.h5"), plots=False)
    dask = run_sweep(case, p, output=str(tmp_path / "b.h5"), plots=False, workers=2, processes=False)
    assert dask.where.startswith("Dask LocalCluster")
    strip = lambda runs: [{k: v for k, v in r.items() if k != "h5"} for r in runs]  # noqa: E731
    assert strip(here.runs) == strip(dask.runs)
