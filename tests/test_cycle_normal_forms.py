"""Normal-form coefficients of LPC, PD and NS points (f4bif/periodic/normal_forms.py) against closed forms
and against a brute-force Poincare-map oracle (tests/support/poincare_oracle.py)."""

from __future__ import annotations

import numpy as np
import pytest

from f4bif.periodic import OrbitStart, PeriodicOptions, continue_periodic
from f4bif.periodic.normal_forms import cycle_normal_form, point_normal_form
from support.auto_problems import LANGFORD, ROSSLER, family_point
from support.cycle_curve_problems import circle_start, cusp_cycles, cusp_cycles_b, twisted
from support.poincare_oracle import Oracle

T0 = 2 * np.pi


def _twisted_point(kind, cubic_at=None, p1=None):
    sysm = twisted(kind, cubic_at=cubic_at)
    start = {"PD": [-0.5, 0.5 if p1 is None else p1], "NS": [-0.5, 0.2 if p1 is None else p1]}[kind]
    fam = continue_periodic(sysm, circle_start(start), "p0",
                            PeriodicOptions(ntst=20, ds=0.05, ds_max=0.1, max_steps=30, p_max=0.2))
    (sp,) = [s for s in fam.special_points if s.type.value == kind]
    return sysm, sp


@pytest.mark.parametrize("kind", ["PD", "NS"])
@pytest.mark.parametrize("integrate", [False, True])
def test_flip_and_torus_coefficients_closed_form(kind, integrate):
    sysm, sp = _twisted_point(kind)
    nf = point_normal_form(sysm, sp, integrate=integrate)
    exact = -1 / T0 if kind == "PD" else -2 / T0
    # measured: within 2.3e-10 (PD) and 7e-11 (NS) relative on the collocation mesh (NTST 20), 1e-11 integrated
    assert abs(nf.coefficient - exact) <= 1e-8 * abs(exact), (nf, exact)
    assert nf.criticality == "supercritical" and nf.as_data()["criticality"] == "supercritical"
    assert abs(nf.period - T0) < 1e-9
    if kind == "NS":
        assert abs(nf.multiplier - np.exp(0.4j * np.pi)) < 1e-8 and nf.d.real == nf.coefficient


@pytest.mark.parametrize("kind", ["PD", "NS"])
def test_subcritical_sign(kind):
    # the cubic term -s |u|^2 u with s = p1 - 0.7 < 0 at p1 = 0.5 (PD) / 0.2 (NS): subcritical
    sysm, sp = _twisted_point(kind, cubic_at=0.7)
    nf = point_normal_form(sysm, sp)
    s = sp.data["par"][1] - 0.7
    exact = -s / T0 if kind == "PD" else -2 * s / T0
    assert nf.coefficient > 0 and nf.criticality == "subcritical"
    assert abs(nf.coefficient - exact) <= 1e-8 * abs(exact)


@pytest.mark.parametrize("integrate", [False, True])
def test_fold_coefficient_closed_form(integrate):
    # the cycles r^2 = 1 + s of g(s) = b1 + b2 s - s^3 = 0 at b2 = 0.27 fold at s = +-0.3
    sysm = cusp_cycles(0.5)
    t = np.linspace(0.0, 1.0, 41)[:-1]
    rho = 1.5
    orbit = np.stack([np.sqrt(rho) * np.cos(2 * np.pi * t), np.sqrt(rho) * np.sin(2 * np.pi * t)], axis=1)
    fam = continue_periodic(sysm, OrbitStart(t, orbit, 2 * np.pi / (1 + 0.5 * rho), np.array([-0.01, 0.27])),
                            "b1", PeriodicOptions(direction=-1, ntst=20, ds=0.02, ds_max=0.05, max_steps=60,
                                                  p_min=-1, p_max=1))
    lpcs = [sp for sp in fam.special_points if sp.type.value == "LPC"]
    assert len(lpcs) == 2
    for sp in lpcs:
        s = float(np.sum(np.asarray(sp.data["profile"])[0] ** 2)) - 1.0
        assert abs(abs(s) - 0.3) < 1e-7
        nf = point_normal_form(sysm, sp, integrate=integrate)
        exact = cusp_cycles_b(s, 0.5)
        # measured: within 2e-9 relative (both ways)
        assert abs(nf.coefficient - exact) <= 1e-7 * abs(exact), (s, nf.coefficient, exact)
        assert nf.criticality == "" and abs(nf.multiplier - 1.0) < 1e-7


def test_bad_kind():
    with pytest.raises(ValueError, match="unknown bifurcation kind 'BP'"):
        cycle_normal_form(cusp_cycles(), np.array([1.0, 0.0]), 1.0, np.zeros(2), "BP")


# measured (Roessler PD at a = 0.33486: c = -0.0130488; Langford NS at alpha = 0.69759: Re d = -0.167135):
# against the oracle, c_map and c within 7.1e-8 (collocation) and 4.3e-8 (integrated); d_map within 3.5e-7
# and Re d within 1.3e-6 (both ways; collocation and integrated agree to 1e-9). The integrated NS takes
# some 40 s (its jets' stencil noise keeps DOP853's steps short) and is checked on the closed forms only.
ORACLE_RTOL = {"PD": 1e-6, "NS": 1e-5}


@pytest.mark.slow
@pytest.mark.parametrize("pb, typ", [(ROSSLER, "PD"), (LANGFORD, "NS")], ids=["rossler-PD", "langford-NS"])
def test_coefficients_match_the_poincare_map_oracle(pb, typ):
    sysm, sp = family_point(pb, typ)
    U = np.asarray(sp.data["profile"], float)
    oracle = Oracle(lambda x, p: np.asarray(pb.f(x, p)), U[0], sp.data["period"], sp.data["par"])
    cmap, coef, lam = oracle.coefficients(typ)
    tol = ORACLE_RTOL[typ]
    for integrate in (False, True) if typ == "PD" else (False,):
        nf = point_normal_form(sysm, sp, integrate=integrate)
        assert abs(nf.multiplier - lam) < 1e-8
        assert abs(nf.map_coefficient - cmap) <= tol * abs(cmap), (integrate, nf.map_coefficient, cmap)
        assert abs(nf.coefficient - coef) <= tol * abs(coef), (integrate, nf.coefficient, coef)
        assert nf.criticality == "supercritical"
