"""The ahead-of-time compiled kernels (`f4bif.model.aot`) against numba's just-in-time kernels of the same
source: the same numbers to the last bit (branches, f, Jacobians, simulations), the signatures the model and the
simulations pass, the fingerprint that keeps a stale build from loading, and `f4bif continue` and simulation
processes that import no numba."""

import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import f4bif.continuation.equilibria as equilibria
from f4bif.continuation.options import ContinuationOptions
from f4bif.model import Aircraft, aot, compiled_model
from f4bif.units import DEG

fast = pytest.importorskip("f4bif.model.fast")
built = pytest.mark.skipif(aot.load() is None, reason="the ahead-of-time module is not built (make aot)")


@pytest.fixture
def jit(monkeypatch):
    """Makes `CompiledModel`s built inside the test use numba's kernels."""
    monkeypatch.setitem(compiled_model._CACHE, "kernels", fast)


def _branch(order=8, max_steps=300):
    ac = Aircraft.from_config(order=order)
    system = ac.as_system(free="delta_stab", controls={"delta_stab": -2.0 * DEG})
    x0 = ac.trim(ac.controls({"delta_stab": -2.0 * DEG}), ac.default_state(alpha=8 * DEG))
    opts = ContinuationOptions(ds=0.01, ds_max=0.1, max_steps=max_steps, p_min=-21 * DEG, p_max=9 * DEG)
    return ac, equilibria.continue_equilibrium(system, x0, system.meta["par0"], "delta_stab", opts)


@built
@pytest.mark.parametrize("order", [8, 10])
def test_aot_branch_identical_to_jit(monkeypatch, order):
    ac_a, a = _branch(order)
    assert isinstance(ac_a.compiled()._k, compiled_model._Kernels)
    monkeypatch.setitem(compiled_model._CACHE, "kernels", fast)
    ac_j, j = _branch(order)
    assert ac_j.compiled()._k is fast
    assert a.n_points == j.n_points and a.stop_reason == j.stop_reason
    for name in ("states", "parameter", "eigenvalues"):
        assert np.array_equal(getattr(a, name), getattr(j, name), equal_nan=True), name
    assert [(s.type, s.parameter) for s in a.special_points] == [(s.type, s.parameter) for s in j.special_points]


@built
def test_aot_f_jac_newton_identical_to_jit(monkeypatch):
    ac = Aircraft.from_config(order=8)
    cm_a = ac.compiled()
    monkeypatch.setitem(compiled_model._CACHE, "kernels", fast)
    cm_j = compiled_model.CompiledModel(ac)
    rng = np.random.default_rng(3)
    x = ac.default_state(alpha=10 * DEG) + rng.normal(0, 0.02, (16, 8))
    u = np.tile(ac.controls({"delta_stab": -4.0 * DEG}), (16, 1))
    assert np.array_equal(cm_a.f(x, u), cm_j.f(x, u))
    assert np.array_equal(cm_a.f(x + 1e-3j, u), cm_j.f(x + 1e-3j, u))
    assert np.array_equal(cm_a.jac_x(x, u), cm_j.jac_x(x, u))
    fa, ja = cm_a.f_jac(x, u, cm_a.cols_xp([0]))
    fj, jj = cm_j.f_jac(x, u, cm_j.cols_xp([0]))
    assert np.array_equal(fa, fj) and np.array_equal(ja, jj)
    out = x.copy()
    out[3, 3] = 150 * DEG                                  # outside the tables: both say so
    assert cm_a.f(out, u) is None and cm_j.f(out, u) is None
    *_, step_a = cm_a.point_functions(u[0], 0, np.ones(5))
    *_, step_j = cm_j.point_functions(u[0], 0, np.ones(5))
    for k in range(4):
        bounds = (x[k] - 1, x[k] + 1) if k % 2 else (None, None)
        ca, xa = step_a.newton(x[k], 1e-10, 30, *bounds, -4.0 * DEG)
        cj, xj = step_j.newton(x[k], 1e-10, 30, *bounds, -4.0 * DEG)
        assert ca == cj and (ca != 1 or np.array_equal(xa, xj))   # x is only written on success (code 1)
    assert any(step_a.newton(x[k], 1e-10, 30, None, None, -4.0 * DEG)[0] == 1 for k in range(4))


