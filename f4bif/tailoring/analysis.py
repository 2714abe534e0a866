"""Reading a scheduled-system branch: the transition segment, its eigenvalues (scheduled and original), the new stable range."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from f4bif.continuation.equilibria import continue_equilibrium, newton_fixed_par
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.results import Branch, PointType

from .schedule import Schedule
from .scheduled import scheduled_system


@dataclass
class TransitionSummary:
    """Internal units throughout. The transition is the part of the branch with the state inside the
    schedule's [start, end] and the free parameter within `width` of `p_fixed`."""

    p_fixed: float
    indices: np.ndarray                 # branch points on the transition
    state_range: tuple[float, float]    # lowest, highest scheduled state on it
    p_spread: float                     # max |p - p_fixed| on it
    min_abs_eig_scheduled: float        # smallest |lambda| of the scheduled system's Jacobian on it
    min_abs_eig_original: float         # smallest |lambda| of the original Jacobian (control frozen)
    max_re_original: float              # largest Re lambda of the original Jacobian on it
    n_lp_on_transition: int             # LPs located on it (interpolation-scale wiggles)
    max_unstable_scheduled: int
    stable_runs: list[tuple[int, int]] = field(default_factory=list)   # stable runs of the branch
    high_stable: tuple[int, int] | None = None   # the stable run just above the transition
    high_alpha_range: tuple[float, float] | None = None   # state range of that run
    high_p_range: tuple[float, float] | None = None       # free parameter over that run
    gap: float | None = None             # |p at the start of the high stable run - p_fixed|
    jump_at_start: float | None = None   # largest eigenvalue change of the scheduled Jacobian across the start
    jump_at_end: float | None = None     # ... and across the schedule's end (held beyond)
    stationary: list = field(default_factory=list)   # (state, min |lambda| of the original system) where S' = 0


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    out, i0 = [], None
    for i, m in enumerate(mask):
        if m and i0 is None:
            i0 = i
        if not m and i0 is not None:
            out.append((i0, i - 1))
            i0 = None
    if i0 is not None:
        out.append((i0, mask.size - 1))
    return out


def refine_run_start(system: ODESystem, branch: Branch, i_unst: int, j: int, par0, n_steps: int = 100):
    """(state, parameter) of the first stable point from branch point i_unst (unstable) towards its
    neighbour j (stable), by a fine continuation of `system` (the scheduled one); None if none is found."""
    if not (0 <= i_unst < branch.n_points and 0 <= j < branch.n_points):
        return None
    arc = float(np.linalg.norm(np.append(branch.states[j] - branch.states[i_unst],
                                         branch.parameter[j] - branch.parameter[i_unst])))
    h = max(arc / n_steps, 1e-9)
    par = np.array(par0, dtype=float)
    ifree = system.par_index(branch.parameter_name)
    par[ifree] = branch.parameter[i_unst]
    lo, hi = sorted((branch.parameter[i_unst], branch.parameter[j]))
    pad = 1e-3 * (hi - lo) + 1e-12
    o = ContinuationOptions(ds=h, ds_min=h * 1e-3, ds_max=h, max_steps=3 * n_steps, detect=frozenset(),
                            p_min=lo - pad, p_max=hi + pad)
    # head for point j (on a vertical piece the parameter's sign says nothing about the way to go)
    tan = np.append(branch.states[j] - branch.states[i_unst], branch.parameter[j] - branch.parameter[i_unst])
    fine = continue_equilibrium(system, branch.states[i_unst], par, branch.parameter_name, o, directions=(+1,),
                                tangent=tan / np.linalg.norm(tan))
    k = np.nonzero(np.asarray(fine.stable, bool))[0]
    if k.size == 0:
        return None
    # the merged branch may run either way: take the stable point nearest the start along the arc
    i0 = int(np.argmin(np.linalg.norm(fine.states - branch.states[i_unst], axis=1)))
    kk = int(k[np.argmin(np.abs(fine.arclength[k] - fine.arclength[i0]))])
    return fine.states[kk], float(fine.parameter[kk])


def _pinned(system: ODESystem, i: int, value: float) -> ODESystem:
    """The system with state i held at `value` and its own equation dropped (n - 1 equations, n - 1 unknowns).

    On a line of equilibria the remaining equations fix the point at the given state value."""
    def f(z, par):
        x = np.insert(np.asarray(z), i, value)
        return np.delete(np.asarray(system.f(x, par)), i)
    return ODESystem(f, system.n - 1, system.npar)


