"""The F-4 reconstruction as a declarative aircraft (f4bif/data/aircraft/f4) against the built-in compiled
model (f4bif/model): the same tables (read from the same files), the same constants, the same f and
Jacobian at every order (5, 7, 8, 10), and the same special points on a continued branch.

Agreement is measured after scaling each state by a typical size (1 rad, 1 rad/s, 100 m/s), as a normwise
relative error: |scaled difference|_inf / |scaled compiled value|_inf per state vector, and per row for
the Jacobian. The two models reach the same numbers by different sums (wind-axis equations against body
axes, splines built axis by axis in another order), so the differences are rounding.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from f4bif.aircraft import FlightModel, load
from f4bif.cli import main
from f4bif.continuation.equilibria import continue_equilibrium
from f4bif.continuation.system import complex_step_jacobian
from f4bif.errors import DataError
from f4bif.facts import CONTROL_NAMES
from f4bif.io.case import load_case
from f4bif.model.aircraft import DATA_DIR, Aircraft, read_aircraft_yaml
from f4bif.model.tables import VARIABLES_2D, load_tables
from f4bif.runs import build
from support.f4_points import random_state

ROOT = Path(__file__).resolve().parents[1]
D = np.pi / 180
ORDERS = (5, 7, 8, 10)
SCALE = {"p": 1.0, "q": 1.0, "r": 1.0, "alpha": 1.0, "beta": 1.0, "V": 100.0, "phi": 1.0, "theta": 1.0,
         "r_washout": 1.0, "delta_r_act": 1.0}
N_STATES = 48


@pytest.fixture(scope="module")
def model():
    return FlightModel(load("f4"))


def _random_points(n: int, seed: int):
    """States over the tables' range (alpha -90 ... 110 deg, beta -30 ... 30 deg) and controls over their
    travel: (dict of state values, control vector)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        x = random_state(rng)
        u = np.array([rng.uniform(-21, 9) * D, rng.uniform(-30, 30) * D, rng.uniform(-30, 30) * D,
                      rng.uniform(0, 160000), rng.uniform(-22, 22) * D])
        out.append((x, u))
    return out


def test_tables_are_the_compiled_models_files(model):
    """One copy of the data: every table of the definition is a file the compiled model reads, none lives in
    the definition's directory, and each is in per-radian (or dimensionless) units as the definition reads it."""
    ac = Aircraft.from_config(order=8)
    compiled_files = {n: Path(p).resolve() for n, p in ac.aero.tables.files.items()}
    assert set(model.d.tables) == set(compiled_files)
    for name, t in model.d.tables.items():
        assert Path(t.file).resolve() == compiled_files[name]
        assert Path(t.file).resolve().parent == DATA_DIR.resolve()
        assert ac.aero.tables[name].meta["units"] in ("1/rad", "1")
    assert [p.name for p in model.d.path.iterdir()] == ["aircraft.yaml"]


def test_table_dimensions_agree_with_the_csvs():
    """Each table of the definition has the axes of its CSV: alpha for a 1-D table, alpha and the second
    variable (read from the CSV's columns by the built-in loader) with layout wide for a 2-D one. Read from
    the YAML text, so that a disagreement is this one message rather than an error loading the definition."""
    spec = yaml.safe_load((ROOT / "f4bif" / "data" / "aircraft" / "f4" / "aircraft.yaml").read_text())["tables"]
    tabs = load_tables(DATA_DIR)
    wrong = []
    for name, t in tabs.tables.items():
        var = getattr(t, "var", None)
        want = {"alpha": "deg"} if var is None else {"alpha": "deg", var: VARIABLES_2D[var].unit or "1"}
        got = spec[name].get("axes")
        layout = spec[name].get("layout")
        if got != want or (layout == "wide") != (var is not None):
            what = "a 1-D table in alpha" if var is None else f"a table in alpha and {var}"
            fix = "axes: {alpha: deg}" if var is None else \
                f"layout: wide, axes: {{alpha: deg, {var}: {want[var]}}}"
            wrong.append(f"{name}: {Path(tabs.files[name]).name} is {what}, aircraft.yaml has axes {got}"
                         f"{', layout ' + layout if layout else ''} (write {fix})")
    assert not wrong, "tables of f4bif/data/aircraft/f4/aircraft.yaml disagree with their CSVs: " + "; ".join(wrong)


