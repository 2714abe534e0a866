"""The state–control swap of bifurcation tailoring (paper §5 step 4): a state becomes the free parameter, a control an unknown."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from f4bif.continuation.eigen import track_eigen
from f4bif.continuation.equilibria import continue_equilibrium, newton_fixed_par
from f4bif.continuation.system import ODESystem

from .schedule import Schedule



class SwapStopped(RuntimeError):
    """The swapped continuation did not reach the end of the state range asked for, or a grid point of the
    schedule has no equilibrium of the swapped system (internal units in the message). `reached` and `target`
    (internal units) and `reason` (the continuation's stop reason) are set where the continuation stopped."""

    def __init__(self, message: str, reached: float | None = None, target: float | None = None,
                 reason: str | None = None):
        super().__init__(message)
        self.reached, self.target, self.reason = reached, target, reason


def _index(names, key, what: str) -> int:
    """Position of `key` (name or integer index) in `names`, with an error naming the offending value."""
    names = list(names)
    if isinstance(key, (int, np.integer)):
        if not 0 <= int(key) < len(names):
            raise ValueError(f"{what} index {key} is out of range 0..{len(names) - 1}")
        return int(key)
    try:
        return names.index(key)
    except ValueError:
        raise ValueError(f"unknown {what} {key!r}; have {names}") from None


@dataclass
class Swap:
    """A swapped system y' = h(y, q) and the maps between (x, par) and (y, q).

    y is the original state x with x_i replaced by the control par_k; q is the new parameter vector
    (x_i, then the original parameters without par_k, in their order). Original parameters named in
    `prescribed` are functions of the original state x (complex-safe callables) and ignore their entry of q.
    """

    original: ODESystem
    state_index: int
    control_index: int
    prescribed: dict[int, Callable[[np.ndarray], object]]
    system: ODESystem

    @property
    def state_name(self) -> str:
        return self.original.state_names[self.state_index]

    @property
    def control_name(self) -> str:
        return self.original.par_names[self.control_index]

    def _other(self) -> list[int]:
        return [j for j in range(self.original.npar) if j != self.control_index]

    def to_original(self, y, q) -> tuple[np.ndarray, np.ndarray]:
        """(y, q) of the swapped system -> (x, par) of the original one (complex-safe)."""
        y = np.asarray(y)
        q = np.asarray(q)
        i, k = self.state_index, self.control_index
        dtype = np.result_type(y, q, float)
        x = np.array(y, dtype=dtype, copy=True)
        x[i] = q[0]
        par = np.empty(self.original.npar, dtype=dtype)
        par[k] = y[i]
        par[self._other()] = q[1:]
        for j, fun in self.prescribed.items():
            par[j] = fun(x)
        return x, par

    def from_original(self, x, par) -> tuple[np.ndarray, np.ndarray]:
        """(x, par) of the original system -> (y, q) of the swapped one."""
        x = np.asarray(x)
        par = np.asarray(par)
        i, k = self.state_index, self.control_index
        dtype = np.result_type(x, par, float)
        y = np.array(x, dtype=dtype, copy=True)
        y[i] = par[k]
        q = np.concatenate([[x[i]], par[self._other()]]).astype(dtype)
        return y, q


def swap(system: ODESystem, state, control,
         prescribed: Mapping[object, Callable[[np.ndarray], object]] | None = None) -> Swap:
    """Swap state `state` (becomes the free parameter) with control `control` (becomes an unknown).

    The original free parameter is either held fixed (it stays in q, and continuation in q[0] keeps it at
    its value) or prescribed as a function of the original states via `prescribed` {name: fun(x)}.
    The swapped f is complex-safe when the original one is, so its Jacobians are exact by complex step;
    where the original system supplies analytic Jacobians they are composed by the chain rule instead.
    """
    i = _index(system.state_names, state, "state")
    k = _index(system.par_names, control, "control")
    pres: dict[int, Callable] = {}
    for key, fun in (prescribed or {}).items():
        j = _index(system.par_names, key, "prescribed parameter")
        if j == k:
            raise ValueError(f"prescribed parameter {key!r} is the control being swapped")
        if not callable(fun):
            raise ValueError(f"prescribed parameter {key!r}: expected a callable of the state, got {fun!r}")
        pres[j] = fun
    state_names = list(system.state_names)
    state_names[i] = system.par_names[k]
    other = [j for j in range(system.npar) if j != k]
    par_names = [system.state_names[i]] + [system.par_names[j] for j in other]
    holder: dict[str, Swap] = {}

    def f(y, q):
        x, par = holder["s"].to_original(y, q)
        return system.f(x, par)

    analytic = system.jac_x is not None and system.jac_p is not None and not pres

    def jac_x(y, q):
        # d h / d y: column i is d f / d par_k, the others are those of f_x
        x, par = holder["s"].to_original(y, q)
        J = np.array(system.dfdx(x, par), dtype=float)
        J[:, i] = system.dfdp(x, par)[:, k]
        return J

    def jac_p(y, q):
        x, par = holder["s"].to_original(y, q)
        fx = system.dfdx(x, par)
        fp = system.dfdp(x, par)
        return np.column_stack([fx[:, i]] + [fp[:, j] for j in other])

    new = ODESystem(f, system.n, system.npar, jac_x=jac_x if analytic else None,
                    jac_p=jac_p if analytic else None, state_names=tuple(state_names),
                    par_names=tuple(par_names), state_bounds=None, display=system.display,
                    meta={**system.meta, "swap": {"state": system.state_names[i],
                                                  "control": system.par_names[k]}})
    s = Swap(system, i, k, pres, new)
    holder["s"] = s
    return s


def compute_schedule(system: ODESystem, x0, par0, state, control, lo: float, hi: float, options, *,
                     prescribed=None, kind: str = "cubic", blend: float = 0.0, branch_id: str = "schedule",
                     grid: float | None = None, margin: float = 0.0):
    """Continue the swapped system in `state` over [lo, hi] from the equilibrium (x0, par0) of `system`.

    Returns (Schedule, Branch). The Branch (kind 'schedule') has `parameter` = the state, `states` = the
    swapped unknowns (the control in place of the state) and, as `eigenvalues`/`stable`, those of the
    *original* system with the control frozen at its scheduled value (the physically meaningful ones);
    `extra['swap_max_re']` keeps the largest real part of the swapped system's eigenvalues. The schedule
    starts at x0[state] (the original system applies below it). Raises ValueError when the curve turns
    back in the state (the control is then not a function of the state) and SwapStopped when the
    continuation does not reach `hi` (its stop reason is quoted).

    With `grid` (state spacing, internal units) the breakpoints are a uniform grid from
    lo - margin to hi, each value an exact equilibrium of the swapped system (Newton at that state
    value from the continuation curve); the spline's end conditions then act outside the used range
    at the start (margin below it) and over one small interval at the end.
    """
    s = swap(system, state, control, prescribed)
    x0 = np.asarray(x0, dtype=float)
    par0 = np.asarray(par0, dtype=float)
    y0, q0 = s.from_original(x0, par0)
    xi0 = float(x0[s.state_index])
    if not lo <= xi0 < hi:
        raise ValueError(f"the start value {state} = {xi0:g} must lie in [lo, hi) = [{lo:g}, {hi:g})")
    dirs = (+1,) if xi0 - lo <= 1e-9 * (1 + abs(lo)) else (+1, -1)
    if margin < 0:
        raise ValueError(f"margin ({margin!r}) must be >= 0")
    lo_c = lo - margin
    if margin > 0:
        dirs = (+1, -1)
    opts = options.replace(p_min=lo_c - 1e-12 * (1 + abs(lo_c)), p_max=hi)
    br = continue_equilibrium(s.system, y0, q0, s.system.par_names[0], opts, directions=dirs,
                              branch_id=branch_id)
    xi = br.parameter
    if xi.size < 2 or xi.max() < hi - 1e-9 * (1 + abs(hi)):
        raise SwapStopped(f"the swapped continuation in {state} stopped at {xi.max():g} before {hi:g}: "
                          f"{br.stop_reason}", reached=float(xi.max()), target=float(hi), reason=br.stop_reason)
    d = np.diff(xi)
    keep = np.concatenate([[True], np.abs(d) > 1e-12 * (1 + np.abs(xi[1:]))])
    xi, Y = xi[keep], br.states[keep]
    d = np.diff(xi)
    if not (np.all(d > 0) or np.all(d < 0)):
        j = int(np.argmax(np.sign(d) != np.sign(d[0])))
        raise ValueError(f"the swapped curve turns back in {state} at {xi[j + 1]:g} (internal units): "
                         f"{control} is not a single-valued function of {state} there")
    order = np.argsort(xi)
    xi, Y = xi[order], Y[order]
    uk = Y[:, s.state_index]
    if grid is not None:
        xi, uk = _exact_grid(s, q0, xi, Y, max(lo_c, float(xi[0])), hi, grid, options)
    sched = Schedule(s.control_name, s.state_name, xi, uk, kind=kind, start=xi0, blend=blend,
                     state_names=tuple(system.state_names), control_names=tuple(system.par_names))
    # eigenvalues of the original system along the schedule (control frozen), and of the swapped one
    W, swap_re = [], []
    for y, p in zip(br.states, br.parameter):
        x, par = s.to_original(y, np.concatenate([[p], q0[1:]]))
        W.append(system.dfdx(x, par))
        swap_re.append(np.linalg.eigvals(s.system.dfdx(y, np.concatenate([[p], q0[1:]]))).real.max())
    W, _ = track_eigen(np.array(W))
    br.eigenvalues = W
    br.n_unstable = np.sum(W.real > 0, axis=1)
    br.stable = br.n_unstable == 0
    br.extra["swap_max_re"] = np.array(swap_re)
    br.kind = "schedule"
    return sched, br


def _exact_grid(s: Swap, q0, xi, Y, a: float, b: float, h: float, options):
    """Control values at a uniform state grid on [a, b]: Newton on the swapped system at each grid value,
    started from the linear interpolant of the continuation points."""
    if not h > 0:
        raise ValueError(f"grid spacing ({h!r}) must be > 0")
    n = max(int(np.ceil((b - a) / h)), 2) + 1
    g = np.linspace(a, b, n)
    out = np.empty(n)
    for j, v in enumerate(g):
        y0 = np.array([np.interp(v, xi, Y[:, c]) for c in range(Y.shape[1])])
        q = np.concatenate([[v], q0[1:]])
        ok, y = newton_fixed_par(s.system, y0, q, options.newton_tol, 4 * options.newton_max_iter)
        if not ok:
            raise SwapStopped(f"no equilibrium of the swapped system at {s.state_name} = {v:g} (grid point)")
        out[j] = y[s.state_index]
    return g, out
