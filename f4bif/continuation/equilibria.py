"""Branches of equilibria f(x, p) = 0 in one free parameter: both directions, stability, eigen data, LP/HB/BP."""

from __future__ import annotations

import time

import numpy as np

from .arclength import StepProgress
from .curve import CurveResult, Scaled, correct, null_tangent, trace_curve
from .detect import find_special_points
from .eigen import eigen_sensitivities, figure4_indicators, track_eigen
from .options import ContinuationOptions, as_options, par_scale_of, user_point_values
from .system import ODESystem
from f4bif.errors import StartPointError  # noqa: F401  (re-exported)
from f4bif.results import Branch, PointStatus, PointType, SpecialPoint


def equilibrium_functions(system: ODESystem, par0, ifree: int):
    """G(y) = f(x, par) and its exact Jacobian [f_x f_p_free], with y = (x, par[ifree])."""
    base = np.array(par0, dtype=float)
    n = system.n

    def par_of(y):
        p = base.copy()
        p[ifree] = y[n]
        return p

    def G_general(y):
        return np.asarray(system.rhs(y[:n], par_of(y)), dtype=float)

    def jac_general(y):
        return system.dfdxp(y[:n], par_of(y), [ifree])

    # a system may offer the same two functions as single compiled calls (the aircraft does); they
    # return None where the general path must take over (e.g. to raise on input outside the tables)
    fast = _point_hook(system, base, ifree)
    if fast is None:
        return G_general, jac_general, par_of
    fast_G, fast_jac = fast[:2]

    def G(y):
        r = fast_G(y)
        return G_general(y) if r is None else r

    def jac(y):
        J = fast_jac(y)
        return jac_general(y) if J is None else J

    return G, jac, par_of


def _point_hook(system: ODESystem, base: np.ndarray, ifree: int):
    """What the system's `point_functions(par0, ifree)` offers: None, (G, jac) or (G, jac, step)."""
    hook = getattr(system, "point_functions", None)
    return hook(base, ifree) if hook is not None else None


def compiled_step(system: ODESystem, par0, ifree: int, c: float = 1.0):
    """The system's compiled corrector step (`curve.CompiledStep`) for y = (x, par[ifree] / c), or None
    where it offers none (G and jac of `equilibrium_functions` then do every step)."""
    fast = _point_hook(system, np.array(par0, dtype=float), ifree)
    if fast is None or len(fast) < 3 or fast[2] is None:
        return None
    step = fast[2]

    def scaled(y, t, J, ds, tol, max_iter, chord, cos_max):
        return step(y, t, np.ascontiguousarray(J, dtype=float), ds, tol, max_iter, chord, cos_max, c)
    run = getattr(step, "run", None)
    if run is not None:
        def scaled_run(y, t, J, *args):
            return run(y, t, np.ascontiguousarray(J, dtype=float), *args, c)
        scaled.run = scaled_run
    if getattr(step, "newton", None) is not None:
        scaled.newton = step.newton
    return scaled


def newton_fixed_par(system: ODESystem, x0, par, tol: float, max_iter: int) -> tuple[bool, np.ndarray]:
    """Newton on f(x, par) = 0 at fixed par; converged when residual and step max-norms are <= tol."""
    x = np.array(x0, dtype=float)
    for _ in range(max_iter):
        r = np.asarray(system.rhs(x, par), dtype=float)
        try:
            dx = np.linalg.solve(system.dfdxp(x, par, ()), r)
        except np.linalg.LinAlgError:
            return False, x
        if not np.all(np.isfinite(dx)):
            return False, x
        x = x - dx
        if np.max(np.abs(dx)) <= tol * (1 + np.max(np.abs(x))) and np.max(np.abs(system.rhs(x, par))) <= tol:
            return True, x
    return False, x


