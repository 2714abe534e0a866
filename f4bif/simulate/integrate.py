"""One time history over `scipy.integrate.solve_ivp`: programs, schedules, feedback, actuators, range events."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from scipy.integrate import solve_ivp

from f4bif import units
from f4bif.continuation.system import complex_step_jacobian
from f4bif.facts import CONTROL_NAMES
from f4bif.model.interp import OutOfTableRange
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
    status: int = 0                          # 0 end reached, 1 stopped by a range event, -1 failed, -3 interrupted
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


def control_names(model) -> tuple[str, ...]:
    """The model's control names in vector order (the aircraft's `CONTROL_NAMES` when it has none)."""
    names = getattr(model, "control_names", None)
    return tuple(names) if names else tuple(CONTROL_NAMES)


def span_and_programs(model, t_span, controls):
    """(t0, t1, control names, ControlPrograms): t_span checked (end > start), constant controls wrapped."""
    t0, t1 = (float(a) for a in t_span)
    if not t1 > t0:
        raise ValueError(f"t_span: end ({t1}) must be > start ({t0})")
    cnames = control_names(model)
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


def bound_arrays(bounds: Mapping[str, tuple[float, float]], state_names) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) per state in `state_names` order; -inf / inf where a state has no bound."""
    lo = np.array([bounds.get(k, (-np.inf, np.inf))[0] for k in state_names], dtype=float)
    hi = np.array([bounds.get(k, (-np.inf, np.inf))[1] for k in state_names], dtype=float)
    return lo, hi


def compiled_loop(model, cs: ControlSystem, clamp=None):
    """`compiled.closed_loop` for a model on its compiled backend, else None (the Python chain)."""
    if getattr(model, "backend", None) != "compiled":
        return None
    from f4bif.simulate.compiled import closed_loop  # deferred: numba, only for a model with compiled kernels
    return closed_loop(model, cs, clamp)


def _fmt(name, value):
    return f"{float(units.to_display(name, value)):.4g} {units.display_unit(name)}".rstrip()


def simulate(model, x0, controls, t_span, *, schedules: Sequence[Any] = (),
             feedback: Sequence[FeedbackLaw] = (), actuators: Sequence[Actuator] = (),
             options: SimulationOptions | None = None,
             progress: Callable[[float, float], None] | None = None) -> SimulationResult:
    """Integrate model.f(x, u(t, x)) from x0 over t_span = (t0, t1).

    `model` needs `f(x, u)` and `state_names` (`Aircraft` or any object alike); `controls` is a
    `ControlPrograms` or a constant control vector. Schedules (`apply(x, u) -> u`), feedback laws and
    actuators act in that order. The run stops at the first state that comes within `range_margin` of its
    table limit, with a message naming the state and value; an `OutOfTableRange` raised by the model is
    turned into the same kind of stop. `progress(done, total)`, if given, is told the simulated time
    reached (s after t0, of total = t1 - t0) as the integration advances, and at the end.

    A KeyboardInterrupt (Ctrl-C; SIGTERM raised as one) propagates with the attribute `partial`: the
    result up to the end of the last finished segment (status -3, message "interrupted at t = ..."),
    or None.
    """
    run = _SingleRun(model, x0, controls, t_span, schedules, feedback, actuators, options or SimulationOptions())
    run.progress = progress
    try:
        run.integrate()
    except KeyboardInterrupt as err:
        err.partial = run.interrupted()
        raise
    return run.result()


def _range_events(names, bounds, margin):
    """Terminal events `margin` inside each finite table limit: (event function, state, side, limit)."""
    out = []
    for k, (lo, hi) in bounds.items():
        i = names.index(k)
        for side, lim in (("lower", lo), ("upper", hi)):
            if not np.isfinite(lim):
                continue
            sgn = 1.0 if side == "lower" else -1.0
            edge = lim + sgn * margin

            def ev(t, y, *a, i=i, edge=edge, sgn=sgn):
                return sgn * (y[i] - edge)
            ev.terminal, ev.direction = True, -1
            out.append((ev, k, side, lim))
    return out


