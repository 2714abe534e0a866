"""F-16 high-fidelity model (`f16-hifi`: NASA TP-1538 tables via the UMN F-16 simulation).

* The aerodynamic build-up of the definition against an independent evaluation written here from the
  build-up formulas of docs/f16.md (section f16-hifi), read straight from the CSV tables with scipy's
  multilinear `RegularGridInterpolator`, at random states (alpha -20 ... 45 deg, every control and rate).
* The published UMN hifi trim at h = 0, V = 500 ft/s, level flight, LEF on the steady schedule,
  xcg = 0.30: wingos80/AFCS_practical@f1dc35c `ele_0.000ail_0.000rud_0.000_hifimodel_alt0_vel500.txt`,
  first row (t = 0): alpha = theta = 2.34066 deg, beta = 0, and in the four unlabelled columns after
  `ps` the held controls thrust 2316.73208 lbf, stabilator -1.71897 deg, aileron -0.08182 deg,
  rudder 0.02599 deg. The UMN trim (`trim_F16.m`/`trimfun.m` of the UMN simulation, e.g.
  Henricus-Basien/F16Sim) holds beta = phi = 0, theta = alpha, p = q = r = 0 and minimises with
  fminsearch (TolFun = TolX = 1e-10) the weighted sum 2 Vdot^2 + 10 (alphadot^2 + betadot^2 + pdot^2 +
  qdot^2 + rdot^2) (V in ft/s, angles in rad; the attitude and altitude terms vanish at this state) over
  thrust, stabilator, alpha, aileron and rudder: five unknowns for six equations, so betadot is not zero
  at the minimum. The test minimises the same cost with Gauss-Newton.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.interpolate import RegularGridInterpolator

from f4bif.aircraft import FlightModel, load
from f4bif.cli import main
from f4bif.continuation.system import complex_step_jacobian

FT = 0.3048
LBF = 4.4482216152605
D = np.pi / 180
# published (wingos80/AFCS_practical@f1dc35c ele_0.000ail_0.000rud_0.000_hifimodel_alt0_vel500.txt, t = 0)
PUB = {"thrust": 2316.73208, "alpha": 2.34066, "delta_h": -1.71897, "delta_a": -0.08182, "delta_r": 0.02599}


@pytest.fixture(scope="module")
def model():
    return FlightModel(load("f16-hifi"))


def _state(V, alpha, beta=0.0, p=0.0, q=0.0, r=0.0, theta=None, h=0.0):
    theta = alpha if theta is None else theta
    return [V, alpha, beta, 0.0, theta, 0.0, p, q, r, 0.0, 0.0, h]


def test_aircraft_list_and_rhs_cli():
    runner = CliRunner()
    res = runner.invoke(main, ["aircraft", "list"])
    assert res.exit_code == 0, res.output
    assert "f16-hifi" in res.output
    args = ["rhs", "--aircraft", "f16-hifi", "--state", "V=500ft/s", "--state", f"alpha={PUB['alpha']}",
            "--state", f"theta={PUB['alpha']}", "--json"]
    for k in ("thrust", "delta_h", "delta_a", "delta_r"):
        args += ["--control", f"{k}={PUB[k]}"]
    res = runner.invoke(main, args)
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)["derivative"]
    # the published trim point is a near-equilibrium (deg/s, deg/s^2, m/s^2) ...
    assert abs(d["V"]) < 1e-5 and abs(d["alpha"]) < 1e-3 and abs(d["q"]) < 1e-4
    assert abs(d["p"]) < 1e-3 and abs(d["r"]) < 1e-3
    # ... except for the side-force residual the UMN trim leaves at beta = 0
    assert -0.05 < d["beta"] < -0.04


def test_lef_schedule(model):
    ctl = model.controls({"thrust": 2000 * LBF})
    pr = model.params()
    env = model.environment(_state(500 * FT, 2.34066 * D), ctl, pr)
    T = 519.0  # degR at h = 0
    steady = 1.38 * 2.34066 - 9.05 * 500.0 ** 2 / (3430 * T) + 1.45
    assert np.degrees(env["delta_lef"]) == pytest.approx(steady, rel=1e-12)
    assert env["d_lef"] == pytest.approx(1 - steady / 25, rel=1e-12)
    hi = model.environment(_state(500 * FT, 60 * D), ctl, pr)
    assert np.degrees(hi["delta_lef"]) == 25.0 and hi["d_lef"] == 0.0
    lo = model.environment(_state(500 * FT, -5 * D), ctl, pr)
    assert lo["delta_lef"] == 0.0 and lo["d_lef"] == 1.0
    # above 45 deg (where the UMN plant refuses the LEF tables) the model evaluates: basic tables to 90 deg
    assert np.all(np.isfinite(model.rhs(_state(500 * FT, 70 * D), ctl, pr)))


def _reference():
    """The build-up of docs/f16.md from the CSV files, independent of f4bif's table and term code."""
    root = Path(load("f16-hifi").path)

    def table(name):
        rows = [l for l in (root / f"{name}.csv").read_text().splitlines() if not l.startswith("#")][1:]
        a = np.array([[float(v) for v in l.split(",")] for l in rows])
        axes = [np.unique(a[:, k]) for k in range(a.shape[1] - 1)]
        f = RegularGridInterpolator(axes, a[:, -1].reshape([len(x) for x in axes]))
        return lambda *x: float(f(np.array([x], dtype=float))[0])

    names = ["Cx", "Cz", "Cm", "Cy", "Cn", "Cl", "Cx_lef", "Cz_lef", "Cm_lef", "Cy_lef", "Cn_lef", "Cl_lef",
             "Cxq", "Czq", "Cmq", "Cyp", "Cyr", "Cnp", "Cnr", "Clp", "Clr", "delta_Cxq_lef", "delta_Czq_lef",
             "delta_Cmq_lef", "delta_Cyp_lef", "delta_Cyr_lef", "delta_Cnp_lef", "delta_Cnr_lef",
             "delta_Clp_lef", "delta_Clr_lef", "Cy_r30", "Cn_r30", "Cl_r30", "Cy_a20", "Cn_a20", "Cl_a20",
             "Cy_a20_lef", "Cn_a20_lef", "Cl_a20_lef", "delta_Cnbeta", "delta_Clbeta", "delta_Cm", "eta_el"]
    t = {n: table(n) for n in names}

    def coeffs(V_fts, a, b, p, q, r, dh, da, dr, xcg, h_ft=0.0, umn_czq=True):
        tfac = 1 - 0.703e-5 * h_ft
        T = 519 * tfac if h_ft < 35000 else 390.0
        rho = 2.377e-3 * tfac ** 4.14
        qbar, ps = 0.5 * rho * V_fts ** 2, 1715 * rho * T
        dlef = min(max(1.38 * a - 9.05 * qbar / ps + 1.45, 0.0), 25.0)
        L = 1 - dlef / 25
        a2 = min(a, 45.0)
        qh, ph, rh = 11.32 * q / (2 * V_fts), 30 * p / (2 * V_fts), 30 * r / (2 * V_fts)
        d_a, d_r = da / 21.5, dr / 30
        dCx = t["Cx_lef"](a2, b) - t["Cx"](a, b, 0)
        dCz = t["Cz_lef"](a2, b) - t["Cz"](a, b, 0)
        dCm = t["Cm_lef"](a2, b) - t["Cm"](a, b, 0)
        CX = t["Cx"](a, b, dh) + dCx * L + (t["Cxq"](a) + t["delta_Cxq_lef"](a2) * L) * qh
        CZ = t["Cz"](a, b, dh) + dCz * L + (t["Czq"](a) + (dCz if umn_czq else t["delta_Czq_lef"](a2)) * L) * qh
        Cm = (t["Cm"](a, b, dh) * t["eta_el"](dh) + CZ * (0.35 - xcg) + dCm * L
              + (t["Cmq"](a) + t["delta_Cmq_lef"](a2) * L) * qh + t["delta_Cm"](a))
        out = {"CX": CX, "CZ": CZ, "Cm": Cm}
        lat = {}
        for c in ("Cy", "Cn", "Cl"):
            base0 = t[c](a, b) if c == "Cy" else t[c](a, b, 0)
            base = t[c](a, b) if c == "Cy" else t[c](a, b, dh)
            dlef_c = t[f"{c}_lef"](a2, b) - base0
            da20 = t[f"{c}_a20"](a, b) - base0
            da20l = t[f"{c}_a20_lef"](a2, b) - t[f"{c}_lef"](a2, b) - da20
            dr30 = t[f"{c}_r30"](a, b) - base0
            k = c[1]
            lat[c] = (base + dlef_c * L + (da20 + da20l * L) * d_a + dr30 * d_r
                      + (t[f"C{k}r"](a) + t[f"delta_C{k}r_lef"](a2) * L) * rh
                      + (t[f"C{k}p"](a) + t[f"delta_C{k}p_lef"](a2) * L) * ph)
        out["CY"] = lat["Cy"]
        out["Cn"] = lat["Cn"] - lat["Cy"] * (0.35 - xcg) * 11.32 / 30 + t["delta_Cnbeta"](a) * b
        out["Cl"] = lat["Cl"] + t["delta_Clbeta"](a) * b
        return out

    return coeffs


