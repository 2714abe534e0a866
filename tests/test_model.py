"""Aircraft model: f against an independent implementation, exact Jacobians, symmetry, orders, trim, ranges."""

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from f4bif.model import Aircraft, CONTROL_NAMES, OutOfTableRange, TrimError, load_tables
from f4bif.model.atmosphere import FT, density, isa
from f4bif.model.equations import loads
from f4bif.model.interp import KINDS

DEG = math.pi / 180


@pytest.fixture(scope="module")
def ac8(tables):
    return Aircraft.from_config(order=8, aero_tables=tables)


def random_states(ac, rng, n):
    """Random states well inside the tables, with non-trivial rates and angles."""
    cols = {"p": (-1, 1), "q": (-0.5, 0.5), "r": (-0.8, 0.8), "alpha": (-60 * DEG, 80 * DEG),
            "beta": (-20 * DEG, 20 * DEG), "V": (60, 250), "phi": (-1.2, 1.2), "theta": (-1.0, 1.0),
            "r_washout": (-0.5, 0.5), "delta_r_act": (-0.2, 0.2)}
    return np.stack([rng.uniform(*cols[s], n) for s in ac.state_names], axis=-1)


def test_isa_density_at_15000_ft():
    T, p, rho = isa(15000 * FT)
    assert rho == pytest.approx(0.7711, abs=5e-5)     # 1976 US Standard Atmosphere tables: 0.77106
    assert T == pytest.approx(258.43, abs=0.05) and p == pytest.approx(57182, rel=1e-3)
    assert density(0.0) == pytest.approx(1.225, abs=1e-4)


def reference_f(x, u, tab, P):
    """An independent scalar implementation written from docs/model.md (scipy splines, math module)."""
    p, q, r, al, be, V, ph, th = (float(v) for v in x)
    d_stab, da, dr, T, dtv = (float(v) for v in u)
    c = {n: float(CubicSpline(t.alpha, t.values, bc_type="natural")(al))
         for n, t in tab.tables.items() if n != "Cl_beta"}
    cb = tab["Cl_beta"]
    col = CubicSpline(cb.alpha, cb.values, bc_type="natural")(al)
    clb = float(CubicSpline(cb.beta, col, bc_type="natural")(be))
    qs = 0.5 * P.rho * V ** 2 * P.S
    ph_, qh, rh = p * P.b / (2 * V), q * P.c / (2 * V), r * P.b / (2 * V)
    CL = c["CL_0"] + c["CL_de"] * d_stab + c["CL_q"] * qh
    CD = c["CD_0"] + c["CD_de"] * d_stab
    CY = c["CY_beta"] * be + c["CY_da"] * da + c["CY_dr"] * dr + c["CY_p"] * ph_ + c["CY_r"] * rh
    Cl = clb * be + c["Cl_da"] * da + c["Cl_dr"] * dr + c["Cl_p"] * ph_ + c["Cl_r"] * rh
    Cn = c["Cn_beta"] * be + c["Cn_da"] * da + c["Cn_dr"] * dr + c["Cn_p"] * ph_ + c["Cn_r"] * rh
    m, g = P.mass, P.g
    # body-axis non-aerodynamic forces, then the wind-axis rotation
    F = np.array([-m * g * math.sin(th) + T * math.cos(dtv), m * g * math.sin(ph) * math.cos(th),
                  m * g * math.cos(ph) * math.cos(th) + T * math.sin(dtv)])
    ca, sa, cbt, sbt = math.cos(al), math.sin(al), math.cos(be), math.sin(be)
    Cwb = np.array([[ca * cbt, sbt, sa * cbt], [-ca * sbt, cbt, -sa * sbt], [-sa, 0, ca]])
    Xw, Yw, Zw = Cwb @ F + qs * np.array([-CD + CY * sbt, CY * cbt, -CL])
    ad = q - math.tan(be) * (p * ca + r * sa) + Zw / (m * V * cbt)
    Cm = c["Cm_0"] + c["Cm_de"] * d_stab + c["Cm_q"] * qh + c["Cm_adot"] * ad * P.c / (2 * V)
    L, N = qs * P.b * Cl, qs * P.b * Cn
    M = qs * P.c * Cm + P.nozzle_z * T * math.cos(dtv) - P.nozzle_x * T * math.sin(dtv)
    I = np.array([[P.Ixx, -P.Ixz], [-P.Ixz, P.Izz]])
    pd, rd = np.linalg.solve(I, [q * r * (P.Iyy - P.Izz) + P.Ixz * p * q + L,
                                 p * q * (P.Ixx - P.Iyy) - P.Ixz * q * r + N])
    qd = (r * p * (P.Izz - P.Ixx) + P.Ixz * (r * r - p * p) + M) / P.Iyy
    return np.array([pd, qd, rd, ad, p * sa - r * ca + Yw / (m * V), Xw / m,
                     p + math.tan(th) * (q * math.sin(ph) + r * math.cos(ph)), q * math.cos(ph) - r * math.sin(ph)])