def test_constants_are_the_compiled_models(model):
    d = model.d
    y = read_aircraft_yaml(DATA_DIR / "aircraft.yaml")
    ac = Aircraft.from_config(order=10)
    P = ac.params
    assert d.mass == P.mass and d.g == P.g
    assert (d.inertia["Ixx"], d.inertia["Iyy"], d.inertia["Izz"], d.inertia["Ixz"]) == (P.Ixx, P.Iyy, P.Izz, P.Ixz)
    assert (d.S, d.b, d.cbar) == (P.S, P.b, P.c)
    assert (d.engine.nozzle_x, d.engine.nozzle_z, d.engine.deflection) == (P.nozzle_x, P.nozzle_z, "delta_tv")
    assert d.condition["h"] == ac.altitude
    assert model.atm(d.condition["h"])[0] == P.rho
    assert {k: d.parameters[k] for k in ("yaw_rate_gain", "washout_tau", "actuator_tau")} == {
        "yaw_rate_gain": ac.sas.yaw_rate_gain, "washout_tau": ac.sas.washout_tau,
        "actuator_tau": ac.sas.actuator_tau}
    for order in (5, 7):
        held = d.orders[order].held
        assert {k: held[k] for k in ("V", "phi", "theta") if k in held} == \
            Aircraft.from_config(order=order).fixed_states
    assert d.controls["thrust"].default == y["condition.thrust"]
    assert np.allclose(d.controls["delta_stab"].travel, ac.stabilator_travel, rtol=0, atol=1e-15)
    assert np.isclose(d.controls["delta_tv"].travel[1], ac.nozzle_travel, rtol=0, atol=1e-15)
    for order in ORDERS:
        assert model.state_names(order) == Aircraft.from_config(order=order).state_names


def _normwise(diff, ref, axis=-1):
    return np.max(np.abs(diff), axis=axis) / np.max(np.abs(ref), axis=axis)


@pytest.mark.parametrize("order", ORDERS)
def test_f_and_jacobian_equal_the_compiled_model(model, order):
    ac = Aircraft.from_config(order=order)
    names = model.state_names(order)
    s = np.array([SCALE[n] for n in names])
    f_err, j_err, f_comp = [], [], []
    for x8, u in _random_points(N_STATES, seed=order):
        x = np.array([x8[n] for n in names])
        c = model.controls(dict(zip(CONTROL_NAMES, u)))
        f0 = ac.f(x, u)
        f1 = model.rhs(x, c, None, order=order)
        f_err.append(_normwise((f1 - f0) / s, f0 / s))
        f_comp.append(np.max(np.abs(f1 - f0) / np.maximum(np.abs(f0), 1e-3 * np.max(np.abs(f0 / s)) * s)))
        J0 = ac.jac_x(x, u) * s[None, :] / s[:, None]
        J1 = complex_step_jacobian(lambda z, c=c: model.rhs(z, c, None, order=order), x) * s[None, :] / s[:, None]
        j_err.append(np.max(_normwise(J1 - J0, J0)))
    print(f"order {order}: f normwise max {max(f_err):.2e}, per component (floor 1e-3 of the largest) "
          f"{max(f_comp):.2e}; Jacobian per row max {max(j_err):.2e}")
    assert max(f_err) <= 1e-12
    assert max(j_err) <= 1e-12


def test_order_ten_sas_equilibrium_and_mirror(model):
    """At an equilibrium of the order-10 system the washout state equals r and the actuator the rudder; the
    declared mirror symmetry maps the system onto itself."""
    sysd = model.as_system("delta_r", controls={"delta_r": 2 * D}, order=10)
    x = np.array([0.1, -0.05, 0.2, 0.3, 0.05, 120.0, 0.2, 0.1, 0.2, 2 * D])
    xd = sysd.f(x, [2 * D])
    assert xd[8] == 0.0 and abs(xd[9]) < 1e-15
    Sx, Sp = sysd.symmetry
    np.testing.assert_allclose(sysd.f(Sx(x), Sp([2 * D])), Sx(xd), rtol=1e-13, atol=1e-13)


def _shown(v: float) -> str:
    return f"{v if abs(v) > 1e-12 else 0.0:.6g}"