def _check_inputs(system, x0, par0, free, directions):
    x0 = np.asarray(x0, dtype=float)
    par0 = np.asarray(par0, dtype=float)
    if x0.shape != (system.n,):
        raise ValueError(f"`x0` has shape {x0.shape}; the system has n = {system.n} states")
    if par0.shape != (system.npar,):
        raise ValueError(f"`par0` has shape {par0.shape}; the system has npar = {system.npar} parameters")
    try:
        ifree = system.par_index(free)
    except KeyError as exc:
        raise ValueError(f"`free`: {exc.args[0]}") from None
    if not 0 <= ifree < system.npar:
        raise ValueError(f"`free` ({free!r}) is out of range for npar = {system.npar}")
    dirs = tuple(directions)
    if not dirs or any(d not in (1, -1) for d in dirs) or len(set(dirs)) != len(dirs):
        raise ValueError(f"`directions` ({directions!r}) must be (+1,), (-1,) or (+1, -1)")
    return x0, par0, ifree, dirs


def continue_equilibrium(system: ODESystem, x0, par0, free, options: ContinuationOptions | None = None,
                         directions=(+1, -1), branch_id: str = "0", tangent=None,
                         progress: StepProgress | None = None) -> Branch:
    """Continue the equilibrium branch through (x0, par0) in parameter `free` (name or index).

    The start point is corrected first (Newton at fixed parameter, else on the bordered system), each
    direction (+1: free parameter increasing at the start) is traced with `trace_curve`, and the pieces
    are merged into one Branch ordered by arclength. Eigenvalues of f_x at every point (ordered by
    continuity), stability, LP/HB/BP (located to options.locate_tol) and, if asked, eigenvectors and
    sensitivities are filled in. `tangent` (n+1,) optionally fixes the first direction (branch switching).
    A KeyboardInterrupt propagates with the attribute `partial`: the branch of the points traced so far
    (stop reason "... interrupted"), or None. Raises StartPointError when no equilibrium is found near the start guess. `progress(done, total)` is
    called after every step (total: max_steps in each direction). Stop reasons give values in the system's
    display units (`ODESystem.display`) when it has them.
    """
    o = as_options(options)
    x0, par0, ifree, dirs = _check_inputs(system, x0, par0, free, directions)
    if o.check_jacobian:
        system.check_jacobians(x0, par0, [ifree])
    t_start = time.perf_counter()
    G, jac, par_of = equilibrium_functions(system, par0, ifree)
    ok, xs = newton_fixed_par(system, x0, par0, o.newton_tol, 4 * o.newton_max_iter)
    y0 = np.append(xs if ok else x0, par0[ifree])
    if not ok:
        J0 = jac(y0)
        guess = null_tangent(J0) if tangent is None else np.asarray(tangent, float)
        ok, yc, _, res = correct(G, jac, y0, guess / np.linalg.norm(guess), o.newton_tol, 4 * o.newton_max_iter)
        if not ok:
            raise StartPointError(f"no equilibrium near the start guess x0 = {np.asarray(x0).tolist()}, "
                                  f"{system.par_names[ifree]} = {par0[ifree]:g} (residual {res:.3g})")
        y0 = yc
    br = continue_from_point(system, y0, par0, ifree, o, dirs, branch_id, tangent, progress)
    br.options["time_s"] = time.perf_counter() - t_start
    return br