def test_f_matches_independent_implementation(ac8, tables, random_controls):
    rng = np.random.default_rng(1)
    tab = load_tables(tables)
    X, U = random_states(ac8, rng, 6), random_controls(rng, 6)
    got = ac8.f(X, U)
    for x, u, g in zip(X, U, got):
        ref = reference_f(x, u, tab, ac8.params)
        np.testing.assert_allclose(g, ref, rtol=1e-11, atol=1e-12 * np.max(np.abs(ref)))


def test_batch_equals_loop_and_broadcasts(ac8, random_controls):
    rng = np.random.default_rng(2)
    X, U = random_states(ac8, rng, 5), random_controls(rng, 5)
    batch = ac8.f(X, U)
    for k in range(5):
        np.testing.assert_array_equal(batch[k], ac8.f(X[k], U[k]))
    assert ac8.f(X.reshape(5, 1, 8), U[0]).shape == (5, 1, 8)


def fd_jacobian(fun, z, h):
    """4th-order central differences (test oracle only)."""
    cols = []
    for j in range(z.size):
        e = np.zeros(z.size)
        e[j] = h[j]
        cols.append((-fun(z + 2 * e) + 8 * fun(z + e) - 8 * fun(z - e) + fun(z - 2 * e)) / (12 * h[j]))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("order", [5, 7, 8, 10])
def test_jacobians_against_finite_differences(tables, order, kind, random_controls):
    ac = Aircraft.from_config(order=order, interpolation=kind, aero_tables=tables)
    rng = np.random.default_rng(order * 10 + KINDS.index(kind))
    for x, u in zip(random_states(ac, rng, 3), random_controls(rng, 3)):
        Jx, Ju = ac.jac_x(x, u), ac.jac_u(x, u)
        assert Jx.shape == (ac.n, ac.n) and Ju.shape == (ac.n, 5)
        hx = 1e-5 * np.maximum(1.0, np.abs(x))
        hu = 1e-5 * np.maximum(1.0, np.abs(u))
        Fx = fd_jacobian(lambda z: ac.f(z, u), x, hx)
        Fu = fd_jacobian(lambda z: ac.f(x, z), u, hu)
        np.testing.assert_allclose(Jx, Fx, rtol=1e-6, atol=1e-7 * np.max(np.abs(Fx)))
        np.testing.assert_allclose(Ju, Fu, rtol=1e-6, atol=1e-7 * np.max(np.abs(Fu)))


def test_batched_jacobian(ac8, random_controls):
    rng = np.random.default_rng(3)
    X, U = random_states(ac8, rng, 4), random_controls(rng, 4)
    J = ac8.jac_x(X, U)
    assert J.shape == (4, 8, 8)
    np.testing.assert_array_equal(J[2], ac8.jac_x(X[2], U[2]))


@pytest.mark.parametrize("order", [5, 7, 8, 10])
def test_mirror_symmetry(tables, order, random_controls):
    ac = Aircraft.from_config(order=order, aero_tables=tables)
    rng = np.random.default_rng(4)
    X, U = random_states(ac, rng, 8), random_controls(rng, 8)
    assert ac._fixed_all["phi"] == 0.0   # held phi = 0: the mirror maps the reduced subspace to itself
    lhs = ac.f(ac.mirror_state(X), ac.mirror_controls(U))
    rhs = ac.mirror_state(ac.f(X, U))
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12 * np.max(np.abs(rhs)))
    assert np.any(ac.mirror_state(X) != X)