def test_build_up_against_independent_evaluation(model):
    ref = _reference()
    rng = np.random.default_rng(1538)
    worst = 0.0
    for _ in range(40):
        V = rng.uniform(200, 900)
        a, b = rng.uniform(-20, 45), rng.uniform(-30, 30)
        p, q, r = rng.uniform(-1, 1, 3)
        dh, da, dr = rng.uniform(-25, 25), rng.uniform(-21.5, 21.5), rng.uniform(-30, 30)
        xcg, czq = rng.uniform(0.2, 0.4), int(rng.integers(0, 2))
        h = rng.uniform(0, 40000)
        env = model.environment(_state(V * FT, a * D, b * D, p, q, r, h=h * FT),
                                model.controls({"thrust": 5000 * LBF, "delta_h": dh * D, "delta_a": da * D,
                                                "delta_r": dr * D}),
                                model.params({"xcg": xcg, "umn_czq": czq}))
        got = model.coefficients(env)
        want = ref(V, a, b, p, q, r, dh, da, dr, xcg, h, bool(czq))
        for k in want:
            worst = max(worst, abs(got[k] - want[k]) / max(1.0, abs(want[k])))
    assert worst < 1e-12, worst


def _umn_trim(model, z0):
    """Gauss-Newton on the UMN trim cost (module docstring); z = thrust N, alpha, dh, da, dr (rad)."""
    V = 500 * FT
    w = np.sqrt([2.0, 10, 10, 10, 10, 10])

    def res(z):
        c = model.controls({"thrust": z[0], "delta_h": z[2], "delta_a": z[3], "delta_r": z[4]})
        xd = model.rhs(_state(V + 0 * z[1], z[1], 0 * z[1]), c, model.params({"xcg": 0.30}))
        return w * np.array([xd[0] / FT, xd[1], xd[2], xd[6], xd[7], xd[8]])

    z = np.array(z0, dtype=float)
    for _ in range(12):
        J = complex_step_jacobian(res, z)
        z = z - np.linalg.lstsq(J, res(z), rcond=None)[0]
    return z


