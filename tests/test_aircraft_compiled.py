"""The compiled right-hand side of the declarative aircraft (f4bif/aircraft/compiled.py) against the Python
path (`FlightModel.rhs_python`): values and exact Jacobians at random states of f16-lofi and f16-hifi,
table edges, the reduced continuation system, and the fallback to the Python path for what the compiler
does not know."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from f4bif.aircraft import FlightModel, OutsideTable, load
from f4bif.aircraft import compiled as C
from f4bif.aircraft.definition import Definition, Multiplier, Term
from f4bif.continuation.system import complex_step_jacobian
from f4bif.errors import DataError

DEG = np.pi / 180
N_STATES = 60
ALPHA_MAX = {"f16-lofi": 45.0, "f16-hifi": 88.0}


@pytest.fixture(scope="module", params=[("f16-lofi", "exact"), ("f16-lofi", "rounded"), ("f16-hifi", "exact")],
                ids=lambda v: f"{v[0]}-{v[1]}")
def model(request):
    name, constants = request.param
    m = FlightModel(load(name), constants=constants)
    assert m.compiled is not None, m.compiled_note
    assert m.compiled.ensure(), m.compiled.note
    return m


def _states(m: FlightModel, seed: int = 0):
    """(x13, controls, params) inside the tables: alpha -9 deg ... the table's top, |beta| < 29 deg, every
    control anywhere in its travel, c.g. 0.2 ... 0.45, altitude 0 ... 12 km, power 0 ... 100."""
    rng = np.random.default_rng(seed)
    amax = ALPHA_MAX[m.d.name]
    out = []
    for _ in range(N_STATES):
        x = np.array([rng.uniform(60, 250), rng.uniform(-9, amax) * DEG, rng.uniform(-29, 29) * DEG,
                      *rng.uniform(-1.2, 1.2, 3), *rng.uniform(-1.5, 1.5, 3), *rng.uniform(-2e3, 2e3, 2),
                      rng.uniform(0, 12e3), rng.uniform(0, 100)])
        c = {n: rng.uniform(*ct.travel) for n, ct in m.d.controls.items()}
        p = m.params({m.d.cg_parameter: rng.uniform(0.2, 0.45)})
        out.append((x, c, p))
    return out


def _close(a, b, rtol=1e-13):
    """Entry-wise relative agreement, each entry measured against its row's largest (a Jacobian entry that
    cancels to nearly nothing is compared on the scale of its neighbours)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    scale = np.abs(b) + 1e-3 * np.max(np.abs(b), axis=-1, keepdims=True) + 1e-300
    return float(np.max(np.abs(a - b) / scale)) <= rtol


def _uvec(m, c, p):
    ca = m.compiled
    return np.array([c[k] for k in ca.control_names]), np.array([p[k] for k in ca.param_names])


def test_values_match_the_python_path(model):
    ca = model.compiled
    worst = 0.0
    for x, c, p in _states(model):
        u, pv = _uvec(model, c, p)
        for n in (13, 12):
            ref = np.asarray(model.rhs_python(list(x[:n]), c, p))
            for got in (ca.f(x[:n], u, pv), model.rhs(list(x[:n]), c, p), model.rhs(x[:n], c, p)):
                assert got.shape == (n,)
                worst = max(worst, float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1e-300))))
    assert worst <= 1e-13, worst


def test_complex_input_matches_the_python_path(model):
    """The complex kernel (as a complex-step caller such as the trim sees it) equals the Python path's."""
    for x, c, p in _states(model)[:20]:
        xc = x.astype(complex)
        xc[1] += 1e-30j
        xc[0] += 0.5e-30j
        cc = {k: v + 1e-30j for k, v in c.items()}
        ref = np.asarray(model.rhs_python(list(xc), cc, p))
        got = model.rhs(list(xc), cc, p)
        assert np.iscomplexobj(got)
        assert _close(got.real, ref.real) and _close(got.imag, ref.imag)