def test_symmetric_states_have_no_lateral_loads(ac8, random_controls):
    rng = np.random.default_rng(5)
    X, U = random_states(ac8, rng, 10), random_controls(rng, 10)
    X[:, [0, 2, 4, 6]] = 0.0          # p = r = beta = phi = 0
    U[:, [1, 2]] = 0.0                # delta_a = delta_r = 0
    ld = loads(X, U, ac8.params)
    scale = ac8.params.mass * ac8.params.g
    assert np.max(np.abs(ld["Y_w"])) <= 1e-12 * scale
    assert np.max(np.abs(ld["L"])) <= 1e-12 * scale and np.max(np.abs(ld["N"])) <= 1e-12 * scale
    xd = ac8.f(X, U)
    assert np.max(np.abs(xd[:, [0, 2, 4, 6]])) <= 1e-14
    assert np.min(np.abs(ld["Z_w"])) > 0      # the longitudinal loads are not trivially zero


def test_level_trim_balances_lift_and_weight(ac8):
    x, u = ac8.trim_level(150.0)
    assert np.max(np.abs(ac8.f(x, u))) < 1e-9
    alpha, V = x[3], x[5]
    assert 0 < alpha < 12 * DEG and x[7] == pytest.approx(alpha, abs=1e-15)
    P = ac8.params
    c = loads(x, u, P)["coefficients"]
    lift = 0.5 * P.rho * V ** 2 * P.S * float(c["CL"])
    thrust_normal = u[3] * math.sin(alpha - u[4])
    assert lift + thrust_normal == pytest.approx(P.mass * P.g, rel=1e-10)
    drag = 0.5 * P.rho * V ** 2 * P.S * float(c["CD"])
    assert u[3] * math.cos(alpha - u[4]) == pytest.approx(drag, rel=1e-9)
    assert float(c["Cm"]) == pytest.approx(0.0, abs=1e-12)


def test_symmetric_trim_and_general_trim_agree(ac8):
    x, u = ac8.trim_symmetric(10 * DEG, ac8.controls())
    assert np.max(np.abs(ac8.f(x, u))) < 1e-9 and x[3] == 10 * DEG
    x2 = ac8.trim(u, x + np.array([0.01, 0.01, -0.01, 0.02, 0.01, 5.0, 0.02, 0.03]))
    np.testing.assert_allclose(x2, x, rtol=1e-8, atol=1e-9)
    # thrust vectoring as the unknown: positive delta_tv pitches nose up, so it trims a nose-down stabilator
    u_tv = ac8.controls({"delta_stab": u[0] + 2 * DEG})
    _, u3 = ac8.trim_symmetric(10 * DEG, u_tv, unknown="delta_tv")
    assert u3[4] > 0


def test_trim_error_is_clear(ac8):
    with pytest.raises(TrimError, match="outside the tables"):
        ac8.trim(ac8.controls(), np.array([0, 0, 0, 2.5, 0, 150, 0, 0]))
    with pytest.raises(TrimError, match="trim"):
        ac8.trim(ac8.controls(), np.array([0, 0, 0, 0.1, 0, 150, 0, 0.1]), max_iter=1)