# A point of the rotating branch of cases/fig1_baseline.yaml with a fold (branch 4 of its discovery; p, q, r,
# alpha, beta, V, phi, theta in rad, rad/s, m/s, rounded to 8 decimals: Newton corrects it) and its delta_stab.
ROTATING = ([-3.75632313, 0.40414444, 1.2180956, -0.30634772, -0.13893403, 188.92847632, -2.82123729, -1.2415695],
            -2.198079)


@pytest.mark.parametrize("start", ["trim", "rotating"])
def test_branch_special_points_equal_the_compiled_model(model, start):
    """Branches of cases/fig1_baseline.yaml (delta_stab free, order 8) continued with the compiled model (the
    case's system) and with the declarative system from the same start: the same points, the same stop
    reasons, the same special points to the printed digit. `trim`: branch A from the case's trim (a Hopf
    point); `rotating`: a rotating branch with a fold, to the table edge in beta."""
    case = load_case(ROOT / "cases" / "fig1_baseline.yaml")
    ac = build.build_aircraft(case)
    system = build.build_system(case, ac)
    x0, par0 = build.start_point(case, ac, system)
    ifree = list(system.par_names).index("delta_stab")
    if start == "rotating":
        x0 = np.array(ROTATING[0])
        par0 = np.array(par0, dtype=float)
        par0[ifree] = ROTATING[1] * D
    options = case.continuation.options
    b0 = continue_equilibrium(system, x0, par0, "delta_stab", options)
    sysd = model.as_system("delta_stab", controls=dict(zip(system.par_names, par0)), order=8)
    b1 = continue_equilibrium(sysd, x0, [par0[ifree]], "delta_stab", options)
    assert b1.n_points == b0.n_points
    assert b1.stop_reason == b0.stop_reason
    assert [sp.type for sp in b1.special_points] == [sp.type for sp in b0.special_points]
    assert b0.special_points
    for a, b in zip(b0.special_points, b1.special_points):
        pa, pb = a.parameter["delta_stab"], b.parameter["delta_stab"]
        assert f"{pa / D:.6g}" == f"{pb / D:.6g}"
        assert abs(pa - pb) <= 1e-12
        assert np.max(np.abs(a.state - b.state)) <= 1e-10
        for sa, sb in zip(a.state, b.state):      # printed to 6 digits (states that are zero but for rounding: 0)
            assert f"{_shown(sa)}" == f"{_shown(sb)}"
    assert np.max(np.abs(b1.parameter - b0.parameter)) <= 1e-10
    assert np.max(np.abs(b1.states - b0.states)) <= 1e-8
    assert np.array_equal(b1.stable, b0.stable)


