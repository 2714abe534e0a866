"""One time history over `scipy.integrate.solve_ivp`: programs, schedules, feedback, actuators, range events."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from f4bif import units
from f4bif.continuation.system import complex_step_jacobian
from f4bif.simulate.derived import G0, derived_quantities
from f4bif.simulate.feedback import Actuator, ControlSystem, FeedbackLaw
from f4bif.simulate.programs import ControlPrograms

ADAPTIVE_METHODS = ("DOP853", "RK45", "RK23")
STIFF_METHODS = ("Radau", "BDF", "LSODA")


@dataclass(frozen=True)
class SimulationOptions:
    """Integrator settings. `sample_rate` (Hz) sets the output grid; None keeps the integrator's steps.

    `range_margin` (internal units, e.g. rad) places the terminal range event that far inside each
    table limit; trial stages beyond a limit are evaluated on it (counted in `options['n_clamped']`).
    """

    method: str = "DOP853"
    rtol: float = 1e-8
    atol: float = 1e-10
    max_step: float = math.inf
    first_step: float | None = None
    sample_rate: float | None = 50.0
    range_margin: float = 0.1 * math.pi / 180.0
    bounds: Mapping[str, tuple[float, float]] | None = None   # overrides the model's table range
    max_switches: int = 1000   # feedback engage/disengage events before the run stops (chattering)

    def __post_init__(self):
        if self.method not in ADAPTIVE_METHODS + STIFF_METHODS:
            raise ValueError(f"method {self.method!r} must be one of {list(ADAPTIVE_METHODS + STIFF_METHODS)}")
        for k in ("rtol", "atol", "max_step"):
            if not getattr(self, k) > 0:
                raise ValueError(f"{k} ({getattr(self, k)}) must be > 0")
        if self.sample_rate is not None and not self.sample_rate > 0:
            raise ValueError(f"sample_rate ({self.sample_rate}) must be > 0 Hz")
        if not self.max_switches >= 1:
            raise ValueError(f"max_switches ({self.max_switches}) must be >= 1")
        if not self.range_margin >= 0:
            raise ValueError(f"range_margin ({self.range_margin}) must be >= 0")


@dataclass
class SimEvent:
    t: float
    kind: str          # 'engage' | 'disengage' | 'range' | 'model-range'
    name: str          # state (or feedback law) concerned
    value: float       # internal units
    message: str


@dataclass
class SimulationResult:
    """A time history. Arrays have the sample index first; everything in internal units."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    derived: dict[str, np.ndarray] = field(default_factory=dict)
    actuators: np.ndarray | None = None
    actuator_names: tuple[str, ...] = ()
    engaged: np.ndarray | None = None       # (M, n_laws) feedback engagement flags
    events: list[SimEvent] = field(default_factory=list)
    success: bool = True
    status: int = 0                          # 0 end reached, 1 stopped by a range event, -1 failed
    message: str = ""
    nfev: int = 0
    options: dict[str, Any] = field(default_factory=dict)

    def state(self, name: str) -> np.ndarray:
        return self.x[:, _index(self.state_names, name, "state")]

    def control(self, name: str) -> np.ndarray:
        return self.u[:, _index(self.control_names, name, "control")]

    def series(self, name: str) -> np.ndarray:
        """A state, control or derived quantity by name (internal units)."""
        if name in self.state_names:
            return self.state(name)
        if name in self.control_names:
            return self.control(name)
        if name in self.derived:
            return self.derived[name]
        raise KeyError(f"no series {name!r}; have {list(self.state_names) + list(self.control_names) + list(self.derived)}")


def _index(names, name, what):
    try:
        return list(names).index(name)
    except ValueError:
        raise KeyError(f"unknown {what} {name!r}; have {list(names)}") from None


def _control_names(model, m_default=5):
    names = getattr(model, "control_names", None)
    if names:
        return tuple(names)
    try:
        from f4bif.model import CONTROL_NAMES
        return tuple(CONTROL_NAMES)
    except ImportError:
        return tuple(f"u{i}" for i in range(m_default))


