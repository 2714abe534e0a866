"""Increment tables: a coefficient X(alpha, s1, s2) = base(alpha, s1) + inc(alpha, s2), the increment a file
`<coefficient>.<variable>.csv` beside the 24 base tables. Synthetic data: the shipped tables with Cl_p made
2-D in phat plus an increment Cl_p.beta, and Cn_beta plus an increment Cn_beta.delta_stab. The loader, the
numpy build-up, the compiled kernels (f, Jacobians, range checks), mirror symmetry, the AUTO-07p C export,
the declarative F-4 definition and the generator all handle them."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from f4bif.auto07p.csource import auto_source
from f4bif.errors import DataError, OutOfTableRange
from f4bif.model import Aircraft, fast, load_tables
from f4bif.model.tables import VARIABLES_2D, read_csv, write_table
from f4bif.units import DEG

from support.model_checks import (assert_compiled_equals_reference, assert_jacobians_match_fd, c_harness_error,
                                  declarative_error, f4_definition, mirror_error, pair, states)

SHIPPED = Path(__file__).resolve().parents[1] / "f4bif" / "data" / "f4j"
PHAT = np.round(np.arange(-0.6, 0.61, 0.2), 10)
BETA = np.arange(-30.0, 30.1, 10.0)
STAB = np.arange(-21.0, 9.1, 6.0)


def shipped_1d(name: str):
    """(header, alpha in deg, values) of a shipped table; of a 2-D one its column at second variable 0."""
    meta, columns, rows = read_csv(SHIPPED / f"{name}.csv")
    j = 1 if len(columns) == 2 else [c.partition("=")[2].strip() for c in columns].index("0")
    return meta, np.array([float(r[1][0]) for r in rows]), np.array([float(r[1][j]) for r in rows])


def write_increment(root: Path, name: str, var: str, grid, shape, scale=None) -> None:
    """Increment table `<name>.<var>.csv`: D(alpha) shape(s), D the shipped 1-D values of `name` (or `scale`
    of alpha in deg)."""
    meta, a, v = shipped_1d(name)
    d = v if scale is None else scale(a)
    write_table(root / f"{name}.{var}.csv", f"{name}.{var}", a, d[:, None] * shape(np.asarray(grid))[None, :],
                units=meta["units"], provenance="test: an increment in a further variable", var=var, grid=grid)


def make_set(root: Path) -> Path:
    for f in SHIPPED.glob("*.csv"):
        shutil.copy(f, root / f.name)
    meta, a, v = shipped_1d("Cl_p")
    write_table(root / "Cl_p.csv", "Cl_p", a, v[:, None] * (1.0 + 0.5 * PHAT ** 2)[None, :], units=meta["units"],
                provenance="test: Cl_p in alpha and phat", var="phat", grid=PHAT)
    # even in beta: the aircraft stays mirror-symmetric; concentrated at alpha 20 ... 35 deg
    write_increment(root, "Cl_p", "beta", BETA, lambda b: -0.8 * np.sin(np.radians(b)) ** 2 - 0.02,
                    scale=lambda a: 0.3 * np.exp(-((a - 27.0) / 8.0) ** 2))
    write_increment(root, "Cn_beta", "delta_stab", STAB, lambda s: 0.6 * np.radians(s))
    return root


@pytest.fixture(scope="module")
def incset(tmp_path_factory):
    return make_set(tmp_path_factory.mktemp("tabsum"))


@pytest.fixture
def copy(incset, tmp_path):
    d = tmp_path / "t"
    shutil.copytree(incset, d)
    return d


# ---- the loader -------------------------------------------------------------------------------------

def test_loader_reads_the_increments(incset):
    t = load_tables(incset)
    assert list(t.increments) == ["Cl_p.beta", "Cn_beta.delta_stab"]
    shipped = load_tables(SHIPPED)
    assert t.tables_2d == tuple(n for n in shipped.tables if n == "Cl_p" or n in shipped.tables_2d)   # base only
    inc = t.increments["Cl_p.beta"]
    assert inc.var == "beta" and inc.name == "Cl_p.beta" and inc.values.shape == (inc.alpha.size, BETA.size)
    np.testing.assert_allclose(inc.grid, BETA * DEG, rtol=1e-15)
    assert [x.name for x in t.increments_of("Cl_p")] == ["Cl_p.beta"] and t.increments_of("Cl_r") == ()
    assert t.files["Cl_p.beta"] == str(incset / "Cl_p.beta.csv")
    assert set(t.sha256()) == set(t.tables) | set(t.increments)
    # the ranges include the increments' grids
    assert shipped.variable_range("delta_stab") == (-np.inf, np.inf)
    assert t.variable_range("delta_stab") == pytest.approx((-21 * DEG, 9 * DEG), rel=1e-15)


def test_shipped_increments_are_the_generators():
    """The shipped set's increment tables are exactly those the generator's entries make (none when no
    entry is keyed "<coefficient>.<variable>")."""
    from f4bif.calibration import reconstruct as R

    t = load_tables(SHIPPED)
    assert tuple(t.increments) == R.increment_tables()
    assert set(t.files) == set(t.tables) | set(t.increments)


def test_build_up_adds_the_increment(incset):
    """The numpy build-up against an independent evaluation: scipy's tensor-product natural splines of the
    base table at (alpha, phat) plus the increment's at (alpha, beta)."""
    from scipy.interpolate import CubicSpline  # deferred: scipy.interpolate only for this test

    def spline2(tb, a, s):
        col = np.array([CubicSpline(tb.alpha, tb.values[:, j], bc_type="natural")(a) for j in range(tb.grid.size)])
        return float(CubicSpline(tb.grid, col, bc_type="natural")(s))

    ac = Aircraft.from_config(order=8, aero_tables=str(incset), backend="numpy")
    t = ac.aero.tables
    a, be, ph, ds = 26.3 * DEG, 11.0 * DEG, 0.27, -13.0 * DEG
    c = ac.aero.coefficients(np.asarray(a), beta=be, delta_stab=ds, phat=ph, rhat=0.1)
    base, inc = spline2(t["Cl_p"], a, ph), spline2(t.increments["Cl_p.beta"], a, be)
    assert float(c["Cl_p"]) == pytest.approx(base + inc, rel=1e-12, abs=1e-15)
    assert abs(inc) > 0.05 * abs(base)                                      # the increment matters
    cb = CubicSpline(t["Cn_beta"].alpha, t["Cn_beta"].values, bc_type="natural")(a)
    assert float(c["Cn_beta"]) == pytest.approx(cb + spline2(t.increments["Cn_beta.delta_stab"], a, ds), rel=1e-12)
    # without the increment's variable the coefficient is not evaluated (rather than its base alone)
    c2 = ac.aero.coefficients(np.asarray(a), phat=ph, delta_stab=ds)
    assert "Cl_p" not in c2 and "Cn_beta" in c2
    xs, xt, cc = ac.aero.piecewise("Cl_p.beta")
    assert ac.aero.variable("Cl_p.beta") == "beta" and ac.aero.variable("Cl_p") == "phat"
    np.testing.assert_allclose(xt, BETA * DEG, rtol=0)


