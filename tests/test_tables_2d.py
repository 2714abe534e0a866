"""Coefficients as tables in two variables: the shipped F-4 tables with some 1-D tables made 2-D (in beta,
delta_stab, phat and rhat). The loader, the numpy build-up, the compiled kernels (f, Jacobians, the range
checks), mirror symmetry and the AUTO-07p C export all handle them."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from f4bif.auto07p.csource import auto_source
from f4bif.errors import DataError, OutOfTableRange
from f4bif.model import Aircraft, fast, load_tables
from f4bif.model.tables import VARIABLES_2D, read_csv, write_table
from f4bif.results import PointType
from f4bif.units import DEG

from support.model_checks import (assert_compiled_equals_reference, assert_jacobians_match_fd, c_harness_error,
                                  declarative_error, f4_definition, mirror_error, pair, states)

SHIPPED = Path(__file__).resolve().parents[1] / "f4bif" / "data" / "f4j"

# coefficient -> (second variable, factor g(s) applied to the shipped 1-D values, s in CSV units); every
# factor in beta, phat or rhat is even, so the aircraft stays mirror-symmetric
GRIDS = {
    "beta": np.arange(-30.0, 30.1, 7.5),
    "delta_stab": np.arange(-24.0, 12.1, 6.0),
    "phat": np.round(np.arange(-0.6, 0.61, 0.2), 10),
    "rhat": np.round(np.arange(-0.6, 0.61, 0.15), 10),
}
MADE_2D = {
    "Cl_p": ("beta", lambda s: 1.0 - 0.6 * np.sin(np.radians(s)) ** 2),
    "Cn_r": ("delta_stab", lambda s: 1.0 + 1.5 * np.radians(s)),    # delta_stab does not change sign
    "Cn_beta": ("rhat", lambda s: 1.0 - 0.8 * s ** 2),
    "Cl_r": ("phat", lambda s: 1.0 + 0.5 * s ** 2),
}


def make_2d(root: Path, name: str, var: str, shape, grid=None) -> None:
    """Rewrite the shipped table `name` in directory root as a 2-D table: values(alpha) * shape(s)."""
    meta, _, rows = read_csv(SHIPPED / f"{name}.csv")
    a = np.array([float(r[1][0]) for r in rows])
    v = np.array([float(r[1][1]) for r in rows])
    s = GRIDS[var] if grid is None else grid
    write_table(root / f"{name}.csv", name, a, v[:, None] * shape(s)[None, :], units=meta["units"],
                provenance="test: shipped table times a shape in a second variable", var=var, grid=s)


@pytest.fixture(scope="module")
def tab2(tmp_path_factory):
    root = tmp_path_factory.mktemp("tab2d")
    for f in SHIPPED.glob("*.csv"):
        shutil.copy(f, root / f.name)
    for name, (var, shape) in MADE_2D.items():
        make_2d(root, name, var, shape)
    return root


@pytest.fixture
def copy(tab2, tmp_path):
    d = tmp_path / "t"
    shutil.copytree(tab2, d)
    return d


def test_loader_reads_the_second_variable_from_the_columns(tab2):
    t = load_tables(tab2)
    assert t.tables_2d == ("Cl_beta", "Cl_p", "Cl_r", "Cn_beta", "Cn_r")
    for name, (var, shape) in MADE_2D.items():
        tb = t[name]
        assert tb.var == var
        np.testing.assert_allclose(tb.grid, GRIDS[var] * VARIABLES_2D[var].factor, rtol=1e-15)
        assert tb.values.shape == (tb.alpha.size, GRIDS[var].size)
    assert t.variable_range("delta_stab") == pytest.approx((-24 * DEG, 12 * DEG), rel=1e-15)
    assert t.variable_range("rhat") == pytest.approx((-0.6, 0.6), rel=1e-15)
    assert t.beta_range == pytest.approx((-30 * DEG, 30 * DEG), rel=1e-15)    # Cl_beta and Cl_p
    with pytest.raises(AttributeError, match="Cn_r is a table in alpha and delta_stab"):
        _ = t["Cn_r"].beta


def test_build_up_evaluates_each_table_at_its_second_variable(tab2):
    """The numpy build-up against an independent evaluation (scipy's splines of the CSV values)."""
    from scipy.interpolate import CubicSpline  # deferred: scipy.interpolate only for this test

    ac = Aircraft.from_config(order=8, aero_tables=str(tab2), backend="numpy")
    t = ac.aero.tables
    a, ds, ph, rh, be = 23.7 * DEG, -13.0 * DEG, 0.21, -0.33, 7.0 * DEG
    c = ac.aero.coefficients(np.asarray(a), beta=be, delta_stab=ds, phat=ph, rhat=rh)
    for name, s in (("Cl_p", be), ("Cn_r", ds), ("Cn_beta", rh), ("Cl_r", ph)):
        tb = t[name]
        # natural cubic in alpha of each column, then in s: the tensor-product natural spline
        col = np.array([CubicSpline(tb.alpha, tb.values[:, j], bc_type="natural")(a) for j in range(tb.grid.size)])
        ref = float(CubicSpline(tb.grid, col, bc_type="natural")(s))
        assert float(c[name]) == pytest.approx(ref, rel=1e-12, abs=1e-15)
    # piecewise() of a 2-D table gives its polynomial pieces
    xs, xt, cc = ac.aero.piecewise("Cn_r")
    assert cc.shape[1] == xs.size - 1 and cc.shape[3] == xt.size - 1
    np.testing.assert_allclose(xt, t["Cn_r"].grid, rtol=0)


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
@pytest.mark.parametrize("order,kind", [(8, "cubic"), (10, "pchip"), (5, "linear"), (7, "akima")])
def test_compiled_equals_reference(tab2, order, kind):
    fa, ra = pair(tab2, order, kind)
    assert fa.compiled() is not None
    X, U = states(fa, np.random.default_rng(order), 40)
    assert_compiled_equals_reference(fa, ra, X, U)
    # the 2-D tables matter: the same states on the shipped (1-D) tables give another f
    plain = Aircraft.from_config(order=order, interpolation=kind,
                                 fixed_states={"V": 131.0, "phi": 0.0, "theta": 0.05} if order in (5, 7) else None,
                                 sas={"yaw_rate_gain": 0.8} if order == 10 else None)
    assert np.abs(plain.f(X, U) - fa.f(X, U)).max() > 1e-3


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_exact_jacobian_matches_finite_differences(tab2):
    fa, _ = pair(tab2, 8)
    X, U = states(fa, np.random.default_rng(3), 6)
    assert_jacobians_match_fd(fa, X, U)


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_mirror_symmetric_when_even_and_not_otherwise(tab2, copy):
    fa, _ = pair(tab2, 10)
    X, U = states(fa, np.random.default_rng(11), 30)
    assert mirror_error(fa, X, U) < 1e-13
    # a table odd in rhat breaks the symmetry (the check can fail)
    make_2d(copy, "Cn_beta", "rhat", lambda s: 1.0 + 0.8 * s)
    odd, _ = pair(copy, 10)
    assert mirror_error(odd, X, U) > 1e-4


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_outside_a_second_grid_is_the_error_of_beta(tab2):
    fa, ra = pair(tab2, 8)
    x = fa.default_state(alpha=10 * DEG)
    u = fa.controls()
    cm = fa.compiled()
    X, U = x.reshape(1, -1), u.reshape(1, -1).copy()
    out = np.empty_like(X)
    assert fast.f_batch(X, U, out, cm.iv, cm.fv) == 0
    U[0, 0] = -25 * DEG                                   # delta_stab below the Cn_r grid (-24 deg)
    assert fast.f_batch(X, U, out, cm.iv, cm.fv) == 3
    for ac in (fa, ra):
        with pytest.raises(OutOfTableRange, match=r"delta_stab = -25 deg is outside the table range \[-24, 12\]"):
            ac.f(x, U[0])
        with pytest.raises(OutOfTableRange, match="delta_stab"):
            ac.jac_x(x, U[0])
    xr = x.copy()
    xr[fa.state_names.index("r")] = 0.7 * 2 * x[fa.state_names.index("V")] / fa.params.b     # rhat = 0.7
    for ac in (fa, ra):
        with pytest.raises(OutOfTableRange, match="rhat = 0.7 is outside"):
            ac.f(xr, u)
    # beta keeps its check: the tightest beta grid (Cl_beta, Cl_p)
    xb = x.copy()
    xb[fa.state_names.index("beta")] = 31 * DEG
    with pytest.raises(OutOfTableRange, match="beta = 31 deg"):
        fa.f(xb, u)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
@pytest.mark.parametrize("order,kind", [(8, "cubic"), (10, "pchip")])
def test_auto07p_c_export_equals_f(tab2, tmp_path, order, kind):
    ac = Aircraft.from_config(order=order, interpolation=kind, aero_tables=str(tab2),
                              sas={"yaw_rate_gain": 0.8} if order == 10 else None)
    sysm = ac.as_system(free="delta_stab")
    src = auto_source(ac, 0, 1.0, np.zeros(ac.n), sysm.meta["par0"], header="harness")
    assert "T2_Cn_r" in src and "T2_Cl_p" in src and "T2_Cn_beta" in src and "T2_Cl_r" in src
    X, P = states(ac, np.random.default_rng(5), 200)
    err = c_harness_error(src, sysm, X, P, tmp_path)
    assert err < 1e-9, f"largest relative difference {err:.2e}"


def _one_error(d) -> DataError:
    with pytest.raises(DataError) as e:
        load_tables(d)
    assert "\n" not in str(e.value)
    return e.value


def test_bad_column_name(copy):
    f = copy / "Cn_r.csv"
    f.write_text(f.read_text().replace("delta_stab_deg=0,", "stab_deg=0,"))
    err = _one_error(copy)
    assert err.file == str(f) and err.value == "stab_deg=0"
    assert "`<var>=<value>`" in str(err) and "`delta_stab_deg`" in str(err)


def test_two_variables_in_one_table(copy):
    f = copy / "Cn_r.csv"
    f.write_text(f.read_text().replace("delta_stab_deg=0,", "beta_deg=0,"))
    err = _one_error(copy)
    assert err.file == str(f) and "one second variable" in str(err)


@pytest.mark.parametrize("var,grid,msg", [
    ("delta_stab", np.arange(-18.0, 12.1, 6.0), r"delta_stab grid must cover -21 \.\.\. 9 deg \(it runs -18"),
    ("rhat", np.array([-0.4, 0.0, 0.5]), r"rhat grid must cover -0\.5 \.\.\. 0\.5 \(it runs -0\.4"),
    ("phat", np.array([-0.5, 0.2, 0.1, 0.5]), r"phat grid must increase strictly \(0\.2 is followed by 0\.1"),
])
def test_uncovered_or_unordered_grid(copy, var, grid, msg):
    make_2d(copy, "Cn_r", var, lambda s: 1.0 + 0 * s, grid=grid)
    err = _one_error(copy)
    assert err.file == str(copy / "Cn_r.csv")
    assert re.search(msg, str(err)), str(err)


def test_cl_beta_stays_a_table_in_beta(copy):
    make_2d(copy, "Cl_da", "beta", lambda s: 1.0 + 0 * s)    # any coefficient may be 2-D in beta
    assert load_tables(copy)["Cl_da"].var == "beta"
    (copy / "Cl_beta.csv").write_text((copy / "Cl_beta.csv").read_text().replace("beta_deg=", "rhat="))
    err = _one_error(copy)
    assert "Cl_beta is a table in alpha and beta" in str(err)


def test_non_finite_value_in_a_2d_table(copy):
    f = copy / "Cn_beta.csv"
    lines = f.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("10,"))
    fields = lines[i].split(",")
    fields[3] = "nan"
    lines[i] = ",".join(fields)
    f.write_text("\n".join(lines) + "\n")
    err = _one_error(copy)
    assert err.file == str(f) and "finite" in str(err)