def _simulations(ac):
    """A single run and batches by both pairs under a chain with programs, a schedule, feedback (one law
    latched on a condition) and actuators, with samples; their results."""
    from f4bif.simulate import integrate as I
    from f4bif.simulate import programs as P
    from f4bif.simulate.feedback import Actuator, Condition, FeedbackLaw
    from f4bif.simulate.integrate_batch import BatchOptions, simulate_batch
    from f4bif.tailoring.schedule import Schedule

    u0 = ac.controls({"delta_stab": -2 * DEG, "thrust": 60000.0})
    progs = P.ControlPrograms(tuple(ac.control_names), tuple(u0), {
        "delta_stab": P.Ramp(1.0, 6.0, -2 * DEG, -12 * DEG), "delta_a": P.Pulse(1.0, 1.0, 2 * DEG),
        "thrust": P.Table((0.0, 3.0, 6.0), (60000.0, 64000.0, 58000.0))})
    sched = Schedule("delta_tv", "alpha", np.linspace(15, 60, 10) * DEG, np.linspace(0, 10, 10) ** 0.5 * DEG,
                     kind="cubic", start=18 * DEG, blend=2 * DEG, state_names=tuple(ac.state_names),
                     control_names=tuple(ac.control_names))
    fb = (FeedbackLaw("delta_tv", "q", -16.0, when=Condition("alpha", ">=", 19 * DEG, latch=True)),
          FeedbackLaw("delta_a", "p", 0.1))
    acts = (Actuator("delta_tv", -22 * DEG, 22 * DEG, rate=60 * DEG, tau=0.05),)
    x0 = ac.trim(ac.controls({"delta_stab": -2 * DEG}))
    chain = dict(schedules=[sched], feedback=fb, actuators=acts)
    out = [I.simulate(ac, x0, progs, (0.0, 8.0), options=I.SimulationOptions(sample_rate=10.0), **chain)]
    X0 = np.tile(x0, (6, 1))
    X0[:, 3] += np.linspace(-3, 20, 6) * DEG
    for method in ("dopri5", "dop853"):
        out.append(simulate_batch(ac, X0, progs, (0.0, 8.0), options=BatchOptions(method=method, sample_rate=4.0),
                                  **chain))
    return out


@built
def test_aot_simulations_identical_to_jit(monkeypatch):
    ac = Aircraft.from_config(order=8)
    assert isinstance(compiled_model.kernels(), compiled_model._Kernels)
    a = _simulations(ac)
    monkeypatch.setitem(compiled_model._CACHE, "kernels", fast)
    j = _simulations(Aircraft.from_config(order=8))
    assert compiled_model.kernels() is fast
    assert np.array_equal(a[0].x, j[0].x) and np.array_equal(a[0].u, j[0].u) and a[0].nfev == j[0].nfev
    for ra, rj in zip(a[1:], j[1:]):
        for name in ("x", "x_final", "t_final", "status", "actuators_final", "engaged_final"):
            assert np.array_equal(getattr(ra, name), getattr(rj, name)), name
        assert (ra.n_steps, ra.n_rhs, ra.n_clamped) == (rj.n_steps, rj.n_rhs, rj.n_clamped)
    assert a[2].engaged_final[:, 0].any()                 # the latched law engaged somewhere


def test_signatures_are_those_the_model_passes(jit):
    """Every signature the just-in-time kernels were called with on a branch (with and without state bounds),
    by the damped Newton and by simulations (alone and in batches by both pairs) is one the ahead-of-time module
    exports."""
    import f4bif.continuation.discovery as discovery
    ac, br = _branch(8, max_steps=60)
    system = ac.as_system(free="delta_stab", controls={"delta_stab": -2.0 * DEG})
    par = np.array(system.meta["par0"], float)
    x = br.states[0]
    discovery.damped_newton(system, x, par, 1e-10, 20)
    discovery.damped_newton(system, x, par, 1e-10, 20, x - 1, x + 1)
    ac.compiled().f(x + 0j, ac.controls({}))
    _simulations(ac)
    exported = {}
    for name, (kernel, sig) in aot.signatures().items():
        exported.setdefault(kernel, set()).add(tuple(sig.args))
    for kernel in compiled_model.KERNEL_NAMES:
        called = set(getattr(fast, kernel).signatures)
        assert called, kernel
        for sig in called:
            assert any(len(sig) == len(e) and all(a == b or (getattr(b, "mutable", None) is False and a == b.copy(
                readonly=False)) for a, b in zip(sig, e)) for e in exported[kernel]), (kernel, sig)


def test_fingerprint_follows_the_source(tmp_path, monkeypatch):
    model = tmp_path / "model"
    model.mkdir()
    for name in aot.SOURCES:
        dst = model / name
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(aot.HERE / name, dst)
    monkeypatch.setattr(aot, "HERE", model)
    same = aot.fingerprint()
    monkeypatch.undo()
    assert same == aot.fingerprint()
    with open(model / "fast.py", "a") as fh:
        fh.write("\n# changed\n")
    monkeypatch.setattr(aot, "HERE", model)
    assert aot.fingerprint() != same
    monkeypatch.setattr(aot, "_STATE", {})
    assert aot.load() is None                          # no module under the changed source's name


def test_disabled_by_environment(monkeypatch):
    monkeypatch.setenv("F4BIF_AOT", "0")
    monkeypatch.setattr(aot, "_STATE", {})
    assert aot.disabled() and aot.load() is None