def test_scale_multiplies_base_and_increment(incset):
    t1, t2 = load_tables(incset), load_tables(incset, scale={"Cl_p": 2.0})
    np.testing.assert_array_equal(t2.increments["Cl_p.beta"].values, 2.0 * t1.increments["Cl_p.beta"].values)
    np.testing.assert_array_equal(t2["Cl_p"].values, 2.0 * t1["Cl_p"].values)
    np.testing.assert_array_equal(t2.increments["Cn_beta.delta_stab"].values,
                                  t1.increments["Cn_beta.delta_stab"].values)


def test_fallback_brings_the_increments_of_its_coefficients(incset, tmp_path):
    """A coefficient taken from the fallback directory comes with its increments there; the fallback's
    increments of a coefficient the user gives are not used."""
    own = tmp_path / "own"
    own.mkdir()
    for name in ("Cn_beta", "CL_0"):
        shutil.copy(SHIPPED / f"{name}.csv", own / f"{name}.csv")
    t = load_tables(own, fallback=incset)
    assert "Cl_p" in t.fallbacks and list(t.increments) == ["Cl_p.beta"]
    assert t.files["Cl_p.beta"] == str(incset / "Cl_p.beta.csv")


def _one_error(d, **kw) -> DataError:
    with pytest.raises(DataError) as e:
        load_tables(d, **kw)
    assert "\n" not in str(e.value)
    return e.value