def _engagement_events(cs: ControlSystem, names, eng):
    """Terminal events where a feedback law's condition changes: (event function, law index)."""
    out = []
    for j, law in enumerate(cs.feedback):
        if law.when is None or (law.when.latch and eng[j]):
            continue
        ix = names.index(law.when.variable)

        def ev(tt, yy, *a, c=law.when, ix=ix):
            return float(c.margin(yy[ix]))
        ev.terminal = True
        ev.direction = -1 if eng[j] else 1
        out.append((ev, j))
    return out


class _SingleRun:
    """One `simulate` call: the right-hand side, the events, the segment-by-segment loop, the result."""

    def __init__(self, model, x0, controls, t_span, schedules, feedback, actuators, opts: SimulationOptions):
        self.model, self.opts = model, opts
        names = self.names = tuple(model.state_names)
        n = self.n = len(names)
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (n,):
            raise ValueError(f"x0 has shape {x0.shape}; the model has {n} states {list(names)}")
        if not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be finite (got {x0.tolist()})")
        self.t0, self.t1, self.cnames, controls = span_and_programs(model, t_span, controls)
        if controls.names != self.cnames:
            raise ValueError(f"control programs are for {list(controls.names)}; the model takes {list(self.cnames)}")
        self.cs = ControlSystem(controls, names, schedules, feedback, actuators)
        bounds = model_bounds(model, names, opts.bounds)
        for k, (lo, hi) in bounds.items():
            v = x0[names.index(k)]
            if not lo + opts.range_margin <= v <= hi - opts.range_margin:
                raise ValueError(f"x0: {k} = {_fmt(k, v)} is outside the table range "
                                 f"[{_fmt(k, lo)}, {_fmt(k, hi)}]")
        self.clamp = bound_arrays(bounds, names) if bounds else None
        # the same right-hand side as one compiled call where the model and the control chain have one
        self.loop = compiled_loop(model, self.cs, self.clamp)
        self.range_events = _range_events(names, bounds, opts.range_margin)
        self.nfev = self.n_clamped = 0
        self.jac_note = "complex step" if opts.method in STIFF_METHODS else "not used"
        # the loop's state: time, state vector (with actuator states), engagement flags
        self.eng = self.cs.initial_engaged(x0)
        self.y = np.concatenate([x0, self.cs.initial_actuators(self.t0, x0, self.eng)])
        self.t = self.t0
        self.segments = []          # (solution, engagement flags, start, end)
        self.events: list[SimEvent] = []
        self.status, self.message = 0, "end time reached"
        self.progress: Callable[[float, float], None] | None = None
        self.t_told = -math.inf     # the simulated time last told to `progress`

    def rhs(self, t, y, eng, a=-math.inf, b=math.inf):
        # programs jump only at segment ends: seen from inside [a, b) (left limit at b), a step on
        # the next segment never leaks into this one's last stage
        self.nfev += 1
        t = min(max(t, a), np.nextafter(b, -math.inf))
        if self.progress is not None and t >= self.t_told + 0.002 * (self.t1 - self.t0):
            self.t_told = t
            self.progress(t - self.t0, self.t1 - self.t0)
        if self.loop is not None and y.dtype == np.float64:
            out = np.empty(y.shape[0])
            code = self.loop.rhs(t, np.ascontiguousarray(y), eng, out)
            if code != self.loop.GENERAL:
                self.n_clamped += code == self.loop.CLAMPED
                return out
        n, cs = self.n, self.cs
        x, xa = y[:n], y[n:]
        if self.clamp is not None:
            # a trial stage beyond the tables is evaluated on their edge: the terminal range event
            # (range_margin inside) stops every accepted step before the edge
            xr = np.real(x)
            xc = np.clip(xr, self.clamp[0], self.clamp[1])
            if np.any(xc != xr):
                self.n_clamped += 1
                x = xc + (x - xr)
        ucmd = cs.command(t, x, eng)
        u = cs.applied(t, x, xa, eng, ucmd)
        return np.concatenate([np.asarray(self.model.f(x, u)), cs.actuator_rhs(t, x, xa, eng, ucmd)])

    def integrate(self) -> None:
        """Segment by segment between program corners; a feedback switch restarts the segment."""
        t1 = self.t1
        stops = sorted({b for b in self.cs.breakpoints() if self.t0 < b < t1}) + [t1]
        stop_i = 0
        while self.t < t1 and stop_i < len(stops):
            t_end = stops[stop_i]
            if t_end <= self.t:
                stop_i += 1
                continue
            outcome = self._segment(t_end)
            if outcome == "stop":
                break
            if outcome == "done":
                stop_i += 1
            # "switched": the same segment again with the new engagement (the actuator state is
            # continuous; a feedback law engaging may jump an algebraic command)
        if self.progress is not None:
            self.progress(self.t - self.t0, self.t1 - self.t0)

    def _jacobian(self, t_end):
        """The complex-step Jacobian for a stiff method, or None (scipy's finite differences)."""
        if self.opts.method not in STIFF_METHODS:
            return None

        def jac(tt, yy, e, a, b):
            return complex_step_jacobian(lambda z: self.rhs(tt, z, e, a, b), yy)
        try:
            jac(self.t, self.y, self.eng, self.t, t_end)
        except (TypeError, ValueError):   # e.g. a schedule that is not complex-safe
            jac, self.jac_note = None, "finite differences in scipy (the control chain is not complex-safe)"
        return jac

    def _segment(self, t_end) -> str:
        """Integrate from the current time to `t_end` or the first event: 'done', 'switched' or 'stop'."""
        opts, t = self.opts, self.t
        eng_events = _engagement_events(self.cs, self.names, self.eng)
        evs = [e[0] for e in self.range_events] + [e[0] for e in eng_events]
        jac = self._jacobian(t_end)
        kw = dict(method=opts.method, rtol=opts.rtol, atol=opts.atol, max_step=opts.max_step,
                  dense_output=True, events=evs or None, args=(self.eng.copy(), t, t_end))
        if opts.first_step:
            kw["first_step"] = opts.first_step
        if jac is not None:
            kw["jac"] = jac
        try:
            sol = solve_ivp(self.rhs, (t, t_end), self.y, **kw)
        except OutOfTableRange as err:   # a stage evaluated beyond the table (the margin was too small)
            var, val = getattr(err, "variable", "?"), getattr(err, "value", float("nan"))
            self._stop(1, "model-range", str(var), float(val),
                       f"stopped at t = {t:.4g} s: the model left its table range in {var} "
                       f"({_fmt(var, val)}) within the next step; {err}")
            return "stop"
        if sol.status == -1:
            self.segments.append((sol, self.eng.copy(), t, sol.t[-1]))
            self.status, self.message = -1, f"integration failed at t = {sol.t[-1]:.4g} s: {sol.message}"
            self.t = float(sol.t[-1])
            self.y = sol.y[:, -1]
            return "stop"
        self.segments.append((sol, self.eng.copy(), t, float(sol.t[-1])))
        self.t, self.y = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status != 1:
            return "done"
        return self._event(sol, eng_events)

    def _stop(self, status, kind, name, value, message) -> None:
        self.status, self.message = status, message
        self.events.append(SimEvent(self.t, kind, name, value, message))

    def _event(self, sol, eng_events) -> str:
        """The event that ended the segment (the earliest; terminal): a range stop or a feedback switch."""
        fired = [(k, te[0], ye[0]) for k, (te, ye) in enumerate(zip(sol.t_events, sol.y_events)) if len(te)]
        k, te, ye = min(fired, key=lambda a: a[1])
        self.t, self.y = float(te), np.asarray(ye, dtype=float).copy()
        t, y = self.t, self.y
        seg = self.segments[-1]
        self.segments[-1] = (sol, seg[1], seg[2], t)
        if k < len(self.range_events):
            _, var, side, lim = self.range_events[k]
            val = y[self.names.index(var)]
            self._stop(1, "range", var, float(val),
                       f"stopped at t = {t:.4g} s: {var} = {_fmt(var, val)} reached the {side} "
                       f"limit of the aerodynamic table range ({_fmt(var, lim)})")
            return "stop"
        j = eng_events[k - len(self.range_events)][1]
        law = self.cs.feedback[j]
        was = bool(self.eng[j])
        self.eng = self.eng.copy()
        self.eng[j] = not was
        var = law.when.variable
        val = y[self.names.index(var)]
        kind = "disengage" if was else "engage"
        self.events.append(SimEvent(t, kind, f"feedback[{j}]", float(val),
                                    f"feedback[{j}] ({law.variable} -> {law.control}) {kind}d at t = {t:.4g} s, "
                                    f"{var} = {_fmt(var, val)}"))
        n_switch = sum(e.kind in ("engage", "disengage") for e in self.events)
        if n_switch >= self.opts.max_switches:
            self.status = -1
            self.message = (f"stopped at t = {t:.4g} s after {n_switch} feedback switches "
                            f"(chattering on {var} = {_fmt(var, val)}: a sliding mode; "
                            f"latch the condition or raise max_switches)")
            return "stop"
        return "switched"

    def _samples(self):
        """(t, y, engagement) on the sample grid (or the integrator's steps), plus the final point."""
        ts, ys, es = [], [], []
        for sol, e, a, b in self.segments:
            if self.opts.sample_rate is None:
                tt = sol.t[(sol.t >= a) & (sol.t < b)]
            else:
                dt = 1.0 / self.opts.sample_rate
                k0 = math.ceil((a - self.t0) / dt - 1e-9)
                k1 = math.ceil((b - self.t0) / dt - 1e-9)
                tt = self.t0 + dt * np.arange(k0, k1)
                tt = tt[(tt >= a) & (tt < b)]
            if tt.size:
                ts.append(tt)
                ys.append(sol.sol(tt).T)
                es.append(np.tile(e, (tt.size, 1)))
        ts.append(np.array([self.t]))
        ys.append(np.asarray(self.y)[None, :])
        es.append(np.asarray(self.eng)[None, :])
        T = np.concatenate(ts)
        return T, np.concatenate(ys), np.concatenate(es).reshape(T.size, len(self.cs.feedback))

    def interrupted(self) -> SimulationResult | None:
        """The result of the finished segments after an interrupt (None if it cannot be put together)."""
        self.status, self.message = -3, f"interrupted at t = {self.t:.4g} s"
        try:
            return self.result()
        except (ValueError, IndexError, TypeError, ArithmeticError):
            return None

    def result(self) -> SimulationResult:
        """The samples with the applied controls and the derived quantities recomputed on them."""
        model, opts, cs, names = self.model, self.opts, self.cs, self.names
        T, Y, E = self._samples()
        X, XA = Y[:, :self.n], Y[:, self.n:]
        U = np.asarray(cs.applied(T, X, XA, E), dtype=float)        # one batched pass over the samples
        Xd = np.asarray(model.f(X, U), dtype=float)
        fixed = getattr(model, "fixed_states", None) or {}
        g = float(getattr(model, "g", G0))
        derived = derived_quantities(names, X, Xd, fixed, g)
        return SimulationResult(
            t=T, x=X, u=U, state_names=names, control_names=self.cnames, derived=derived,
            actuators=XA, actuator_names=cs.actuator_names, engaged=E, events=self.events,
            success=self.status >= 0, status=self.status, message=self.message, nfev=self.nfev,
            options=dict(method=opts.method, rtol=opts.rtol, atol=opts.atol, max_step=opts.max_step,
                         sample_rate=opts.sample_rate, range_margin=opts.range_margin, jacobian=self.jac_note,
                         n_clamped=self.n_clamped, t_span=(self.t0, self.t1)))