def test_published_umn_trim(model):
    z = _umn_trim(model, [2000 * LBF, 2 * D, -1 * D, 0.0, 0.0])
    got = {"thrust": z[0] / LBF, "alpha": z[1] / D, "delta_h": z[2] / D, "delta_a": z[3] / D,
           "delta_r": z[4] / D}
    # longitudinal: relative 3e-4 (measured: thrust 2.2e-6, alpha 7.0e-6, delta_h 4.7e-7)
    for k in ("thrust", "alpha", "delta_h"):
        assert got[k] == pytest.approx(PUB[k], rel=3e-4), (k, got[k])
    # lateral: 1e-3 deg (measured: 2.6e-6 deg in delta_a, 3.9e-6 deg in delta_r)
    for k in ("delta_a", "delta_r"):
        assert abs(got[k] - PUB[k]) < 1e-3, (k, got[k])


def test_f4bif_trim_solves_beta(model):
    """f4bif's own trim also solves for beta (six equations, six unknowns): an exact equilibrium with a
    small sideslip, close to the UMN trim in the longitudinal unknowns."""
    r = model.trim(500 * FT, 0.0)
    assert max(abs(v) for k, v in r.residual.items() if k not in ("north", "east", "h")) < 1e-9
    assert r.controls["thrust"] / LBF == pytest.approx(PUB["thrust"], rel=2e-3)
    assert np.degrees(r.states["alpha"]) == pytest.approx(PUB["alpha"], rel=3e-3)
    assert np.degrees(r.controls["delta_h"]) == pytest.approx(PUB["delta_h"], rel=3e-3)
    assert abs(np.degrees(r.states["beta"])) < 0.5


def test_umn_czq_flag(model):
    """umn_czq = 1 (default, the UMN plant as coded) and 0 (the intended delta_Czq_lef term) differ only
    with pitch rate."""
    c = model.controls({"thrust": 3000 * LBF})
    x0 = _state(400 * FT, 8 * D)
    a = model.rhs(x0, c, model.params({"umn_czq": 1}))
    b = model.rhs(x0, c, model.params({"umn_czq": 0}))
    assert np.allclose(a, b, rtol=0, atol=1e-14)
    xq = _state(400 * FT, 8 * D, q=0.5)
    a = model.rhs(xq, c, model.params({"umn_czq": 1}))
    b = model.rhs(xq, c, model.params({"umn_czq": 0}))
    assert abs(a[1] - b[1]) > 1e-4