# ---- the generator: X(alpha, s) = X0(alpha) + D(alpha) g(s) -------------------------------------------

INCREMENT = {"Cn_r": {"variable": "delta_stab", "grid": [-24.0, -21.0, -15.0, -9.0, -3.0, 0.0, 3.0, 9.0, 12.0],
                      "D": [(-90, 0.0), (20, 0.0), (40, 0.1), (60, 0.2), (110, 0.0)],
                      "g": [(-24, -1.0), (-10, -0.3), (0, 0.0), (12, 0.2)]},
             "Cl_p": {"variable": "beta", "grid": [-30.0, -20.0, -10.0, -5.0, 0.0, 5.0, 10.0, 20.0, 30.0],
                      "D": [(-90, 0.0), (10, 0.0), (30, -0.2), (50, 0.0), (110, 0.0)],
                      "g": [(-30, 1.0), (-10, 0.6), (0, 0.0), (10, 0.6), (30, 1.0)]}}


def _header_line(path: Path, start: str) -> str:
    """The rest of the header line of `path` that starts with `start`."""
    return next(ln[len(start):] for ln in path.read_text().splitlines() if ln.startswith(start))


def _knots(text: str) -> list[tuple[float, float]]:
    return [tuple(float(z) for z in kv.split(":")) for kv in text.split()]