def test_increment_in_the_base_tables_variable(copy):
    write_increment(copy, "Cl_p", "phat", PHAT, lambda s: s ** 2)
    err = _one_error(copy)
    assert err.file == str(copy / "Cl_p.phat.csv")
    assert "Cl_p.csv is already a table in alpha and phat" in str(err) and "another variable" in str(err)
    write_increment(copy, "Cl_beta", "beta", BETA, lambda s: 0 * s)       # Cl_beta is always in beta
    (copy / "Cl_p.phat.csv").unlink()
    assert "Cl_beta.csv is already a table in alpha and beta" in str(_one_error(copy))


def test_increment_without_its_base_table(incset, tmp_path):
    own = tmp_path / "own"
    own.mkdir()
    shutil.copy(incset / "Cl_p.beta.csv", own / "Cl_p.beta.csv")
    err = _one_error(own, fallback=SHIPPED)
    assert err.file == str(own / "Cl_p.beta.csv") and "without its base table Cl_p.csv" in str(err)


def test_increment_header_and_columns(copy):
    f = copy / "Cl_p.beta.csv"
    text = f.read_text()
    f.write_text(text.replace("# coefficient: Cl_p.beta", "# coefficient: Cl_p"))
    err = _one_error(copy)
    assert err.file == str(f) and err.key == "coefficient" and "increment table 'Cl_p.beta'" in str(err)
    f.write_text(text.replace("beta_deg=", "rhat="))                       # columns of another variable
    err = _one_error(copy)
    assert err.file == str(f) and "must be `beta_deg=<value>`" in str(err)
    meta, a, v = shipped_1d("Cl_p")                                          # a 1-D table is no increment
    write_table(f, "Cl_p.beta", a, v, units=meta["units"], provenance="test")
    assert "must be `beta_deg=<value>`" in str(_one_error(copy))
    write_increment(copy, "Cl_p", "beta", np.arange(-20.0, 20.1, 10.0), lambda b: 0 * b)
    assert "beta grid must cover -30 ... 30 deg" in str(_one_error(copy))


def test_other_files_are_ignored(copy):
    (copy / "Cl_p.gamma.csv").write_text("not a table\n")
    (copy / "Cx_q.beta.csv").write_text("not a table\n")
    (copy / "notes.csv").write_text("not a table\n")
    assert list(load_tables(copy).increments) == ["Cl_p.beta", "Cn_beta.delta_stab"]


# ---- the compiled kernels, the Jacobians, symmetry, ranges ----------------------------------------

@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
@pytest.mark.parametrize("order,kind", [(8, "cubic"), (10, "pchip"), (5, "linear"), (7, "akima")])
def test_compiled_equals_reference(incset, order, kind):
    fa, ra = pair(incset, order, kind)
    assert fa.compiled() is not None
    X, U = states(fa, np.random.default_rng(order), 40)
    assert_compiled_equals_reference(fa, ra, X, U)


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_the_increments_change_f(incset, tmp_path):
    """The same data set without the increment files gives another f where they act (the check can fail)."""
    bare = tmp_path / "bare"
    shutil.copytree(incset, bare)
    (bare / "Cl_p.beta.csv").unlink()
    (bare / "Cn_beta.delta_stab.csv").unlink()
    with_inc, _ = pair(incset)
    without, _ = pair(bare)
    X, U = states(with_inc, np.random.default_rng(2), 40, alpha=(20 * DEG, 35 * DEG))
    ip = with_inc.state_names.index("p")
    d = np.abs(with_inc.f(X, U) - without.f(X, U))
    assert d[:, ip].max() > 1e-2


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_exact_jacobian_matches_finite_differences(incset):
    fa, _ = pair(incset, 8)
    X, U = states(fa, np.random.default_rng(3), 6, alpha=(15 * DEG, 40 * DEG))
    assert_jacobians_match_fd(fa, X, U)


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_mirror_symmetric_when_even_and_not_otherwise(incset, copy):
    fa, _ = pair(incset, 10)
    X, U = states(fa, np.random.default_rng(11), 30, alpha=(15 * DEG, 40 * DEG))
    assert mirror_error(fa, X, U) < 1e-13
    # an increment odd in beta added to Cl_p (Cl_p phat: odd) breaks the symmetry
    write_increment(copy, "Cl_p", "beta", BETA, lambda b: 2.0 * np.radians(b),
                    scale=lambda a: 0.3 * np.exp(-((a - 27.0) / 8.0) ** 2))
    odd, _ = pair(copy, 10)
    assert mirror_error(odd, X, U) > 1e-4


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_outside_an_increments_grid(incset):
    """delta_stab below the Cn_beta.delta_stab grid (-21 deg): flagged by the kernels (no base table is in
    delta_stab), the model-range error from both paths."""
    fa, ra = pair(incset, 8)
    x = fa.default_state(alpha=10 * DEG)
    u = fa.controls()
    cm = fa.compiled()
    X, U = x.reshape(1, -1), u.reshape(1, -1).copy()
    out = np.empty_like(X)
    assert fast.f_batch(X, U, out, cm.iv, cm.fv) == 0
    U[0, 0] = -22 * DEG
    assert fast.f_batch(X, U, out, cm.iv, cm.fv) == 3
    for ac in (fa, ra):
        with pytest.raises(OutOfTableRange, match=r"delta_stab = -22 deg is outside the table range \[-21, 9\]"):
            ac.f(x, U[0])


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
@pytest.mark.parametrize("order,kind", [(8, "cubic"), (10, "pchip")])
def test_auto07p_c_export_equals_f(incset, tmp_path, order, kind):
    ac = Aircraft.from_config(order=order, interpolation=kind, aero_tables=str(incset),
                              sas={"yaw_rate_gain": 0.8} if order == 10 else None)
    sysm = ac.as_system(free="delta_stab")
    src = auto_source(ac, 0, 1.0, np.zeros(ac.n), sysm.meta["par0"], header="harness")
    assert "T2I_Cl_p_beta" in src and "T2I_Cn_beta_delta_stab" in src and "T2_Cl_p" in src
    X, P = states(ac, np.random.default_rng(5), 200)
    err = c_harness_error(src, sysm, X, P, tmp_path)
    assert err < 1e-9, f"largest relative difference {err:.2e}"