@pytest.mark.parametrize("order", [5, 7, 10])
def test_reduced_orders_agree_with_8th_on_their_subspace(tables, order, random_controls):
    fixed = {"V": 123.0, "phi": 0.2, "theta": 0.1}
    held = {5: ("V", "phi", "theta"), 7: ("V",), 10: ()}[order]
    ac = Aircraft.from_config(order=order, aero_tables=tables, fixed_states={k: fixed[k] for k in held},
                              sas={"yaw_rate_gain": 0.7} if order == 10 else None)
    ac8 = Aircraft.from_config(order=8, aero_tables=tables)
    rng = np.random.default_rng(order)
    X, U = random_states(ac, rng, 6), random_controls(rng, 6)
    X8 = ac.expand(X)
    if order == 10:
        U8 = U.copy()
        U8[:, 2] = X[:, 9]            # the aerodynamics see the actuator's rudder
        np.testing.assert_allclose(ac.f(X, U)[:, :8], ac8.f(X8, U8), rtol=1e-14, atol=1e-14)
    else:
        for k, s in enumerate(("p", "q", "r", "alpha", "beta", "V", "phi", "theta")):
            if s in held:
                np.testing.assert_array_equal(X8[:, k], fixed[s])
        idx = [ac8.state_names.index(s) for s in ac.state_names]
        np.testing.assert_allclose(ac.f(X, U), ac8.f(X8, U)[:, idx], rtol=1e-14, atol=1e-14)


def test_sas_keeps_equilibria_and_changes_stability(tables, ac8):
    x8, u = ac8.trim_symmetric(15 * DEG, ac8.controls())
    ac10 = Aircraft.from_config(order=10, aero_tables=tables, sas={"yaw_rate_gain": 1.5})
    x10 = np.concatenate([x8, [x8[2], u[2]]])
    assert np.max(np.abs(ac10.f(x10, u))) < 1e-9
    ev8 = np.linalg.eigvals(ac8.jac_x(x8, u))
    ev10 = np.linalg.eigvals(ac10.jac_x(x10, u))
    assert ev10.size == 10
    assert not np.allclose(np.sort_complex(ev10)[:8], np.sort_complex(ev8))
    ac0 = Aircraft.from_config(order=10, aero_tables=tables, sas={"yaw_rate_gain": 0.0})
    ev0 = np.linalg.eigvals(ac0.jac_x(x10, u))      # zero gain: the 8 modes plus -1/tau_w, -1/tau_a
    extra = np.array([-1.0 / ac0.sas.washout_tau, -1.0 / ac0.sas.actuator_tau])
    np.testing.assert_allclose(np.sort_complex(ev0), np.sort_complex(np.concatenate([ev8, extra])),
                               rtol=1e-8, atol=1e-10)


def test_out_of_range_raises(ac8):
    x = ac8.default_state(10 * DEG)
    x[3] = 111 * DEG
    with pytest.raises(OutOfTableRange) as e:
        ac8.f(x, ac8.controls())
    assert e.value.variable == "alpha" and e.value.hi == pytest.approx(110 * DEG)
    with pytest.raises(OutOfTableRange, match="alpha = 111 deg"):
        ac8.check_range(x)
    x[3], x[4] = 0.0, -31 * DEG
    with pytest.raises(OutOfTableRange, match="beta = -31 deg"):
        ac8.f(x, ac8.controls())
    with pytest.raises(OutOfTableRange):
        ac8.check_range(x)
    ac8.check_range(ac8.default_state(10 * DEG))
    lo, hi = ac8.state_bounds
    assert lo[3] == pytest.approx(-90 * DEG) and hi[4] == pytest.approx(30 * DEG)


def test_as_system_scales_the_free_control(ac8):
    sys_ = ac8.as_system(free="delta_stab", controls={"delta_stab": -8 * DEG}, scale=4.0)
    assert sys_.n == 8 and sys_.npar == 5 and tuple(sys_.par_names) == CONTROL_NAMES
    par0 = sys_.meta["par0"]
    assert par0[0] == pytest.approx(-2 * DEG) and par0[3] == 60000.0
    x = ac8.default_state(12 * DEG)
    u = par0.copy()
    u[0] *= 4.0
    np.testing.assert_array_equal(sys_.f(x, par0), ac8.f(x, u))
    np.testing.assert_allclose(sys_.dfdp(x, par0)[:, 0], 4.0 * ac8.jac_u(x, u)[:, 0], rtol=1e-14)
    np.testing.assert_array_equal(sys_.dfdx(x, par0), ac8.jac_x(x, u))
    Sx, Sp = sys_.symmetry
    assert Sp(np.arange(5.0)).tolist() == [0, -1, -2, 3, 4]
    assert Sx(np.arange(8.0)).tolist() == [-0.0, 1, -2, 3, -4, 5, -6, 7]