def continue_from_point(system: ODESystem, y0, par0, ifree: int, o: ContinuationOptions, dirs=(1, -1),
                        branch_id: str = "0", tangent=None, progress: StepProgress | None = None) -> Branch:
    """Trace and assemble the branch through the already corrected point y0 = (x, p_free).

    With a step scale c (`options.par_scale`) the curve is traced in (x, p_free / c) and carried back."""
    G, jac, par_of = equilibrium_functions(system, par0, ifree)
    n = system.n
    name = system.par_names[ifree]
    c = par_scale_of(o, name, True)
    Gt, jact, yt, ot, tt = G, jac, np.array(y0, dtype=float), o, tangent
    sc = Scaled(G, jac, {n: c})
    if c != 1.0:
        Gt, jact, yt = sc.G, sc.jac, sc.down(y0)
        ot = o.replace(p_min=o.p_min / c, p_max=o.p_max / c)
        tt = None if tangent is None else sc.down(tangent)
    box = names = None
    all_names = list(system.state_names) + [name]
    if o.check_state_bounds and system.state_bounds is not None:
        lo, hi = (np.asarray(b, dtype=float) for b in system.state_bounds)
        box = (np.append(lo, -np.inf), np.append(hi, np.inf))
        names = all_names
    describe = None
    if system.display is not None or c != 1.0:
        def describe(i: int, value: float) -> str:
            v = value * c if i == n else value
            return system.shown(all_names[i], v) if system.display is not None else f"{v:g}"
    users = _user_events(system, o, ifree, par_of, n, c)
    step = compiled_step(system, par0, ifree, c)
    runs: dict[int, CurveResult] = {}
    counted = _Counted(progress, o.max_steps * len(dirs))
    for d in dirs:
        if runs and any(r.stop_reason == "closed loop" for r in runs.values()):
            break
        try:
            runs[d] = trace_curve(Gt, jact, yt, ot, direction=d, tangent=tt, par_index=n, correct_start=False,
                                  box=box, box_names=names, describe=describe,
                                  progress=counted.next_run() if progress is not None else None,
                                  user_events=users, stop_at_user=o.stop_at_user_points, say_short_of=True,
                                  step=step)
        except KeyboardInterrupt as err:
            part = getattr(err, "partial", None)
            if isinstance(part, CurveResult) and part.n_points:
                sc.carry_back(part)
                runs[d] = part
            err.partial = _partial_branch(system, G, jac, runs, par0, ifree, o, branch_id)
            raise
        sc.carry_back(runs[d])
    return assemble_branch(system, G, jac, runs, par0, ifree, o, branch_id)


def _partial_branch(system, G, jac, runs, par0, ifree, o, branch_id) -> Branch | None:
    """The branch of the directions traced before an interrupt (the last one's stop reason
    "interrupted"), or None where there is none to build."""
    if not any(r.n_points for r in runs.values()):
        return None
    try:
        return assemble_branch(system, G, jac, runs, par0, ifree, o, branch_id)
    except (ValueError, IndexError, TypeError, ArithmeticError, np.linalg.LinAlgError):
        return None


def _user_events(system: ODESystem, o: ContinuationOptions, ifree: int, par_of, n: int, c: float) -> list:
    """(label, g(y)) for the user points of the free parameter and the user functions (traced coordinates)."""
    name = system.par_names[ifree]
    others = sorted({u[0] for u in o.user_points if isinstance(u, tuple) and u[0] != name})
    if others:
        raise ValueError(f"`user_points`: {others} are not the free parameter {name!r} of this run")
    out = [(system.shown(name, v), lambda y, v=v: y[n] * c - v) for v in user_point_values(o, name, True)]

    def at(y):
        z = np.array(y, dtype=float)
        z[n] *= c
        return z[:n], par_of(z)
    out += [(label, lambda y, g=g: float(g(*at(y)))) for label, g in o.user_functions.items()]
    return out


def user_special_points(system: ODESystem, runs: dict, ys: np.ndarray, eigvals, ifree: int) -> list:
    """UZ special points of the runs' located user points, indexed on the merged branch."""
    n = system.n
    out = []
    n_back = runs[-1].n_points if -1 in runs else 0
    for d, r in runs.items():
        for k, label in r.user_points:
            i = n_back - 1 - k if d == -1 else (k + n_back - 1 if n_back else k)
            out.append(SpecialPoint(type=PointType.UZ, index=int(i), parameter={system.par_names[ifree]: float(ys[i, n])},
                                    state=ys[i, :n].copy(), status=PointStatus.LOCATED, tolerance=None,
                                    data={"label": label, "eigenvalues": eigvals[i]}))
    return out