def test_jacobians_match_the_python_complex_step(model):
    ca = model.compiled
    for k, (x, c, p) in enumerate(_states(model)):
        u, pv = _uvec(model, c, p)
        for n in (13, 12) if k < 10 else (13,):
            xn = x[:n]
            Jx = complex_step_jacobian(lambda z, c=c, p=p: np.asarray(model.rhs_python(list(z), c, p)), xn)
            Ju = complex_step_jacobian(
                lambda z, xn=xn, p=p: np.asarray(model.rhs_python(list(xn), dict(zip(ca.control_names, z)), p)), u)
            Jp = complex_step_jacobian(
                lambda z, xn=xn, c=c: np.asarray(model.rhs_python(list(xn), c, dict(zip(ca.param_names, z)))), pv)
            assert _close(ca.jac_x(xn, u, pv), Jx)
            assert _close(ca.jac_u(xn, u, pv), Ju)
            assert _close(ca.jac_p(xn, u, pv), Jp)


def test_reduced_system_matches_the_python_path(model):
    m = model
    pitch = m.roles["pitch"]
    order = max(m.orders())
    fast = m.as_system(pitch, h=2000.0, order=order)
    slow = FlightModel(m.d, constants=m.constants, compiled=False).as_system(pitch, h=2000.0, order=order)
    assert fast.jac_x is not None and slow.jac_x is None
    for x, c, p in _states(m)[:25]:
        xr = np.array([x[i] for i in (0, 1, 2, 3, 4, 6, 7, 8)] + ([x[12]] if order == 13 else []))
        par = np.array([c[pitch]])
        assert _close(fast.f(xr, par), slow.f(xr, par))
        assert _close(fast.dfdx(xr, par), slow.dfdx(xr, par))
        assert _close(fast.dfdp(xr, par), slow.dfdp(xr, par))
        assert _close(fast.f(xr.astype(complex), par), slow.f(xr, par))


def test_outside_the_tables_raises_as_the_python_path():
    m = FlightModel(load("f16-hifi"))
    assert m.compiled.ensure()
    c, p = m.controls(), m.params()
    x = [150.0, 95 * DEG, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1000.0]
    with pytest.raises(OutsideTable) as want:
        m.rhs_python(x, c, p)
    for call in (lambda: m.rhs(x, c, p), lambda: m.compiled.f(np.array(x), *_uvec(m, c, p)),
                 lambda: m.compiled.jac_x(np.array(x), *_uvec(m, c, p))):
        with pytest.raises(OutsideTable) as got:
            call()
        assert str(got.value) == str(want.value)
        assert (got.value.variable, got.value.si_value) == (want.value.variable, want.value.si_value)
    sysm = m.as_system(m.roles["pitch"], h=1000.0)
    xr, par = np.array([150.0, 95 * DEG, 0, 0, 0.1, 0, 0, 0]), np.array([0.0])
    for call in (lambda: sysm.f(xr, par), lambda: sysm.dfdx(xr, par), lambda: sysm.dfdp(xr, par)):
        with pytest.raises(OutsideTable) as got:
            call()
        assert str(got.value) == str(want.value)
    # a control outside its table (the stabilator beyond the breakpoints), the altitude outside the atmosphere
    c2 = dict(c, delta_h=40 * DEG)
    with pytest.raises(OutsideTable) as want2:
        m.rhs_python([150.0, 0.1, 0, 0, 0.1, 0, 0, 0, 0, 0, 0, 1000.0], c2, p)
    with pytest.raises(OutsideTable) as got2:
        m.rhs([150.0, 0.1, 0, 0, 0.1, 0, 0, 0, 0, 0, 0, 1000.0], c2, p)
    assert str(got2.value) == str(want2.value)
    with pytest.raises(DataError, match="outside the atmosphere"):
        m.rhs([150.0, 0.1, 0, 0, 0.1, 0, 0, 0, 0, 0, 0, 30000.0], c, p)
    with pytest.raises(DataError, match="airspeed must be positive"):
        m.rhs([-5.0, 0.1, 0, 0, 0.1, 0, 0, 0, 0, 0, 0, 1000.0], c, p)