def _increment_knots(line: str, which: str) -> list[tuple[float, float]]:
    """Knots of curve `which` ("D" or "g") from the increment line of a generated 2-D table."""
    part = next(p for p in line.split(";") if p.strip().startswith(f"{which} knots"))
    return _knots(part.split("):", 1)[1])


def test_generator_makes_the_2d_table_it_claims(tmp_path, monkeypatch):
    from scipy.interpolate import PchipInterpolator  # deferred: scipy.interpolate only for this test

    from f4bif.calibration import model as CM
    from f4bif.calibration import reconstruct as R

    # a fitted value of an increment's knot is applied like any other (fitted_knots.json's "knots")
    fit = R.load_fit()
    fit = {**fit, "knots": {**fit["knots"], "Cn_r.D": {"40": 0.15}}}
    monkeypatch.setattr(R, "load_fit", lambda path=None: fit)
    R.write(tmp_path, increments=INCREMENT)
    t = load_tables(tmp_path)
    assert t.tables_2d == ("Cl_beta", "Cl_p", "Cn_r")
    for name, inc in INCREMENT.items():
        tb = t[name]
        assert tb.var == inc["variable"]
        np.testing.assert_allclose(tb.grid, np.asarray(inc["grid"]) * VARIABLES_2D[inc["variable"]].factor,
                                   rtol=1e-15)
        path = tmp_path / f"{name}.csv"
        x0 = _knots(_header_line(path, "# knots (alpha_deg:value): "))
        line = _header_line(path, f"# {inc['variable']} increment: ")
        D, g = _increment_knots(line, "D"), _increment_knots(line, "g")
        expect_D = {float(a): float(v) for a, v in inc["D"]}
        if name == "Cn_r":
            expect_D[40.0] = 0.15
        assert D == sorted(expect_D.items())
        assert g == [(float(a), float(v)) for a, v in inc["g"]]
        a_deg = np.degrees(tb.alpha)
        def pchip(pts, x):
            return PchipInterpolator(*np.array(pts).T)(x)

        ref = pchip(x0, a_deg)[:, None] + pchip(D, a_deg)[:, None] * pchip(g, np.asarray(inc["grid"]))[None, :]
        np.testing.assert_allclose(tb.values, ref, rtol=5e-8, atol=1e-9)        # the CSV's 8 digits
        assert np.abs(tb.values - tb.values[:, [list(inc["grid"]).index(0.0)]]).max() > 0.05
    # Cl_beta and the 1-D tables are the shipped ones
    for name in ("Cl_beta", "CL_0", "Cn_beta"):
        assert (tmp_path / f"{name}.csv").read_text() == (SHIPPED / f"{name}.csv").read_text()
    # the calibration's in-memory aircraft has the same tables as the written files
    ac = CM.aircraft(R.knot_set(increments=INCREMENT), increments=INCREMENT)
    assert ac.aero.variable("Cn_r") == "delta_stab" and ac.aero.variable("Cl_p") == "beta"
    disk = Aircraft.from_config(order=8, aero_tables=str(tmp_path))
    x = disk.default_state(alpha=45 * DEG)
    x[[0, 2, 4]] = 0.2, -0.3, 5 * DEG
    u = disk.controls({"delta_stab": -15 * DEG})
    np.testing.assert_allclose(ac.f(x, u), disk.f(x, u), rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("edit,msg", [
    (lambda inc: inc.update(variable="alpha"), "variable"),
    (lambda inc: inc.update(grid=[-10.0, 0.0, 9.0]), "grid"),
    (lambda inc: inc.update(g=[(-10, 0.0), (12, 1.0)]), "'g'"),
    (lambda inc: inc.pop("D"), "missing D"),
])
def test_generator_rejects_a_bad_increment(edit, msg):
    from f4bif.calibration import reconstruct as R

    inc = {k: (list(v) if isinstance(v, list) else v) for k, v in INCREMENT["Cn_r"].items()}
    edit(inc)
    with pytest.raises(ValueError, match=rf"INCREMENTS_2D\['Cn_r'\].*{msg}"):
        R.tables(increments={"Cn_r": inc})


def test_declarative_definition_expresses_the_2d_tables(tab2, tmp_path):
    """The F-4 definition with its tables read from the 2-D set, the 2-D ones written `layout: wide` with
    the second variable as axis, gives f4bif's f."""
    d = f4_definition(tab2)
    for name, (var, _) in MADE_2D.items():
        d["tables"][name].update(layout="wide", axes={"alpha": "deg", var: VARIABLES_2D[var].unit or "1"})
    err = declarative_error(d, tab2, tmp_path, lambda ac: states(ac, np.random.default_rng(21), 30))
    print(f"declarative against f4bif with 2-D tables: largest relative difference {err:.2e}")
    assert err < 1e-11, f"largest relative difference {err:.2e}"


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_compiled_corrector_gives_the_python_branch(tab2, monkeypatch):
    """The compiled corrector evaluates the 2-D tables as f does: the same branch to the last bit as the
    Python corrector, and special points that differ from the shipped (1-D) tables' ones."""
    import f4bif.continuation.equilibria as equilibria  # deferred: continuation only for this test
    from f4bif.continuation.options import ContinuationOptions

    def branch(ac, compiled=True):
        system = ac.as_system(free="delta_stab", controls={"delta_stab": -2.0 * DEG})
        x0 = ac.trim(ac.controls({"delta_stab": -2.0 * DEG}), ac.default_state(alpha=8 * DEG))
        opts = ContinuationOptions(ds=0.01, ds_max=0.1, max_steps=300, p_min=-21 * DEG, p_max=9 * DEG)
        if not compiled:
            monkeypatch.setattr(equilibria, "compiled_step", lambda *a, **k: None)
        else:
            assert equilibria.compiled_step(system, system.meta["par0"], 0) is not None
        return equilibria.continue_equilibrium(system, x0, system.meta["par0"], "delta_stab", opts)

    ac = Aircraft.from_config(order=8, aero_tables=str(tab2))
    shipped = branch(Aircraft.from_config(order=8))
    compiled = branch(ac)
    python = branch(ac, compiled=False)
    assert compiled.n_points == python.n_points and np.array_equal(compiled.states, python.states)
    assert [(sp.type, sp.parameter) for sp in compiled.special_points] == \
        [(sp.type, sp.parameter) for sp in python.special_points]
    hopf = [sp.parameter["delta_stab"] for sp in compiled.special_points if sp.type == PointType.HB]
    hopf0 = [sp.parameter["delta_stab"] for sp in shipped.special_points if sp.type == PointType.HB]
    print(f"Hopf delta_stab: shipped {np.degrees(hopf0)} deg, with the 2-D tables {np.degrees(hopf)} deg")
    assert hopf and hopf0 and min(abs(h - hopf0[0]) for h in hopf) > 0.005 * DEG


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_simulation_stops_at_the_edge_of_a_second_grid(tab2, monkeypatch):
    """A stabilator ramp past the Cn_r(alpha, delta_stab) grid (-24 deg) stops the run with the model-range
    message naming delta_stab, as beta leaving its tables does; the compiled closed loop and the Python
    chain give the same run to the last bit."""
    from f4bif.simulate import integrate as I  # deferred: simulation only for this test
    from f4bif.simulate import programs as P

    ac = Aircraft.from_config(order=8, aero_tables=str(tab2))
    u0 = ac.controls({"delta_stab": -2 * DEG})
    x0 = ac.trim(u0, ac.default_state(alpha=8 * DEG))
    x0[0] = 0.05                                          # a small roll rate: the lateral tables act
    progs = P.ControlPrograms(tuple(ac.control_names), tuple(u0), {"delta_stab": P.Ramp(0.5, 4.5, -2 * DEG,
                                                                                        -30 * DEG)})
    opts = I.SimulationOptions(rtol=1e-8, atol=1e-10, sample_rate=10.0)
    a = I.simulate(ac, x0, progs, (0.0, 6.0), options=opts)
    monkeypatch.setattr(I, "compiled_loop", lambda *args, **kw: None)
    b = I.simulate(ac, x0, progs, (0.0, 6.0), options=opts)
    assert a.status == 1 and "delta_stab" in a.message and "outside the table range" in a.message, a.message
    # the ramp reaches -24 deg at t = 4.0 s; a control has no range event, so the run ends where the
    # integration segment in which a stage left the grid began (the ramp's start, 0.5 s)
    assert a.t[-1] == pytest.approx(0.5)
    assert re.search(r"delta_stab = -24\.\d+ deg is outside the table range \[-24, 12\] deg", a.message)
    assert a.message == b.message and np.array_equal(a.x, b.x) and np.array_equal(a.t, b.t)
