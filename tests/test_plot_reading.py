"""Plots for reading: cycle measures (period, amplitude, L2 norm), overlays of several results, eigenvalue
plots, one legend entry per branch label, no rounding noise drawn as data."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.io.hdf5 import write_results
from f4bif.plot import style
from f4bif.plot.diagrams import _mirror_groups, cycle_measure, draw
from f4bif.results import Branch, PeriodicBranch


def _circle_family(radii=(0.1, 0.2, 0.3), m=201):
    """Orbits x = r cos(2 pi t), y = r sin(2 pi t) (internal units): amplitude 2r, L2 norm r."""
    t = np.linspace(0.0, 1.0, m)
    prof = np.array([np.stack([r * np.cos(2 * np.pi * t), r * np.sin(2 * np.pi * t)], axis=1) for r in radii])
    n = len(radii)
    return PeriodicBranch(id="P0", parameter_name="mu", state_names=("x", "y"), parameter=np.array(radii) ** 2,
                          period=np.full(n, 2.0), arclength=np.arange(n, dtype=float), mesh=np.tile(t, (n, 1)),
                          profiles=prof, state_max=prof.max(axis=1), state_min=prof.min(axis=1),
                          multipliers=np.ones((n, 2), complex), stable=np.array([True, True, False]),
                          trivial_multiplier_error=np.zeros(n))


def _branch(bid, label=None, p=None, noise=0.0):
    p = np.linspace(-1.0, 1.0, 30) if p is None else p
    states = np.stack([p * 0 + noise * np.random.default_rng(0).standard_normal(p.size), p], axis=1)
    ev = np.stack([p - 0.2 + 0j, -1.0 + 2j + 0 * p], axis=1)
    return Branch(id=bid, parameter_name="mu", state_names=("x", "y"), parameter=p, states=states,
                  arclength=np.arange(p.size, dtype=float), eigenvalues=ev, stable=p < 0.2, label=label)


def test_cycle_measures_have_their_closed_forms():
    pb = _circle_family()
    amp, lab = cycle_measure(pb, "amplitude:x")
    np.testing.assert_allclose(amp, [0.2, 0.4, 0.6], rtol=1e-12)
    l2, _ = cycle_measure(pb, "l2")
    np.testing.assert_allclose(l2, [0.1, 0.2, 0.3], rtol=1e-4)       # trapezoid on 200 intervals
    np.testing.assert_allclose(cycle_measure(pb, "period")[0], 2.0)
    np.testing.assert_allclose(cycle_measure(pb, "max:y")[0], [0.1, 0.2, 0.3], rtol=1e-3)
    assert cycle_measure(pb, "amplitude:nope") is None and "amplitude" in lab


def test_labels_share_one_colour_and_one_legend_entry():
    bs = [_branch("1", "E"), _branch("1m", "E"), _branch("3", "E"), _branch("2", "C")]
    g = _mirror_groups(bs)
    assert g["1"] == g["1m"] == g["3"] and g["1"][1] == "E (and mirror)"
    assert g["2"][0] != g["1"][0]
    plt = style.pyplot()
    fig, ax = plt.subplots()
    draw(ax, bs, "mu", "y")
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["E (and mirror)", "C"]
    plt.close(fig)


def test_rounding_noise_is_not_drawn_as_data():
    plt = style.pyplot()
    fig, ax = plt.subplots()
    draw(ax, [_branch("0", "A", noise=1e-26)], "mu", "x")
    lo, hi = ax.get_ylim()
    assert hi - lo >= 1.0
    plt.close(fig)


def test_plot_command_overlays_measures_and_eigenvalues(tmp_path, run_cli):
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    write_results(a, branches=[_branch("0", "A")], periodic=[_circle_family()])
    write_results(b, branches=[_branch("0", "A", p=np.linspace(-2.0, 0.0, 20))])
    r = run_cli(["plot", str(a), "--x", "mu", "--y", "period", "--y", "amplitude:x", "--y", "l2"], tmp_path)
    assert r.exit_code == 0, r.output
    assert (tmp_path / "a_period_amplitude-x_l2_vs_mu.png").stat().st_size > 10_000
    r = run_cli(["plot", str(a), str(b), "--x", "mu", "--y", "y", "-o", str(tmp_path / "o.png")], tmp_path)
    assert r.exit_code == 0, r.output
    for kind in ("real", "locus"):
        r = run_cli(["plot", str(a), "--x", "mu", "--eigenvalues", kind, "-o", str(tmp_path / f"e_{kind}.png")],
                    tmp_path)
        assert r.exit_code == 0, r.output and (tmp_path / f"e_{kind}.png").is_file()
    r = run_cli(["plot", str(a), "--x", "mu", "--y", "amplitude:zz"], tmp_path)
    assert r.exit_code == 2 and "unknown variable" in r.output


@pytest.mark.parametrize("args", [["--x", "mu"]])
def test_plot_needs_a_y_or_eigenvalues(tmp_path, run_cli, args):
    a = tmp_path / "a.h5"
    write_results(a, branches=[_branch("0", "A")])
    r = run_cli(["plot", str(a), *args], tmp_path)
    assert r.exit_code == 2 and "--y" in r.output


def test_crowded_folds_are_drawn_once_with_their_count():
    from f4bif.results import PointStatus, PointType, SpecialPoint
    b = _branch("0", "A")
    b.special_points = [SpecialPoint(type=PointType.LP, index=k, parameter={"mu": 0.5}, state=np.array([0.0, 0.1 * k]),
                                     status=PointStatus.LOCATED) for k in range(10)]
    plt = style.pyplot()
    fig, ax = plt.subplots()
    draw(ax, [b], "mu", "y")
    squares = [ln for ln in ax.lines if ln.get_marker() == "s"]
    assert len(squares) == 1 and any(t.get_text() == "10 LP" for t in ax.texts)
    plt.close(fig)