def test_lofi_extrapolates_where_its_tables_do():
    """f16-lofi's tables extrapolate linearly: beyond alpha = 45 deg both paths give the same numbers."""
    m = FlightModel(load("f16-lofi"))
    assert m.compiled.ensure()
    c, p = m.controls(), m.params()
    x = [150.0, 50 * DEG, 0.1, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1000.0, 50.0]
    assert _close(m.rhs(x, c, p), m.rhs_python(x, c, p))


def test_bad_input_takes_the_python_path():
    m = FlightModel(load("f16-lofi"))
    c, p = m.controls(), m.params()
    with pytest.raises(ValueError, match="12 or 13"):
        m.rhs([150.0, 0.1], c, p)
    with pytest.raises(KeyError):
        m.rhs([150.0] + [0.0] * 11, {"throttle": 0.5}, p)
    with pytest.raises(DataError, match="unknown parameter"):
        m.rhs([150.0] + [0.0] * 11, c, {"nope": 1.0})


def test_same_kernel_for_other_values():
    """The source depends on the structure only: another mass, c.g. or interpolation reuses the kernel."""
    d = load("f16-lofi")
    src = C.generate(FlightModel(d, compiled=False))[0]
    heavy = dataclasses.replace(d, mass=d.mass * 1.1, cg_reference=0.3)
    assert C.generate(FlightModel(heavy, compiled=False))[0] == src
    cubic = load("f16-lofi", interpolation="cubic")
    assert C.generate(FlightModel(cubic, compiled=False))[0] == src
    m = FlightModel(heavy)
    assert m.compiled.ensure()
    x = [150.0, 0.1, 0.05, 0.1, 0.1, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 1000.0, 40.0]
    assert _close(m.rhs(x, m.controls(), m.params()), m.rhs_python(x, m.controls(), m.params()))
    mc = FlightModel(cubic)
    assert mc.compiled.ensure()
    assert _close(mc.rhs(x, mc.controls(), mc.params()), mc.rhs_python(x, mc.controls(), mc.params()))
    assert _close(mc.compiled.jac_x(np.array(x), *_uvec(mc, mc.controls(), mc.params())),
                  complex_step_jacobian(lambda z: np.asarray(mc.rhs_python(list(z), mc.controls(), mc.params())),
                                        np.array(x)))


def test_generated_source_is_deterministic():
    a = C.generate(FlightModel(load("f16-hifi"), compiled=False))
    b = C.generate(FlightModel(load("f16-hifi"), compiled=False))
    assert a[0] == b[0] and np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])


@dataclasses.dataclass
class _Extended(Definition):
    """A definition with a feature this compiler does not know."""

    thrust_vectoring: dict = dataclasses.field(default_factory=dict)


def test_unknown_feature_falls_back_to_python():
    d = load("f16-lofi")
    ext = _Extended(**{f.name: getattr(d, f.name) for f in dataclasses.fields(d)},
                    thrust_vectoring={"control": "delta_tv"})
    m = FlightModel(ext)
    assert m.compiled is None and "thrust_vectoring" in m.compiled_note
    x = [150.0, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1000.0, 40.0]
    assert np.array_equal(m.rhs(x, m.controls(), m.params()), m.rhs_python(x, m.controls(), m.params()))
    sysm = m.as_system("delta_e", h=1000.0)
    assert sysm.jac_x is None
    off = FlightModel(d, compiled=False)
    assert off.compiled is None and off.compiled_note == "off"


class _Changed(FlightModel):
    """A Python path the kernel does not know about (as a new feature of the model would be)."""

    def rhs_python(self, x, controls, params=None, *args, **kwargs):
        xd = super().rhs_python(x, controls, params, *args, **kwargs)
        xd[7] = xd[7] + 1e-3 * xd[0]
        return xd


def test_kernel_that_disagrees_is_not_used(monkeypatch):
    monkeypatch.setenv("F4BIF_COMPILE_AFTER", "0")
    m = _Changed(load("f16-lofi"))
    assert m.compiled is None and "disagrees" in m.compiled_note
    x = [150.0, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1000.0, 40.0]
    assert np.array_equal(m.rhs(x, m.controls(), m.params()), m.rhs_python(x, m.controls(), m.params()))