def _span_and_programs(model, t_span, controls):
    """(t0, t1, control names, ControlPrograms): t_span checked (end > start), constant controls wrapped."""
    t0, t1 = (float(a) for a in t_span)
    if not t1 > t0:
        raise ValueError(f"t_span: end ({t1}) must be > start ({t0})")
    cnames = _control_names(model)
    if not isinstance(controls, ControlPrograms):
        controls = ControlPrograms.constant(cnames, controls)
    return t0, t1, cnames, controls


def model_bounds(model, state_names, override=None) -> dict[str, tuple[float, float]]:
    """Valid (table) range of each state: options override, else `model.state_bounds` if it has one."""
    if override is not None:
        for k in override:
            if k not in state_names:
                raise KeyError(f"bounds given for unknown state {k!r}; have {list(state_names)}")
        return {k: (float(lo), float(hi)) for k, (lo, hi) in override.items()}
    sb = getattr(model, "state_bounds", None)
    if callable(sb):
        sb = sb()
    if sb is None:
        return {}
    if isinstance(sb, Mapping):
        return {k: (float(lo), float(hi)) for k, (lo, hi) in sb.items()}
    lo, hi = (np.asarray(a, dtype=float) for a in sb)
    return {k: (lo[i], hi[i]) for i, k in enumerate(state_names) if np.isfinite(lo[i]) or np.isfinite(hi[i])}


def _out_of_range_type():
    try:
        from f4bif.model import OutOfTableRange
        return OutOfTableRange
    except ImportError:
        return ()


def _fmt(name, value):
    return f"{float(units.to_display(name, value)):.4g} {units.display_unit(name)}".rstrip()