# ---- the generator: an entry "<coefficient>.<variable>" makes the increment table ---------------------

GEN = {"Cl_p": {"variable": "phat", "grid": [-0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6],
                "D": [(-90, 0.0), (30, 0.0), (45, 0.1), (60, 0.0), (110, 0.0)],
                "g": [(-0.6, 1.0), (-0.2, 0.4), (0, 0.0), (0.2, 0.4), (0.6, 1.0)]},
       "Cl_p.beta": {"grid": [-30.0, -20.0, -10.0, -5.0, 0.0, 5.0, 10.0, 20.0, 30.0],
                     "D": [(-90, 0.0), (15, 0.0), (25, -0.1), (35, 0.0), (110, 0.0)],
                     "g": [(-30, 1.0), (-10, 0.6), (0, 0.0), (10, 0.6), (30, 1.0)]}}


def _header_line(path: Path, start: str) -> str:
    return next(ln[len(start):] for ln in path.read_text().splitlines() if ln.startswith(start))


def _increment_knots(line: str, which: str) -> list[tuple[float, float]]:
    part = next(p for p in line.split(";") if p.strip().startswith(f"{which} knots"))
    return [tuple(float(z) for z in kv.split(":")) for kv in part.split("):", 1)[1].split()]


def test_generator_makes_the_increment_table(tmp_path, monkeypatch):
    from scipy.interpolate import PchipInterpolator  # deferred: scipy.interpolate only for this test

    from f4bif.calibration import model as CM
    from f4bif.calibration import reconstruct as R

    R.write(tmp_path / "plain", increments={"Cl_p": GEN["Cl_p"]})       # Cl_p in phat alone, no increment
    fit = R.load_fit()
    fit = {**fit, "knots": {**fit["knots"], "Cl_p.beta.D": {"25": -0.15}}}
    monkeypatch.setattr(R, "load_fit", lambda path=None: fit)
    R.write(tmp_path, increments=GEN)
    t = load_tables(tmp_path)
    assert list(t.increments) == ["Cl_p.beta"] and t["Cl_p"].var == "phat"
    path = tmp_path / "Cl_p.beta.csv"
    assert _header_line(path, "# coefficient: ") == "Cl_p.beta"
    assert _header_line(path, "# units: ") == "1/rad"
    line = _header_line(path, "# beta increment: ")
    assert line.startswith("Cl_p.beta(alpha,s) = D(alpha) g(s), added to Cl_p")
    D, g = _increment_knots(line, "D"), _increment_knots(line, "g")
    assert D == [(-90.0, 0.0), (15.0, 0.0), (25.0, -0.15), (35.0, 0.0), (110.0, 0.0)]
    assert g == [(float(a), float(v)) for a, v in GEN["Cl_p.beta"]["g"]]
    inc = t.increments["Cl_p.beta"]
    a_deg = np.degrees(inc.alpha)

    def pchip(pts, x):
        return PchipInterpolator(*np.array(pts).T)(x)

    ref = pchip(D, a_deg)[:, None] * pchip(g, np.asarray(GEN["Cl_p.beta"]["grid"]))[None, :]
    np.testing.assert_allclose(inc.values, ref, rtol=5e-8, atol=1e-9)           # the CSV's 8 digits
    assert np.abs(inc.values).max() > 0.1
    # the base table is Cl_p's merged increment in phat alone, as without the entry
    assert (tmp_path / "Cl_p.csv").read_text() == (tmp_path / "plain" / "Cl_p.csv").read_text()
    assert not (tmp_path / "plain" / "Cl_p.beta.csv").exists()
    # the calibration's in-memory aircraft has the same tables as the written files
    ac = CM.aircraft(R.knot_set(increments=GEN), increments=GEN)
    assert list(ac.aero.increments) == ["Cl_p.beta"]
    disk = Aircraft.from_config(order=8, aero_tables=str(tmp_path))
    x = disk.default_state(alpha=25 * DEG)
    x[[0, 2, 4]] = 0.4, -0.3, 8 * DEG
    u = disk.controls({"delta_stab": -10 * DEG})
    np.testing.assert_allclose(ac.f(x, u), disk.f(x, u), rtol=1e-7, atol=1e-9)
    bare = Aircraft.from_config(order=8, aero_tables=str(tmp_path / "plain"))
    assert np.abs(bare.f(x, u) - disk.f(x, u)).max() > 1e-2


