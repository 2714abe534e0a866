"""Basins: samples, classification against equilibria and cycles, new attractors, the run layer on a toy
double well, the CLI's bad-input lines, checkpoints and resume, and bit-for-bit results on Dask."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from f4bif.basins.attractors import cycle_attractor, equilibrium_attractor
from f4bif.basins.classify import DEPARTED, UNSETTLED, BasinSettings, ChunkMeasures, assign_labels, measure_chunk
from f4bif.basins.samples import grid_samples, sobol_samples
from f4bif.errors import DataError
from f4bif.facts import CONTROL_NAMES
from f4bif.io.hdf5 import read_results, write_results
from f4bif.results import Branch, PeriodicBranch

DEG = math.pi / 180


class Well:
    """alpha'' = alpha - alpha^3 - c alpha' (alpha, q): stable equilibria alpha = +-1 rad, saddle at 0;
    with `hopf`, a van der Pol cycle instead around the right well."""

    state_names = ("alpha", "q")
    control_names = CONTROL_NAMES
    n = 2
    state_bounds = {"alpha": (-3.0, 3.0)}

    def f(self, x, u):
        x = np.asarray(x)      # complex-safe (Newton uses complex steps)
        a, q = x[..., 0], x[..., 1]
        return np.stack([q, a - a ** 3 - 2.0 * q], axis=-1)


class Ring:
    """A stable limit cycle of radius 1 (period 2 pi) around the origin in (alpha, q)."""

    state_names = ("alpha", "q")
    control_names = CONTROL_NAMES
    n = 2
    state_bounds = None

    def f(self, x, u):
        x = np.asarray(x)      # complex-safe (Newton uses complex steps)
        a, q = x[..., 0], x[..., 1]
        r2 = a * a + q * q
        return np.stack([-q + a * (1 - r2), a + q * (1 - r2)], axis=-1)


def _settings(**kw):
    base = dict(t_span=(0.0, 30.0), scale=(0.01, 0.01), tail=8.0, sample_rate=10.0, tol=1.0,
                batch=dict(method="rk4", dt=0.02))
    base.update(kw)
    return BasinSettings(**base)


def test_samples_grid_and_sobol():
    X, shape = grid_samples([0.0, 5.0], ("alpha", "q"), {"alpha": (-1, 1, 3)})
    assert shape == (3,) and X[:, 0].tolist() == [-1, 0, 1] and np.all(X[:, 1] == 5)
    with pytest.raises(DataError, match="not a state"):
        grid_samples([0, 0], ("alpha", "q"), {"beta": (0, 1, 2)})
    with pytest.raises(DataError, match="at least one point"):
        grid_samples([0, 0], ("alpha", "q"), {"alpha": (0, 1, 0)})
    S, _ = sobol_samples([0, 0], ("alpha", "q"), {"q": (-2.0, 2.0)}, 16, seed=3)
    S2, _ = sobol_samples([0, 0], ("alpha", "q"), {"q": (-2.0, 2.0)}, 16, seed=3)
    assert np.array_equal(S, S2) and np.all(np.abs(S[:, 1]) <= 2) and np.all(S[:, 0] == 0)
    # low discrepancy: every quarter of the interval gets 4 of 16 points
    assert np.histogram(S[:, 1], bins=4, range=(-2, 2))[0].tolist() == [4, 4, 4, 4]


def test_equilibria_new_points_and_departures():
    m = Well()
    f = lambda z: m.f(z, None)   # noqa: E731
    right = equilibrium_attractor("R", f, [0.9, 0.1])
    assert right.stable and np.allclose(right.points[0], [1, 0], atol=1e-10)
    saddle = equilibrium_attractor("S", f, [0.01, 0.0])
    assert saddle.stable is False
    X0 = np.array([[0.5, 0.0], [-0.5, 0.0], [2.9, 3.0], [1.2, 0.0]])
    s = _settings()
    meas = measure_chunk(m, X0, np.zeros(5), s, [right])
    lab = assign_labels(meas, [right], s)
    names = [lab.names[c] for c in lab.code]
    # the left well is found as a new attractor; the fast start leaves the table range
    assert names == ["R", "new point 1", DEPARTED, "R"]
    assert np.allclose(lab.centres[lab.names.index("new point 1")], [-1, 0], atol=1e-3)
    assert 0 < lab.settle_time[0] < 30 and math.isnan(lab.settle_time[2])
    assert lab.fractions()["R"] == 0.5 and lab.fractions()[UNSETTLED] == 0.0


def test_cycles_match_by_amplitude_and_period():
    m = Ring()
    th = np.linspace(0, 2 * np.pi, 200)
    ring = cycle_attractor("ring", np.column_stack([np.cos(th), np.sin(th)]), 2 * np.pi, stable=True)
    wrong = cycle_attractor("slow ring", np.column_stack([np.cos(th), np.sin(th)]), 4 * np.pi, stable=True)
    s = _settings(scale=(0.05, 0.05), tail=15.0)
    X0 = np.array([[0.2, 0.0], [1.8, 0.3]])
    lab = assign_labels(measure_chunk(m, X0, np.zeros(5), s, [wrong, ring]), [wrong, ring], s)
    assert [lab.names[c] for c in lab.code] == ["ring", "ring"]
    # without the known orbit it is found as a new cycle (both starts: one cluster)
    lab = assign_labels(measure_chunk(m, X0, np.zeros(5), s, []), [], s)
    assert [lab.names[c] for c in lab.code] == ["new cycle 1", "new cycle 1"]
    # too short a run has not settled
    s2 = _settings(t_span=(0.0, 3.0), tail=3.0, scale=(0.05, 0.05))
    lab = assign_labels(measure_chunk(m, np.array([[0.1, 0.0]]), np.zeros(5), s2, [ring]), [ring], s2)
    assert lab.names[lab.code[0]] == UNSETTLED


def test_measures_do_not_depend_on_the_chunking():
    m = Well()
    X0, _ = grid_samples([0, 0], ("alpha", "q"), {"alpha": (-1.5, 1.5, 7), "q": (-0.5, 0.5, 3)})
    s = _settings(batch=dict(method="dopri5"))
    whole = measure_chunk(m, X0, np.zeros(5), s, [])
    parts = ChunkMeasures.concat([measure_chunk(m, X0[i:i + 4], np.zeros(5), s, []) for i in range(0, 21, 4)])
    for k, v in whole.as_dict().items():
        w = getattr(parts, k)
        assert (np.array_equal(v, w, equal_nan=True) if v.dtype != object else list(v) == list(w)), k


# ------------------------------------------------------------------ the run layer and the CLI
def _results_file(path):
    """Equilibrium branches R (alpha = 1) and L (alpha = -1) of the well in delta_stab."""
    par = np.linspace(-0.3, 0.1, 5)
    bs = []
    for name, a in (("R", 1.0), ("L", -1.0)):
        st = np.tile([a, 0.0], (5, 1))
        bs.append(Branch(id=name, parameter_name="delta_stab", state_names=("alpha", "q"), parameter=par,
                         states=st, arclength=np.arange(5.0), stable=np.ones(5, bool), label=name))
    write_results(path, bs)
    return path


CASE = """
name: well
controls: {{delta_stab: -2}}
output: {{h5: {out}}}
basins:
  results: {res}
  attractors:
    - {{branch: R, label: right}}
    - {{branch: L}}
  grid: {{alpha: [-80, 80, 8], q: [-2, 2, 3]}}
  t_end: 16
  tail: 4
  scale: {{angle: 1, rate: 1}}
  method: rk4
  dt: 0.05
  chunk: 5
{extra}"""


@pytest.fixture
def well_case(tmp_path, write_case, use_aircraft):
    use_aircraft(Well)
    res = _results_file(tmp_path / "well_eq.h5")

    def make(extra="", out="well.h5"):
        return write_case(CASE.format(res=res, out=tmp_path / out, extra=extra))
    return make


def test_run_basins_writes_labels_fractions_and_map(well_case):
    from f4bif.io.case import load_case
    from f4bif.runs.basins import run_basins
    out = run_basins(load_case(well_case()))
    f = out.fractions
    assert f["right"] == pytest.approx(0.5) and f["L"] == pytest.approx(0.5), f
    g = out.labels.code.reshape(8, 3)
    xs = np.linspace(-80, 80, 8)
    assert all(out.labels.names[g[i, j]] == ("right" if xs[i] > 0 else "L") for i in range(8) for j in range(3))
    r = read_results(out.h5_path)
    b = r.extra["basins"]
    assert list(b["label_names"])[:2] == ["right", "L"] and b["initial"]["values"].shape == (24, 2)
    assert b["@attrs"]["mode"] == "grid" and os.path.isfile(out.plot_paths[0])
    assert not os.path.isdir(os.path.splitext(out.h5_path)[0] + ".chunks")


def test_interrupt_keeps_chunks_and_resume_gives_the_same_result(well_case, monkeypatch):
    from f4bif.io.case import load_case
    from f4bif.runs import basins as rb
    case = load_case(well_case())
    ref = rb.run_basins(case, plots=False, output=str(case.output_h5) + ".ref.h5")
    real, calls = rb._chunk, []

    def flaky(*a):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*a)
    monkeypatch.setattr(rb, "_chunk", flaky)
    with pytest.raises(rb.BasinsInterrupted) as ei:
        rb.run_basins(case, plots=False)
    assert ei.value.done == 2 and ei.value.total == 5 and not os.path.exists(case.output_h5)
    monkeypatch.setattr(rb, "_chunk", real)
    out = rb.run_basins(case, plots=False, resume=True)
    assert out.chunks_resumed == 2
    assert np.array_equal(out.labels.code, ref.labels.code)
    assert np.array_equal(out.measures.x_final, ref.measures.x_final)


@pytest.mark.parametrize("extra, needle", [
    ("  sobol: {n: 4, box: {alpha: [0, 1]}}\n", "give only one of grid, sobol"),
])
def test_bad_section(well_case, extra, needle, run_cli, tmp_path):
    r = run_cli(["basins", str(well_case(extra))], tmp_path)
    assert r.exit_code == 2 and needle in r.output


@pytest.mark.parametrize("old, new, needle", [
    ("q: [-2, 2, 3]", "qq: [-2, 2, 3]", "basins.grid.qq`: unknown key"),
    ("q: [-2, 2, 3]", "q: [-2, 2, 0]", "at least one point"),
    ("{branch: L}", "{branch: Z}", "no branch 'Z'"),
])
def test_bad_input_is_one_line_and_exit_2(well_case, old, new, needle, run_cli, tmp_path):
    p = well_case()
    p.write_text(p.read_text().replace(old, new))
    r = run_cli(["basins", str(p)], tmp_path)
    assert r.exit_code == 2 and needle in r.output and len(r.output.strip().splitlines()) == 1, r.output
    assert not (tmp_path / "well.h5").exists()


def test_cli_prints_fractions(well_case, run_cli, tmp_path):
    r = run_cli(["basins", str(well_case()), "--no-plots"], tmp_path)
    assert r.exit_code == 0, r.output
    assert "right: 50.0%" in r.output and "L: 50.0%" in r.output


# ------------------------------------------------------------------ Dask
def test_unreachable_scheduler_is_exit_2(well_case, run_cli, tmp_path):
    pytest.importorskip("distributed")
    r = run_cli(["basins", str(well_case()), "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1",
                   "--no-plots"], tmp_path)
    assert r.exit_code == 2 and "scheduler" in r.output and len(r.output.strip().splitlines()) == 1, r.output
    assert not (tmp_path / "well.h5").exists()


def test_same_result_bit_for_bit_on_two_dask_workers(well_case):
    pytest.importorskip("distributed")
    from f4bif.io.case import load_case
    from f4bif.runs.basins import run_basins
    case = load_case(well_case())
    here = run_basins(case, plots=False, write=False)
    dask = run_basins(case, plots=False, write=False, workers=2, processes=False, chunk=3)
    assert dask.where.startswith("Dask LocalCluster, 2 threads")
    assert np.array_equal(here.labels.code, dask.labels.code)
    for k, v in here.measures.as_dict().items():
        w = getattr(dask.measures, k)
        assert (np.array_equal(v, w, equal_nan=True) if v.dtype != object else list(v) == list(w)), k


# ------------------------------------------------------------------ samples on the line through two attractors
SEGMENT = "  segment: {from: right, to: L, s: [-0.25, 1.25, 6], offset: {q: [-5, 5, 3]}}\n"


def test_segment_samples_are_the_plane_through_both_states():
    from f4bif.basins.samples import segment_samples
    X0, shape, coords = segment_samples([1.0, 0.0], [-1.0, 0.5], ("alpha", "q"), (0.0, 1.0, 3), {"q": (-0.1, 0.1, 2)})
    assert shape == (3, 2) and X0.shape == (6, 2)
    assert np.allclose(X0[:, 0], [1, 1, 0, 0, -1, -1]) and np.allclose(X0[:, 1], [-0.1, 0.1, 0.15, 0.35, 0.4, 0.6])
    assert np.allclose(coords, [[0, -0.1], [0, 0.1], [0.5, -0.1], [0.5, 0.1], [1, -0.1], [1, 0.1]])
    X1, shape1, c1 = segment_samples([1.0, 0.0], [-1.0, 0.5], ("alpha", "q"), (0.0, 1.0, 3))
    assert shape1 == (3,) and np.allclose(X1, [[1, 0], [0, 0.25], [-1, 0.5]]) and c1.shape == (3, 1)


def test_run_basins_on_the_segment_between_two_attractors(well_case):
    from f4bif.io.case import load_case
    from f4bif.runs.basins import basin_plot_data, run_basins
    p = well_case()
    p.write_text(p.read_text().replace("  grid: {alpha: [-80, 80, 8], q: [-2, 2, 3]}\n", SEGMENT))
    out = run_basins(load_case(p))
    s = np.linspace(-0.25, 1.25, 6)
    assert out.shape == (6, 3) and out.coords.shape == (18, 2)
    assert np.allclose(out.x0[:, 0], np.repeat(1.0 - 2.0 * s, 3))            # alpha from +1 rad to -1 rad
    assert np.allclose(out.coords[:, 1], np.tile([-5.0, 0.0, 5.0], 6))     # q offset in deg/s
    g = out.labels.code.reshape(6, 3)
    assert all(out.labels.names[g[i, j]] == ("right" if s[i] < 0.5 else "L") for i in range(6) for j in range(3))
    data = basin_plot_data(out)
    marks = {m["label"]: m["points"][0] for m in data["marks"]}
    assert np.allclose(marks["right"], [0.0, 0.0]) and np.allclose(marks["L"], [1.0, 0.0])
    assert data["axes"][0].startswith("s (0: right, 1: L)")
    b = read_results(out.h5_path).extra["basins"]
    seg = b["@attrs"]["segment"]
    assert b["@attrs"]["mode"] == "segment" and (json.loads(seg) if isinstance(seg, str) else list(seg)) == ["right", "L"]
    assert b["coordinates"]["values"].shape == (18, 2) and os.path.isfile(out.plot_paths[0])


@pytest.mark.parametrize("seg, needle", [
    ("  segment: {from: right, to: nowhere, s: [0, 1, 3]}\n", "basins.segment.to"),
    ("  segment: {from: right, to: right, s: [0, 1, 3]}\n", "must differ"),
    ("  segment: {from: right, to: L, s: [1, 0, 3]}\n", "lo < hi"),
    ("  segment: {from: right, to: L, s: [0, 1, 3], offset: {q: [0, 1, 2], alpha: [0, 1, 2]}}\n", "one state"),
])
def test_bad_segment_is_one_line_and_exit_2(well_case, seg, needle, run_cli, tmp_path):
    p = well_case()
    p.write_text(p.read_text().replace("  grid: {alpha: [-80, 80, 8], q: [-2, 2, 3]}\n", seg))
    r = run_cli(["basins", str(p)], tmp_path)
    assert r.exit_code == 2 and needle in r.output and len(r.output.strip().splitlines()) == 1, r.output
    assert not (tmp_path / "well.h5").exists()