def _matched_change(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a_i - b_pi(i)| over the matching of two spectra that minimises the total distance."""
    d = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(d)
    return float(d[r, c].max())


def eigen_jump(system: ODESystem, schedule: Schedule, x, par, at: float) -> float:
    """Eigenvalue change of the scheduled system's Jacobian across state value `at` (start or end of the
    schedule) at the state x (its scheduled entry set to `at`): the dS/dx term switches on or off there."""
    F = scheduled_system(system, schedule)
    i = list(system.state_names).index(schedule.state)
    eps = 1e-9 * (1 + abs(at))
    xa, xb = np.array(x, dtype=float), np.array(x, dtype=float)
    xa[i], xb[i] = at - eps, at + eps
    return _matched_change(np.linalg.eigvals(F.dfdx(xa, par)), np.linalg.eigvals(F.dfdx(xb, par)))


def transition_summary(branch: Branch, schedule: Schedule, original: ODESystem, p_fixed: float,
                       par0, width: float = 1e-2 * np.pi / 180, scheduled: ODESystem | None = None
                       ) -> TransitionSummary:
    """Analyse a scheduled-system branch around its transition at p = p_fixed.

    `original` is the unscheduled system (same parameter layout), `par0` the parameter vector of the
    run (the free entry is taken from the branch).
    """
    i = list(branch.state_names).index(schedule.state)
    s = branch.states[:, i]
    p = branch.parameter
    on = (s >= schedule.start) & (s <= schedule.end) & (np.abs(p - p_fixed) <= width)
    idx = np.nonzero(on)[0]
    if idx.size == 0:
        raise ValueError("the branch has no point on the transition (state inside the schedule at the "
                         "fixed parameter)")
    ifree = original.par_index(branch.parameter_name)
    bound = schedule.bind(original.state_names, original.par_names)
    ev_o = []
    for k in idx:
        par = np.array(par0, dtype=float)
        par[ifree] = p[k]
        u = bound.apply(branch.states[k], par)
        ev_o.append(np.linalg.eigvals(original.dfdx(branch.states[k], u)))
    ev_o = np.array(ev_o)
    ev_s = branch.eigenvalues[idx] if branch.eigenvalues is not None else ev_o * np.nan
    lo_s, hi_s = float(s[idx].min()), float(s[idx].max())
    n_lp = sum(1 for sp in branch.special_points if sp.type == PointType.LP
               and abs(sp.parameter[branch.parameter_name] - p_fixed) <= width
               and min(lo_s, schedule.start) - 1e-9 <= sp.state[i] <= max(hi_s, schedule.end) + 1e-9)
    stable = np.asarray(branch.stable, bool)
    runs = _runs(stable)
    high = None
    for r in runs:
        if s[r[0]: r[1] + 1].min() >= lo_s - 1e-9 and s[r[0]: r[1] + 1].max() > hi_s - 1e-9 and \
                not np.any(np.isin(np.arange(r[0], r[1] + 1), idx[s[idx] < hi_s - 1e-6])):
            high = r
            break
    stationary: list = []
    out = TransitionSummary(p_fixed=p_fixed, indices=idx, state_range=(lo_s, hi_s),
                            p_spread=float(np.max(np.abs(p[idx] - p_fixed))),
                            min_abs_eig_scheduled=float(np.min(np.abs(ev_s))),
                            min_abs_eig_original=float(np.min(np.abs(ev_o))),
                            max_re_original=float(np.max(ev_o.real)), n_lp_on_transition=n_lp,
                            max_unstable_scheduled=int(np.max(branch.n_unstable[idx])),
                            stable_runs=runs, high_stable=high, stationary=stationary)
    # where S' = 0 the original system (control frozen) is singular: det f_x = -S' det h_y
    for xs in schedule.stationary_points():
        k = int(idx[np.argmin(np.abs(s[idx] - xs))])
        par = np.array(par0, dtype=float)
        par[ifree] = p_fixed
        x_guess = branch.states[k].copy()
        x_guess[i] = xs
        u = bound.apply(x_guess, par)
        # the original system at fixed control: its equilibrium with the state pinned is the swap point;
        # solve the scheduled system at p_fixed from the guess (the transition passes through it)
        ok, xe = newton_fixed_par(_pinned(scheduled_system(original, schedule), i, xs), np.delete(x_guess, i),
                                  par, 1e-11, 40)
        if ok:
            x_full = np.insert(xe, i, xs)
            u = bound.apply(x_full, par)
            out_ev = float(np.min(np.abs(np.linalg.eigvals(original.dfdx(x_full, u)))))
            stationary.append((float(xs), out_ev))
    for attr, at in (("jump_at_start", schedule.start), ("jump_at_end", schedule.end)):
        k = int(idx[np.argmin(np.abs(s[idx] - at))])
        par = np.array(par0, dtype=float)
        par[ifree] = p[k]
        try:
            setattr(out, attr, eigen_jump(original, schedule, branch.states[k], par, at))
        except ValueError:
            pass
    if high is not None:
        seg = slice(high[0], high[1] + 1)
        out.high_alpha_range = (float(s[seg].min()), float(s[seg].max()))
        out.high_p_range = (float(p[seg].min()), float(p[seg].max()))
        # the end of the run near the transition and the far end
        j = high[0] if abs(s[high[0]] - hi_s) < abs(s[high[1]] - hi_s) else high[1]
        far, i_far = (high[1], high[1]) if j == high[0] else (high[0], high[0] - 1)
        # the far end at the located special point that bounds it, if there is one
        for sp in branch.special_points:
            if sp.index == i_far and branch.parameter_name in sp.parameter:
                a_sp, p_sp = float(sp.state[i]), float(sp.parameter[branch.parameter_name])
                out.high_alpha_range = (min(out.high_alpha_range[0], a_sp), max(out.high_alpha_range[1], a_sp))
                out.high_p_range = (min(out.high_p_range[0], p_sp), max(out.high_p_range[1], p_sp))
        pj = float(p[j])
        if scheduled is not None:
            fine = refine_run_start(scheduled, branch, j - 1 if j == high[0] else j + 1, j, par0)
            if fine is not None:
                pj = fine[1]
                out.high_p_range = (min(out.high_p_range[0], pj), max(out.high_p_range[1], pj))
                out.high_alpha_range = (min(out.high_alpha_range[0], float(fine[0][i])), out.high_alpha_range[1])
        out.gap = float(abs(pj - p_fixed))
    return out