class _Counted:
    """One progress count over several runs: each run's steps counted after those of the runs before."""

    def __init__(self, progress: StepProgress | None, total: float):
        self.progress, self.total, self.before, self.last = progress, total, 0.0, 0.0

    def next_run(self) -> StepProgress:
        self.before += self.last
        self.last = 0.0
        return self._tell

    def _tell(self, done: float, total: float) -> None:
        self.last = done
        self.progress(self.before + done, self.total)


def assemble_branch(system: ODESystem, G, jac, runs: dict[int, CurveResult], par0, ifree: int,
                    o: ContinuationOptions, branch_id: str) -> Branch:
    """Merge traced directions (the -1 run reversed, tangents flipped) and fill in eigen data and points."""
    n = system.n
    pieces_y, pieces_t, pieces_J = [], [], []
    if -1 in runs and runs[-1].n_points:
        r = runs[-1]
        pieces_y.append(r.y[::-1]); pieces_t.append(-r.tangent[::-1]); pieces_J.append(r.jac[::-1])
    if 1 in runs and runs[1].n_points:
        r = runs[1]
        cut = 1 if pieces_y else 0
        pieces_y.append(r.y[cut:]); pieces_t.append(r.tangent[cut:]); pieces_J.append(r.jac[cut:])
    ys = np.concatenate(pieces_y)
    ts = np.concatenate(pieces_t)
    Js = np.concatenate(pieces_J)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ys, axis=0), axis=1))])
    eigvals, eigvecs = track_eigen(Js[:, :, :n])
    n_unst = np.sum(eigvals.real > 0, axis=1).astype(int)
    sps = find_special_points(system, G, jac, ys, ts, Js, s, eigvals, par0, ifree, o)
    sps = _drop_lp_at_bp(sps)
    uz = user_special_points(system, runs, ys, eigvals, ifree)
    if uz:
        sps = sorted(sps + uz, key=lambda sp: sp.index)
    reasons = []
    if -1 in runs:
        reasons.append(f"-1: {runs[-1].stop_reason}")
    if 1 in runs:
        reasons.append(f"+1: {runs[1].stop_reason}")
    br = Branch(id=str(branch_id), parameter_name=system.par_names[ifree], state_names=tuple(system.state_names),
                parameter=ys[:, n].copy(), states=ys[:, :n].copy(), arclength=s, eigenvalues=eigvals,
                stable=n_unst == 0, n_unstable=n_unst, special_points=sps, stop_reason="; ".join(reasons),
                options=o.to_dict())
    br.options["parameters"] = np.asarray(par0, float).tolist()
    br.options["par_names"] = list(system.par_names)
    br.options["free_index"] = int(ifree)
    br.extra.update(figure4_indicators(eigvals))
    br.extra["tangent"] = ts
    if o.eigenvectors:
        br.eigenvectors = eigvecs
    if o.sensitivities:
        tot = np.empty((ys.shape[0], n, system.npar), complex)
        part = np.empty_like(tot)
        for k in range(ys.shape[0]):
            p = np.array(par0, float)
            p[ifree] = ys[k, n]
            tot[k], part[k] = eigen_sensitivities(system, ys[k, :n], p, eigvecs[k], Js[k, :, :n])
        br.sensitivities = tot
        br.sensitivity_names = tuple(system.par_names)
        br.extra["sensitivities_partial"] = part
    return br


def _drop_lp_at_bp(sps):
    """On a bifurcating branch the parameter also turns at the BP (same step): report it as BP only."""
    bps = [sp for sp in sps if sp.type == PointType.BP]
    keep = []
    for sp in sps:
        if sp.type == PointType.LP and any(b.index == sp.index or np.linalg.norm(np.append(
                sp.state - b.state, list(sp.parameter.values())[0] - list(b.parameter.values())[0])) < 1e-6
                for b in bps):
            continue
        keep.append(sp)
    return keep