def test_config_errors(tables):
    """The model raises DataError with keys relative to a case's `model` section; the run layer's
    CaseError.wrap(prefix="model") gives the case-file key."""
    from f4bif.errors import CaseError, DataError
    with pytest.raises(DataError, match="`order`") as e:
        Aircraft.from_config(order=6, aero_tables=tables)
    assert e.value.key == "order" and e.value.value == 6
    wrapped = CaseError.wrap(e.value, file="case.yaml", prefix="model")
    assert str(wrapped) == "case.yaml: `model.order`: must be 5, 7, 8 or 10 (got 6)"
    with pytest.raises(DataError, match="`interpolation`"):
        Aircraft.from_config(interpolation="spline", aero_tables=tables)
    with pytest.raises(DataError, match="`sas.gain`"):
        Aircraft.from_config(order=10, aero_tables=tables, sas={"gain": 1.0})
    with pytest.raises(DataError, match="`sas`: SAS gains need model.order 10"):
        Aircraft.from_config(order=8, aero_tables=tables, sas={"yaw_rate_gain": 1.0})
    with pytest.raises(DataError, match="`fixed_states.psi`"):
        Aircraft.from_config(order=7, aero_tables=tables, fixed_states={"psi": 0.0})
    with pytest.raises(DataError, match="controls.thrust_N"):
        Aircraft.from_config(aero_tables=tables).controls({"thrust_N": 1.0})


def test_summary_says_reconstruction(ac8):
    s = Aircraft.from_config(order=8).summary()          # the shipped data set
    assert "reconstruction" in s and "not the Mitchell" in s
    s = ac8.summary()                                    # a user's (here synthetic) tables: not called the reconstruction
    assert "your tables" in s and "not the Mitchell" not in s


@pytest.mark.parametrize("order", [5, 7, 8, 10])
def test_symmetric_trim_every_order(tables, order):
    ac = Aircraft.from_config(order=order, aero_tables=tables)
    x, u = ac.trim_symmetric(4 * DEG, ac.controls())    # at 150 m/s lift < weight: a steady climb at 7th
    assert np.max(np.abs(ac.f(x, u))) < 1e-9
    assert x[ac.state_names.index("alpha")] == 4 * DEG
    assert np.all(x[[ac.state_names.index(s) for s in ("p", "r", "beta")]] == 0)


def test_units_and_names(ac8, tables):
    assert ac8.state_units == ("rad/s",) * 3 + ("rad", "rad", "m/s", "rad", "rad")
    assert ac8.state_display_units[3] == "deg" and ac8.control_units[3] == "N"
    lim = ac8.control_limits
    assert lim["delta_stab"] == pytest.approx((-21 * DEG, 9 * DEG)) and lim["delta_tv"][1] == pytest.approx(22 * DEG)
    ac10 = Aircraft.from_config(order=10, aero_tables=tables)
    assert ac10.state_names[-2:] == ("r_washout", "delta_r_act")
    assert ac10.state_display_units[-2:] == ("deg/s", "deg")


def test_aircraft_yaml_errors(tables, tmp_path):
    from f4bif.errors import DataError
    from f4bif.model.aircraft import DATA_DIR
    good = (DATA_DIR / "aircraft.yaml").read_text()
    f = tmp_path / "aircraft.yaml"
    for old, new, match in (("mass: 17642.0", "mass: heavy", "`mass`: must be a number"),
                            ("mass: 17642.0", "mass: -1.0", "`mass`: must be positive"),
                            ("  Iyy: 165669.0\n", "", "`inertia.Iyy`: missing value"),
                            ("geometry:", "geom:", "`geometry`: missing section"),
                            ("[-21.0, 9.0]", "[9.0, -21.0]", "stabilator_travel_deg")):
        assert old in good
        f.write_text(good.replace(old, new))
        with pytest.raises(DataError, match=match) as e:
            Aircraft.from_config(aero_tables=tables, aircraft_data=f)
        assert str(f) in str(e.value)