def test_compiled_after_enough_evaluations(monkeypatch):
    """A kernel no process has compiled before waits for F4BIF_COMPILE_AFTER Python evaluations."""
    monkeypatch.setattr(C, "compiled_before", lambda source: False)
    monkeypatch.setattr(C, "_in_process", lambda source: False)
    monkeypatch.setenv("F4BIF_COMPILE_AFTER", "3")
    m = FlightModel(load("f16-lofi"))
    assert m.compiled.mod is None and m.compiled_note == "compiled on first use"
    x = [150.0, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1000.0, 40.0]
    c, p = m.controls(), m.params()
    ref = m.rhs_python(x, c, p)
    for k in range(4):
        assert _close(m.rhs(x, c, p), ref)
        assert (m.compiled.mod is not None) == (k >= 2)
    assert m.compiled.note == "compiled"


def test_loaded_after_a_few_evaluations(monkeypatch):
    """A kernel an earlier process compiled is loaded after LOAD_AFTER evaluations (one is quicker in Python)."""
    monkeypatch.setattr(C, "compiled_before", lambda source: True)
    monkeypatch.setattr(C, "_in_process", lambda source: False)
    m = FlightModel(load("f16-lofi"))
    assert m.compiled.mod is None and m.compiled.threshold == C.LOAD_AFTER
    sysm = m.as_system("delta_e", h=1000.0)
    x, par = np.array([150.0, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 40.0]), np.array([-0.05])
    ref_f, ref_j = sysm.f(x, par), sysm.dfdx(x, par)        # Python path (complex step)
    for _ in range(C.LOAD_AFTER):
        sysm.f(x, par)
    assert m.compiled.mod is not None
    assert _close(sysm.f(x, par), ref_f) and _close(sysm.dfdx(x, par), ref_j)


@dataclasses.dataclass
class _SwitchedTerm(Term):
    """A term counted only where the parameter `when` is non-zero (as a definition may declare it)."""

    when: str | None = None


def test_switched_term_counts_only_where_its_parameter_is_on():
    """The compiled path evaluates a term with `when` (and its tables) only where that parameter is
    non-zero: on, it equals the Python path with the term; off, the Python path without it."""
    d = load("f16-lofi")
    extra = _SwitchedTerm(table="Cmq", constant=0.7, times=[Multiplier("qhat", "qhat")], at={}, key="x",
                          when="sw")
    coeffs = {k: list(v) for k, v in d.coefficients.items()}
    coeffs["Cm"].append(extra)
    on = dataclasses.replace(d, coefficients=coeffs, parameters=dict(d.parameters, sw=1.0))
    plain = dataclasses.replace(d, parameters=dict(d.parameters, sw=1.0))
    m, ref = FlightModel(on), FlightModel(plain, compiled=False)
    assert m.compiled is not None and m.compiled.ensure(), m.compiled_note
    ca = m.compiled
    for x, c, p in _states(m)[:10]:
        p = dict(p, sw=1.0)
        u, pv = _uvec(m, c, p)
        assert _close(ca.f(x, u, pv), np.asarray(m.rhs_python(list(x), c, p)))
        assert _close(ca.jac_x(x, u, pv),
                      complex_step_jacobian(lambda z, c=c, p=p: np.asarray(m.rhs_python(list(z), c, p)), x))
        p0 = dict(p, sw=0.0)
        u, pv0 = _uvec(m, c, p0)
        assert _close(ca.f(x, u, pv0), np.asarray(ref.rhs_python(list(x), c, p0)))
        assert _close(ca.jac_x(x, u, pv0),
                      complex_step_jacobian(lambda z, c=c, p0=p0: np.asarray(ref.rhs_python(list(z), c, p0)), x))


def test_changed_atmosphere_keeps_the_python_path(monkeypatch):
    monkeypatch.setitem(C._ATMOSPHERE_SOURCES, "stevens-lewis-f16", "0" * 16)
    m = FlightModel(load("f16-lofi"))
    assert m.compiled is None and "atmosphere" in m.compiled_note