def test_check_finds_a_stale_increment_file(tmp_path, monkeypatch, capsys):
    from f4bif.calibration import knots as K
    from f4bif.calibration import reconstruct as R

    monkeypatch.setattr(K, "INCREMENTS_2D", GEN)
    R.write(tmp_path)
    assert R.main(["--check", "--out", str(tmp_path)]) == 0
    assert "all 24 tables and 1 increment table match the generator" in capsys.readouterr().out
    monkeypatch.setattr(K, "INCREMENTS_2D", {"Cl_p": GEN["Cl_p"]})
    assert R.main(["--check", "--out", str(tmp_path)]) == 1
    assert "no longer makes (remove them or write again): Cl_p.beta.csv" in capsys.readouterr().out
    R.write(tmp_path)                                              # writing removes it
    assert not (tmp_path / "Cl_p.beta.csv").exists()
    assert R.main(["--check", "--out", str(tmp_path)]) == 0
    (tmp_path / "Cl_p.beta.csv").write_text("x\n")
    (tmp_path / "notes.csv").write_text("x\n")                     # not an increment table: not stale
    assert R.main(["--check", "--out", str(tmp_path)]) == 1
    assert "notes.csv" not in capsys.readouterr().out


@pytest.mark.parametrize("incs,msg", [
    ({"Cl_p.gamma": GEN["Cl_p.beta"]}, r"INCREMENTS_2D\['Cl_p.gamma'\]: an increment table's key"),
    ({"Cx.beta": GEN["Cl_p.beta"]}, r"INCREMENTS_2D\['Cx.beta'\]: not one of the 24 coefficients"),
    ({"Cl_p.beta": {**GEN["Cl_p.beta"], "variable": "rhat"}}, r"\['variable'\] = 'rhat': the key names 'beta'"),
    ({"Cl_p": GEN["Cl_p"], "Cl_p.phat": GEN["Cl_p"]}, r"Cl_p's table is already in alpha and phat"),
    ({"Cl_beta.beta": GEN["Cl_p.beta"]}, r"Cl_beta's table is already in alpha and beta"),
])
def test_generator_rejects_a_bad_increment_table(incs, msg):
    from f4bif.calibration import reconstruct as R

    with pytest.raises(ValueError, match=msg):
        R.tables(increments=incs)