def test_rhs_and_info_commands():
    runner = CliRunner()
    res = runner.invoke(main, ["rhs", "--aircraft", "f4", "--order", "8", "--state", "alpha=10", "--state", "V=150",
                               "--state", "theta=10", "--control", "delta_stab=-5", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    ac = Aircraft.from_config(order=8)
    x = np.array([0, 0, 0, 10 * D, 0, 150.0, 0, 10 * D])
    f0 = ac.f(x, ac.controls({"delta_stab": -5 * D}))
    f1 = np.array([out["derivative_si"][k] for k in ac.state_names])
    assert np.max(np.abs(f1 - f0) / np.array([1, 1, 1, 1, 1, 100, 1, 1])) <= 1e-12 * np.max(np.abs(f0))
    res = runner.invoke(main, ["rhs", "--aircraft", "f4", "--order", "10", "--state", "r=5"])
    assert res.exit_code == 0 and "r_washout" in res.output and "delta_r_act" in res.output
    res = runner.invoke(main, ["rhs", "--aircraft", "f4", "--order", "7", "--state", "V=120"])
    assert res.exit_code == 2 and "holds V" in res.output
    res = runner.invoke(main, ["info", "--aircraft", "f4"])
    assert res.exit_code == 0, res.output
    assert "Cl_beta" in res.output and "orders 5, 7, 8, 10, 12" in res.output and "reconstruction" in res.output
    res = runner.invoke(main, ["aircraft", "list", "--json"])
    assert "f4" in [i["name"] for i in json.loads(res.output)]


def test_trim_equals_the_compiled_models(model):
    x, u = Aircraft.from_config(order=8).trim_level(150.0)
    r = model.trim(150.0, model.d.condition["h"])
    assert abs(r.states["alpha"] - x[3]) <= 1e-12 and abs(r.states["theta"] - x[7]) <= 1e-12
    # thrust to the trims' tolerances (a residual of 1e-11 m/s^2 in V-dot is 2e-7 N)
    assert abs(r.controls["delta_stab"] - u[0]) <= 1e-12 and abs(r.controls["thrust"] - u[3]) <= 1e-10 * u[3]


def _copy_f4(tmp_path, edit) -> Path:
    """The f4 definition in a directory of its own (table paths made absolute), its text passed through edit."""
    src = load("f4").path
    text = (src / "aircraft.yaml").read_text(encoding="utf-8").replace("../../f4j/", f"{DATA_DIR}/")
    dst = tmp_path / "f4copy"
    dst.mkdir()
    (dst / "aircraft.yaml").write_text(edit(text), encoding="utf-8")
    return dst


def test_alphadot_in_a_force_coefficient_is_solved_from_the_alpha_equation(tmp_path):
    """A force term linear in alphadot makes the alpha equation implicit; f solves it exactly: the alpha-dot
    returned reproduces itself through the alpha equation evaluated with that alpha-dot's coefficients."""
    path = _copy_f4(tmp_path, lambda t: t.replace(
        "CL: [CL_0,", "CL: [{constant: 3.0, times: [alphadot_hat]}, {constant: 0.02, times: [alphadot/1rad/s]}, CL_0,"))
    m = FlightModel(load(str(path)))
    d = m.d
    for x8, u in _random_points(12, seed=11):
        c = m.controls(dict(zip(CONTROL_NAMES, u)))
        x = [x8[n] for n in m.state_names(8)]
        ad = m.rhs(x, c, None, order=8)[3]
        vals = m.held_values(8)
        vals.update(zip(m.state_names(8), x))
        env = m.environment(vals, c, m.params())
        C = m.coefficients(env, alphadot=ad)
        V, al, be = env["V"], env["alpha"], env["beta"]
        p, q, r, ph, th = env["p"], env["q"], env["r"], env["phi"], env["theta"]
        uu, vv, ww = V * np.cos(al) * np.cos(be), V * np.sin(be), V * np.sin(al) * np.cos(be)
        T, dtv = c["thrust"], c["delta_tv"]
        qS = env["qbar"] * d.S
        udot = r * vv - q * ww - d.g * np.sin(th) + (qS * C["CX"] + T * np.cos(dtv)) / d.mass
        wdot = q * uu - p * vv + d.g * np.cos(th) * np.cos(ph) + (qS * C["CZ"] + T * np.sin(dtv)) / d.mass
        again = (uu * wdot - ww * udot) / (uu * uu + ww * ww)
        assert abs(again - ad) <= 1e-12 * max(1.0, abs(ad))
        assert abs(ad - FlightModel(load("f4")).rhs(x, c, None, order=8)[3]) > 1e-9   # the term does act


@pytest.mark.parametrize("edit, key", [
    (lambda t: t.replace("CL: [CL_0,", "CL: [{constant: 1, times: [alphadot_hat, alphadot_hat]}, CL_0,"),
     "aerodynamics.coefficients.CL[0].times"),
    (lambda t: t.replace("{times: [r/1rad/s]}", "{times: [alphadot_hat]}"), "states.r_washout.lag.input[0].times[0]"),
    (lambda t: t.replace("replaces: delta_r", "replaces: delta_x"), "states.delta_r_act.replaces"),
    (lambda t: t.replace("held: {V: 150 m/s}}", "held: {}}"), "orders.7"),
    (lambda t: t.replace("7: {states: [p, q, r, alpha, beta, phi, theta]", "7: {states: [p, q, r, alpha, beta, phi, zeta]"),
     "orders.7.states"),
    (lambda t: t.replace("deflection: delta_tv", "deflection: thrust"), "engine.nozzle.deflection"),
    (lambda t: t.replace("layout: wide, ", ""), "beta_deg=-30"),     # read as long layout: a clear error
    (lambda t: t.replace("axes: wind", "axes: sideways"), "aerodynamics.axes"),
    (lambda t: t.replace("tau: washout_tau", "tau: -1 s"), "states.r_washout.lag.tau"),
])
def test_bad_new_keys_name_file_key_and_value(tmp_path, edit, key):
    path = _copy_f4(tmp_path, edit)
    with pytest.raises(DataError) as info:
        load(str(path))
    assert f"`{key}`" in str(info.value) and "aircraft.yaml" in str(info.value) or "Cl_beta.csv" in str(info.value)