def simulate(model, x0, controls, t_span, *, schedules: Sequence[Any] = (),
             feedback: Sequence[FeedbackLaw] = (), actuators: Sequence[Actuator] = (),
             options: SimulationOptions | None = None) -> SimulationResult:
    """Integrate model.f(x, u(t, x)) from x0 over t_span = (t0, t1).

    `model` needs `f(x, u)` and `state_names` (`Aircraft` or any object alike); `controls` is a
    `ControlPrograms` or a constant control vector. Schedules (`apply(x, u) -> u`), feedback laws and
    actuators act in that order. The run stops at the first state that comes within `range_margin` of its
    table limit, with a message naming the state and value; an `OutOfTableRange` raised by the model is
    turned into the same kind of stop.
    """
    opts = options or SimulationOptions()
    names = tuple(getattr(model, "state_names"))
    n = len(names)
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (n,):
        raise ValueError(f"x0 has shape {x0.shape}; the model has {n} states {list(names)}")
    if not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be finite (got {x0.tolist()})")
    t0, t1, cnames, controls = _span_and_programs(model, t_span, controls)
    if controls.names != cnames:
        raise ValueError(f"control programs are for {list(controls.names)}; the model takes {list(cnames)}")
    cs = ControlSystem(controls, names, schedules, feedback, actuators)
    bounds = model_bounds(model, names, opts.bounds)
    for k, (lo, hi) in bounds.items():
        v = x0[names.index(k)]
        if not lo + opts.range_margin <= v <= hi - opts.range_margin:
            raise ValueError(f"x0: {k} = {_fmt(k, v)} is outside the table range "
                             f"[{_fmt(k, lo)}, {_fmt(k, hi)}]")
    oor = _out_of_range_type()
    nfev, n_clamped = [0], [0]
    clamp = None
    if bounds:
        clamp = (np.array([bounds.get(k, (-np.inf, np.inf))[0] for k in names]),
                 np.array([bounds.get(k, (-np.inf, np.inf))[1] for k in names]))

    def rhs(t, y, eng, a=-math.inf, b=math.inf):
        # programs jump only at segment ends: seen from inside [a, b) (left limit at b), a step on
        # the next segment never leaks into this one's last stage
        nfev[0] += 1
        t = min(max(t, a), np.nextafter(b, -math.inf))
        x, xa = y[:n], y[n:]
        if clamp is not None:
            # a trial stage beyond the tables is evaluated on their edge: the terminal range event
            # (range_margin inside) stops every accepted step before the edge
            xr = np.real(x)
            xc = np.clip(xr, clamp[0], clamp[1])
            if np.any(xc != xr):
                n_clamped[0] += 1
                x = xc + (x - xr)
        ucmd = cs.command(t, x, eng)
        u = cs.applied(t, x, xa, eng, ucmd)
        return np.concatenate([np.asarray(model.f(x, u)), cs.actuator_rhs(t, x, xa, eng, ucmd)])

    jac_note = "not used"
    if opts.method in STIFF_METHODS:
        jac_note = "complex step"

    # events: range limits, then engagement changes
    range_events = []
    for k, (lo, hi) in bounds.items():
        i = names.index(k)
        for side, lim in (("lower", lo), ("upper", hi)):
            if not np.isfinite(lim):
                continue
            sgn = 1.0 if side == "lower" else -1.0
            edge = lim + sgn * opts.range_margin

            def ev(t, y, *a, i=i, edge=edge, sgn=sgn):
                return sgn * (y[i] - edge)
            ev.terminal, ev.direction = True, -1
            range_events.append((ev, k, side, lim))

    m_laws = len(cs.feedback)
    eng = cs.initial_engaged(x0)
    xa0 = cs.initial_actuators(t0, x0, eng)
    y = np.concatenate([x0, xa0])
    cuts = [b for b in cs.breakpoints() if t0 < b < t1]
    stops = sorted(set(cuts)) + [t1]
    segments = []          # (t_array_or_sol, eng)
    events: list[SimEvent] = []
    status, message, t = 0, "end time reached", t0
    stop_i = 0
    while t < t1 and stop_i < len(stops):
        t_end = stops[stop_i]
        if t_end <= t:
            stop_i += 1
            continue
        eng_events = []
        for j, law in enumerate(cs.feedback):
            if law.when is None or (law.when.latch and eng[j]):
                continue
            ix = names.index(law.when.variable)

            def ev(tt, yy, *a, c=law.when, ix=ix):
                return float(c.margin(yy[ix]))
            ev.terminal = True
            ev.direction = -1 if eng[j] else 1
            eng_events.append((ev, j))
        evs = [e[0] for e in range_events] + [e[0] for e in eng_events]
        jac = None
        if opts.method in STIFF_METHODS:
            def jac(tt, yy, e, a, b):
                return complex_step_jacobian(lambda z: rhs(tt, z, e, a, b), yy)
            try:
                jac(t, y, eng, t, t_end)
            except (TypeError, ValueError):   # e.g. a schedule that is not complex-safe
                jac, jac_note = None, "finite differences in scipy (the control chain is not complex-safe)"
        kw = dict(method=opts.method, rtol=opts.rtol, atol=opts.atol, max_step=opts.max_step,
                  dense_output=True, events=evs or None, args=(eng.copy(), t, t_end))
        if opts.first_step:
            kw["first_step"] = opts.first_step
        if jac is not None:
            kw["jac"] = jac
        try:
            sol = solve_ivp(rhs, (t, t_end), y, **kw)
        except oor as err:   # a stage evaluated beyond the table (the margin was too small)
            var, val = getattr(err, "variable", "?"), getattr(err, "value", float("nan"))
            status, message = 1, (f"stopped at t = {t:.4g} s: the model left its table range in {var} "
                                  f"({_fmt(var, val)}) within the next step; {err}")
            events.append(SimEvent(t, "model-range", str(var), float(val), message))
            break
        if sol.status == -1:
            segments.append((sol, eng.copy(), t, sol.t[-1]))
            status, message = -1, f"integration failed at t = {sol.t[-1]:.4g} s: {sol.message}"
            t = float(sol.t[-1])
            y = sol.y[:, -1]
            break
        segments.append((sol, eng.copy(), t, float(sol.t[-1])))
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status == 1:
            # which event fired first (terminal: the one at the final time)
            fired = [(k, te[0], ye[0]) for k, (te, ye) in enumerate(zip(sol.t_events, sol.y_events)) if len(te)]
            k, te, ye = min(fired, key=lambda a: a[1])
            t, y = float(te), np.asarray(ye, dtype=float).copy()
            if k < len(range_events):
                _, var, side, lim = range_events[k]
                val = y[names.index(var)]
                status = 1
                message = (f"stopped at t = {t:.4g} s: {var} = {_fmt(var, val)} reached the {side} "
                           f"limit of the aerodynamic table range ({_fmt(var, lim)})")
                events.append(SimEvent(t, "range", var, float(val), message))
                segments[-1] = (sol, segments[-1][1], segments[-1][2], t)
                break
            j = eng_events[k - len(range_events)][1]
            law = cs.feedback[j]
            was = bool(eng[j])
            eng = eng.copy()
            eng[j] = not was
            var = law.when.variable
            kind = "disengage" if was else "engage"
            events.append(SimEvent(t, kind, f"feedback[{j}]", float(y[names.index(var)]),
                                   f"feedback[{j}] ({law.variable} -> {law.control}) {kind}d at t = {t:.4g} s, "
                                   f"{var} = {_fmt(var, y[names.index(var)])}"))
            segments[-1] = (sol, segments[-1][1], segments[-1][2], t)
            n_switch = sum(e.kind in ("engage", "disengage") for e in events)
            if n_switch >= opts.max_switches:
                status = -1
                message = (f"stopped at t = {t:.4g} s after {n_switch} feedback switches "
                           f"(chattering on {var} = {_fmt(var, y[names.index(var)])}: a sliding mode; "
                           f"latch the condition or raise max_switches)")
                break
            # the actuator state is continuous; a feedback law engaging may jump an algebraic command
            continue
        stop_i += 1
    t_stop = t

    # output on the sample grid, plus the final point
    ts, ys, es = [], [], []
    for sol, e, a, b in segments:
        if opts.sample_rate is None:
            tt = sol.t[(sol.t >= a) & (sol.t < b)]
        else:
            dt = 1.0 / opts.sample_rate
            k0 = math.ceil((a - t0) / dt - 1e-9)
            k1 = math.ceil((b - t0) / dt - 1e-9)
            tt = t0 + dt * np.arange(k0, k1)
            tt = tt[(tt >= a) & (tt < b)]
        if tt.size:
            ts.append(tt)
            ys.append(sol.sol(tt).T)
            es.append(np.tile(e, (tt.size, 1)))
    ts.append(np.array([t_stop]))
    ys.append(np.asarray(y)[None, :])
    es.append(np.asarray(eng)[None, :])
    T = np.concatenate(ts)
    Y = np.concatenate(ys)
    E = np.concatenate(es).reshape(T.size, m_laws)
    X, XA = Y[:, :n], Y[:, n:]
    U = np.asarray(cs.applied(T, X, XA, E), dtype=float)        # one batched pass over the samples
    Xd = np.asarray(model.f(X, U), dtype=float)
    fixed = getattr(model, "fixed_states", None) or {}
    g = float(getattr(model, "g", G0))
    derived = derived_quantities(names, X, Xd, fixed, g)
    return SimulationResult(
        t=T, x=X, u=U, state_names=names, control_names=cnames, derived=derived,
        actuators=XA, actuator_names=cs.actuator_names, engaged=E, events=events,
        success=status >= 0, status=status, message=message, nfev=nfev[0],
        options=dict(method=opts.method, rtol=opts.rtol, atol=opts.atol, max_step=opts.max_step,
                     sample_rate=opts.sample_rate, range_margin=opts.range_margin, jacobian=jac_note,
                     n_clamped=n_clamped[0],
                     t_span=(t0, t1)))