def test_declarative_definition_adds_the_increments(incset, tmp_path):
    """The F-4 definition reading the increment tables as tables of their own (`<coefficient>_<variable>`,
    layout wide) and adding each as a term with its coefficient's factors gives f4bif's f."""
    d = f4_definition(incset)
    d["tables"]["Cl_p"].update(layout="wide", axes={"alpha": "deg", "phat": "1"})
    terms = d["aerodynamics"]["coefficients"]
    for inc, axis, times in (("Cl_p.beta", "Cl", ["phat"]), ("Cn_beta.delta_stab", "Cn", ["beta"])):
        var = inc.split(".")[1]
        d["tables"][inc.replace(".", "_")] = {"file": str(incset / f"{inc}.csv"), "layout": "wide",
                                              "axes": {"alpha": "deg", var: VARIABLES_2D[var].unit or "1"},
                                              "interpolation": "cubic"}
        terms[axis].append({"table": inc.replace(".", "_"), "times": times})
    err = declarative_error(d, incset, tmp_path,
                            lambda ac: states(ac, np.random.default_rng(21), 30, alpha=(10 * DEG, 45 * DEG)))
    print(f"declarative against f4bif with increment tables: largest relative difference {err:.2e}")
    assert err < 1e-11, f"largest relative difference {err:.2e}"


@pytest.mark.skipif(not fast.AVAILABLE, reason="numba is not installed")
def test_compiled_corrector_and_closed_loop_give_the_python_results(incset, monkeypatch):
    """The compiled corrector and the compiled closed loop of a simulation add the increments as f does:
    the same branch and the same run to the last bit as the Python paths."""
    import f4bif.continuation.equilibria as equilibria  # deferred: continuation only for this test
    from f4bif.continuation.options import ContinuationOptions
    from f4bif.simulate import integrate as I  # deferred: simulation only for this test
    from f4bif.simulate import programs as P

    ac = Aircraft.from_config(order=8, aero_tables=str(incset))
    u0 = ac.controls({"delta_stab": -2.0 * DEG})
    x0 = ac.trim(u0, ac.default_state(alpha=8 * DEG))
    system = ac.as_system(free="delta_stab", controls={"delta_stab": -2.0 * DEG})
    opts = ContinuationOptions(ds=0.01, ds_max=0.1, max_steps=150, p_min=-21 * DEG, p_max=9 * DEG)
    assert equilibria.compiled_step(system, system.meta["par0"], 0) is not None
    compiled = equilibria.continue_equilibrium(system, x0, system.meta["par0"], "delta_stab", opts)
    xs = x0.copy()
    xs[0] = 0.05                                          # a small roll rate: the lateral tables act
    progs = P.ControlPrograms(tuple(ac.control_names), tuple(u0), {"delta_stab": P.Ramp(0.5, 3.0, -2 * DEG,
                                                                                        -12 * DEG)})
    sopts = I.SimulationOptions(rtol=1e-8, atol=1e-10, sample_rate=10.0)
    loops = []
    real_loop = I.compiled_loop
    monkeypatch.setattr(I, "compiled_loop", lambda *args, **kw: loops.append(real_loop(*args, **kw)) or loops[-1])
    a = I.simulate(ac, xs, progs, (0.0, 4.0), options=sopts)
    assert loops and loops[0] is not None                 # the run used the compiled closed loop
    monkeypatch.setattr(equilibria, "compiled_step", lambda *args, **kw: None)
    monkeypatch.setattr(I, "compiled_loop", lambda *args, **kw: None)
    python = equilibria.continue_equilibrium(system, x0, system.meta["par0"], "delta_stab", opts)
    b = I.simulate(ac, xs, progs, (0.0, 4.0), options=sopts)
    assert compiled.n_points == python.n_points and np.array_equal(compiled.states, python.states)
    assert [(sp.type, sp.parameter) for sp in compiled.special_points] == \
        [(sp.type, sp.parameter) for sp in python.special_points]
    assert a.status == b.status and np.array_equal(a.x, b.x) and np.array_equal(a.t, b.t)
    assert a.t[-1] == pytest.approx(4.0) and np.abs(a.x[:, ac.state_names.index("p")]).max() > 0.01


def test_info_lists_the_tables_in_two_variables_and_the_increments(incset):
    lines = Aircraft.from_config(order=8, aero_tables=str(incset), backend="numpy").data_set_lines()
    two = next(ln for ln in lines if "tables in two variables" in ln)
    assert "Cl_beta(alpha, beta)" in two and "Cl_p(alpha, phat)" in two
    inc = next(ln for ln in lines if "increment tables" in ln)
    assert "Cl_p.beta(alpha, beta)" in inc and "Cn_beta.delta_stab(alpha, delta_stab)" in inc