@built
def test_continue_process_imports_no_numba(tmp_path):
    case = tmp_path / "case.yaml"
    case.write_text(textwrap.dedent("""\
        name: short
        model: {order: 8}
        controls: {delta_stab: -2, delta_a: 0, delta_r: 0, thrust: 60000, delta_tv: 0}
        free_parameter: {name: delta_stab, min: -10, max: 0}
        start:
          trim: {alpha_guess_deg: 8, guess: {V: 120}}
        continuation: {ds: 0.01, ds_max: 0.1, max_steps: 100, discover: false}
        output: {h5: short.h5}
        """))
    code = ("import sys\nfrom f4bif.cli import main\n"
            "try:\n    main(['continue', sys.argv[1], '--no-plots'], standalone_mode=False)\n"
            "finally:\n    print('numba loaded:', 'numba' in sys.modules)\n")
    env = {k: v for k, v in os.environ.items() if k != "F4BIF_AOT"}
    res = subprocess.run([sys.executable, "-c", code, str(case)], capture_output=True, text=True, cwd=tmp_path,
                         env=env, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "numba loaded: False" in res.stdout
    assert (tmp_path / "short.h5").exists()


@built
def test_simulation_process_imports_no_numba(tmp_path):
    code = textwrap.dedent("""\
        import sys
        import numpy as np
        from f4bif.model import Aircraft
        from f4bif.simulate.integrate import simulate
        from f4bif.simulate.integrate_batch import BatchOptions, simulate_batch
        ac = Aircraft.from_config(order=8)
        u = ac.controls({"delta_stab": -4 * 0.0174533})
        x0 = ac.trim(u, ac.default_state(alpha=0.2))
        r = simulate(ac, x0, u, (0.0, 2.0))
        b = simulate_batch(ac, np.stack([x0, x0]), u, (0.0, 2.0), options=BatchOptions(method="dop853"))
        print("compiled loop:", r.nfev > 0 and b.n_rhs > 0, "numba loaded:", "numba" in sys.modules)
        """)
    env = {k: v for k, v in os.environ.items() if k != "F4BIF_AOT"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
                         timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "compiled loop: True numba loaded: False" in res.stdout


def test_info_says_where_the_kernels_come_from(monkeypatch):
    from f4bif.runs.check import kernels_line
    monkeypatch.setattr(aot, "_STATE", {})
    line = kernels_line()
    assert ("ahead of time" in line and aot.module_name() in line) if aot.load() is not None else "make aot" in line
    monkeypatch.setenv("F4BIF_AOT", "0")
    monkeypatch.setattr(aot, "_STATE", {})
    assert kernels_line() == "equilibrium and simulation kernels: numba, compiled on first use (F4BIF_AOT=0)"


def test_compiled_model_pickles_without_its_kernels():
    """A model sent to another process (Dask basins) takes no compiled function with it."""
    import pickle
    ac = Aircraft.from_config(order=8)
    cm = ac.compiled()
    *_, step = cm.point_functions(ac.controls({}), 0, np.ones(5))
    cm2 = pickle.loads(pickle.dumps(cm))
    x, u = ac.default_state(alpha=10 * DEG), ac.controls({})
    assert cm2._k is compiled_model.kernels() and np.array_equal(cm2.f(x, u), cm.f(x, u))
    pickle.loads(pickle.dumps(ac))
    import cloudpickle
    cloudpickle.loads(cloudpickle.dumps(step))         # a closure over the kernels



def test_bucket_location_is_the_binary_search():
    """`fast._find` on every located grid of the F-4 (the 1-D alpha grids, then each 2-D table's two grids)
    gives the interval numpy's search gives, at random points, at the breakpoints and just beside them."""
    from f4bif.model.layout import I_N2, I_NG, I_OLOC, LOC_M, LOC_OFF, LOC_SIZE
    cm = compiled_model.CompiledModel(Aircraft.from_config(order=8))
    iv, fv = cm.iv, cm.fv
    n_loc = int(iv[I_NG]) + 2 * int(iv[I_N2])
    assert n_loc >= 3
    rng = np.random.default_rng(5)
    for k in range(n_loc):
        loc = int(iv[I_OLOC]) + k * LOC_SIZE
        off, m = int(iv[loc + LOC_OFF]), int(iv[loc + LOC_M])
        a = fv[off:off + m]
        vs = np.concatenate([rng.uniform(a[0], a[-1], 200), a, np.nextafter(a[1:], -np.inf),
                             np.nextafter(a[:-1], np.inf)])
        want = np.clip(np.searchsorted(a, vs, side="right") - 1, 0, m - 2)
        got = np.array([fast._find(iv, fv, loc, float(v)) for v in vs])
        assert np.array_equal(got, want), k
