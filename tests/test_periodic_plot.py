"""Periodic-orbit plots: cycle maxima filled where stable and open where unstable, phase portraits of chosen orbits."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.options import ContinuationOptions
from f4bif.errors import DataError
from f4bif.periodic import HopfStart, PeriodicOptions, continue_periodic
from support.periodic_problems import quintic_hopf
from f4bif.plot.periodic import amplitude_figure, default_orbits, portrait_figure, save


@pytest.fixture(scope="module")
def quintic():
    s = quintic_hopf()
    eq = continue_equilibrium(s, np.zeros(2), np.array([0.3]), "mu",
                              ContinuationOptions(ds=0.05, ds_max=0.1, max_steps=40, p_min=-0.5, p_max=0.5))
    pb = continue_periodic(s, HopfStart(np.zeros(2), np.array([0.0])), "mu",
                           PeriodicOptions(ntst=20, ds=0.05, ds_max=0.2, max_steps=30, p_max=0.5))
    return eq, pb


def test_amplitude_figure_marks_stability_like_the_paper(quintic, tmp_path):
    eq, pb = quintic
    fig = amplitude_figure([eq], [pb], ["x0", "x1"])
    ax = fig.axes[0]
    filled = [ln for ln in ax.lines if ln.get_marker() == "o" and ln.get_markerfacecolor() != "none"
              and ln.get_linestyle() == "None"]
    hollow = [ln for ln in ax.lines if ln.get_marker() == "o" and ln.get_markerfacecolor() == "none"
              and ln.get_linestyle() == "None" and ln.get_label().startswith("cycles")]
    n_stable = int(pb.stable.sum())
    assert sum(len(ln.get_xdata()) for ln in filled if ln.get_label().startswith("cycles")) == n_stable
    assert sum(len(ln.get_xdata()) for ln in hollow) == pb.n_points - n_stable
    assert any(ln.get_label() == "LPC" for ln in ax.lines)
    p = save(fig, str(tmp_path / "amp.png"))
    assert (tmp_path / "amp.png").stat().st_size > 1000 and p.endswith("amp.png")


def test_portrait_draws_chosen_orbits_and_rejects_bad_ones(quintic, tmp_path):
    _, pb = quintic
    idx = default_orbits(pb, 4)
    assert len(idx) == 4 and idx[0] >= 1 and idx[-1] == pb.n_points - 1
    fig = portrait_figure(pb, "x0", "x1", idx)
    lines = fig.axes[0].lines
    assert len(lines) == 4
    # closed curves of radius r: the drawn data are the orbit profiles
    x, y = lines[-1].get_xdata(), lines[-1].get_ydata()
    r = np.hypot(x, y)
    assert np.ptp(r) < 1e-6 and x[0] == x[-1]
    save(fig, str(tmp_path / "p.png"))
    with pytest.raises(DataError, match="orbit index"):
        portrait_figure(pb, "x0", "x1", [pb.n_points + 3])
    with pytest.raises(DataError, match="unknown state"):
        portrait_figure(pb, "x0", "beta")
