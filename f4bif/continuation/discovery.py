"""Discovery of every equilibrium branch: Newton from space-filling seeds, deduplication, continuation."""

from __future__ import annotations

import re
import time
from typing import Callable

import numpy as np

from .arclength import StepProgress
from .equilibria import StartPointError, compiled_step, continue_equilibrium
from .options import ContinuationOptions, as_options
from .switching import SwitchError, switch_branch
from .system import ODESystem
from f4bif.results import Branch, PointType, SpecialPoint


def damped_newton(system: ODESystem, x0, par, tol: float, max_iter: int, lo=None, hi=None):
    """Newton with step halving on |f|; None if it fails, leaves [lo, hi] or the model raises.

    Where the system offers a compiled corrector (`equilibria.compiled_step`) with a `newton`, that does
    the same iterations in one call (and hands back to these where the model would raise)."""
    step = compiled_step(system, par, 0)
    newton = getattr(step, "newton", None)
    if newton is not None:
        code, x = newton(x0, tol, max_iter, lo, hi, float(np.asarray(par, dtype=float)[0]))
        if code >= 0:
            return x if code == 1 else None
    x = np.array(x0, dtype=float)
    try:
        r = np.asarray(system.rhs(x, par), float)
        nr = np.max(np.abs(r))
        for _ in range(max_iter):
            dx = np.linalg.solve(system.dfdxp(x, par, ()), r)
            lam = 1.0
            for _ in range(12):
                xn = x - lam * dx
                if lo is not None and (np.any(xn < lo) or np.any(xn > hi)):
                    lam *= 0.5
                    continue
                rn = np.asarray(system.rhs(xn, par), float)
                if np.all(np.isfinite(rn)) and np.max(np.abs(rn)) < nr * (1 - 1e-4 * lam) + tol:
                    break
                lam *= 0.5
            else:
                return None
            x, r = xn, rn
            nr = np.max(np.abs(r))
            if nr <= tol:
                return x
    except (ValueError, ArithmeticError):
        return None
    return x if np.max(np.abs(r)) <= tol else None


def _scaled(branch: Branch, scale: np.ndarray) -> np.ndarray:
    return np.column_stack([branch.states, branch.parameter]) / scale


def distance_to_branch(points_scaled: np.ndarray, y_scaled: np.ndarray) -> float:
    """Distance of a point to the polyline through the branch points (same scaling)."""
    if points_scaled.shape[0] == 1:
        return float(np.linalg.norm(points_scaled[0] - y_scaled))
    a, b = points_scaled[:-1], points_scaled[1:]
    d = b - a
    lam = np.clip(np.sum((y_scaled - a) * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-300), 0, 1)
    return float(np.min(np.linalg.norm(a + lam[:, None] * d - y_scaled, axis=1)))


def covers(new_scaled: np.ndarray, known_scaled: np.ndarray, tol: float, min_points: int = 3) -> bool:
    """True when the new branch retraces a known one: most known points lying inside the new branch's box are
    within `tol` of the new branch's polyline.

    This is the check from the other side of `distance_to_branch`: a sparsely sampled known branch (long chords
    through a curved stretch) can leave a seed on it farther than `tol` from its polyline, but the densely
    continued new branch then passes through the known points themselves.
    """
    lo, hi = new_scaled.min(axis=0) - tol, new_scaled.max(axis=0) + tol
    inside = known_scaled[np.all((known_scaled >= lo) & (known_scaled <= hi), axis=1)]
    if inside.shape[0] < min_points:
        return False
    close = np.array([distance_to_branch(new_scaled, y) < tol for y in inside])
    return bool(close.sum() >= min_points and close.mean() > 0.8)


def mirrored_reason(reason: str, system: ODESystem, ifree: int) -> str:
    """The stop reason of a branch's mirror image: every `name = value` of a state or of the free parameter
    that the symmetry flips has its sign flipped, and p_min/p_max swap when the free parameter flips.

    The values keep their printed digits (and units, see `ODESystem.shown`): "state bound: beta = -30 deg
    reached" becomes "state bound: beta = 30 deg reached" when beta flips."""
    Sx, Sp = system.symmetry
    flips = {name: Sx(np.eye(system.n)[i])[i] < 0 for i, name in enumerate(system.state_names)}
    pname = system.par_names[ifree]
    flips[pname] = Sp(np.eye(system.npar)[ifree])[ifree] < 0

    def negated(sign: str, digits: str) -> str:
        return digits if _is_zero(digits) else ("" if sign == "-" else "-") + digits

    def flip(m: re.Match) -> str:
        name, sign, digits = m.group(1), m.group(2), m.group(3)
        return f"{name} = {negated(sign, digits)}" if flips.get(name) else m.group(0)

    out = re.sub(r"\b([A-Za-z_][A-Za-z_0-9]*) = (-?)(\d[\w.+-]*)", flip, reason)
    if flips[pname]:
        def bound(m: re.Match) -> str:
            side = "max" if m.group(1) == "min" else "min"
            return f"p_{side} ({negated(m.group(2), m.group(3))}" if m.group(3) else f"p_{side} ("
        out = re.sub(r"\bp_(min|max) \((?:(-?)(\d[\w.+-]*)(?=\)))?", bound, out)
    return out


def _is_zero(digits: str) -> bool:
    try:
        return float(digits) == 0.0
    except ValueError:
        return False


def mirror_branch(system: ODESystem, branch: Branch, ifree: int, branch_id: str) -> Branch:
    """The mirror image of `branch` under `system.symmetry` (assumed linear, e.g. sign flips)."""
    Sx, Sp = system.symmetry
    par = np.asarray(branch.options["parameters"], float)
    pm = np.array([Sp(np.where(np.arange(par.size) == ifree, v, par))[ifree] for v in branch.parameter])
    states = np.array([Sx(x) for x in branch.states])
    mb = Branch(id=branch_id, parameter_name=branch.parameter_name, state_names=branch.state_names,
                parameter=pm, states=states, arclength=branch.arclength.copy(),
                eigenvalues=None if branch.eigenvalues is None else branch.eigenvalues.copy(),
                stable=None if branch.stable is None else branch.stable.copy(),
                n_unstable=None if branch.n_unstable is None else branch.n_unstable.copy(),
                kind=branch.kind, stop_reason=mirrored_reason(branch.stop_reason, system, ifree),
                options=dict(branch.options))
    mb.options["mirror_of"] = branch.id
    if branch.eigenvectors is not None:
        mb.eigenvectors = np.stack([np.column_stack([Sx(v) for v in E.T]) for E in branch.eigenvectors])
    if branch.sensitivities is not None:
        signs = Sp(np.ones(par.size))               # d lambda / d p_j flips with p_j
        mb.sensitivities = branch.sensitivities * signs
        mb.sensitivity_names = branch.sensitivity_names
    for k, v in branch.extra.items():
        if k == "tangent":
            mb.extra[k] = np.column_stack([np.array([Sx(t[:-1]) for t in v]), v[:, -1]])
        elif k == "sensitivities_partial":
            mb.extra[k] = v * Sp(np.ones(par.size))
        else:
            mb.extra[k] = v.copy()
    for sp in branch.special_points:
        data = dict(sp.data)
        if "eigenvector" in data:
            data["eigenvector"] = Sx(data["eigenvector"])
        if "tangent" in data:
            data["tangent"] = np.append(Sx(data["tangent"][:-1]), data["tangent"][-1])
        p = Sp(np.where(np.arange(par.size) == ifree, list(sp.parameter.values())[0], par))[ifree]
        mb.special_points.append(SpecialPoint(type=sp.type, index=sp.index, parameter={branch.parameter_name: float(p)},
                                              state=Sx(sp.state), status=sp.status, bracket=sp.bracket,
                                              tolerance=sp.tolerance, data=data))
    return mb


def discover_branches(system: ODESystem, free, par_range, options: ContinuationOptions | None = None,
                      n_seeds: int = 64, n_par: int = 5, par0=None, bounds=None, known=(), seed: int = 0,
                      mirrors: bool = True, switch: bool = True, max_branches: int = 40,
                      newton_max_iter: int = 30, dedup_tol: float = 1e-3, id_prefix: str = "",
                      stats: dict | None = None, progress: StepProgress | None = None,
                      on_branch: Callable[[list[Branch]], None] | None = None) -> list[Branch]:
    """Find the equilibrium branches in `par_range` = (lo, hi) of parameter `free`.

    Seeds: `n_seeds` states from a scrambled Halton sequence in `bounds` (default system.state_bounds;
    infinite entries are not allowed) at each of `n_par` evenly spaced parameter values; each is solved by
    damped Newton at fixed parameter. A solution already on a known branch (`known` plus those found so
    far), or whose mirror image is (via system.symmetry), is dropped; otherwise it is continued both ways
    within par_range (options.p_min/p_max are narrowed to it). With `switch`, branches leaving the found
    ones at BPs are added; with `mirrors`, the mirror image of each branch that is not its own mirror.
    "On a branch" means within `dedup_tol` of its polyline, states and parameter scaled by the widths of
    bounds and par_range. Ids: id_prefix + '0', '1', ... in order of discovery (deterministic for a given
    `seed`); mirror images get the id of their original plus 'm'. At most `max_branches` are returned.
    `stats`, if a dict, receives counts and timings (s). `progress(done, total)` is called before each
    seed (total: n_seeds * n_par) and once at the end. `on_branch(found)`, if given, is called with the
    branches found so far (a new list, mirror images not yet added) each time one is added.

    A KeyboardInterrupt (Ctrl-C, or SIGTERM raised as one) propagates with the attribute `partial`: the
    branches found before it (as `on_branch` sees them), for the caller to keep.
    """
    t0 = time.perf_counter()
    o = as_options(options)
    ifree = system.par_index(free)
    (lo_p, hi_p), par0, (blo, bhi) = _checked_ranges(system, par_range, n_seeds, n_par, par0, bounds)
    oc = o.replace(p_min=max(o.p_min, lo_p), p_max=min(o.p_max, hi_p))
    search = _Search(system, ifree, par0, oc, np.append(bhi - blo, hi_p - lo_p), known, dedup_tol, max_branches,
                     id_prefix)
    search.progress, search.on_branch = progress, on_branch
    from scipy.stats import qmc  # deferred: scipy.stats is a 0.5 s import

    seeds = qmc.Halton(d=system.n, scramble=True, seed=seed).random(n_seeds)
    try:
        search.from_seeds(blo + seeds * (bhi - blo), np.linspace(lo_p, hi_p, n_par), o.newton_tol,
                          newton_max_iter, blo, bhi)
        if switch:
            search.from_branch_points()
    except KeyboardInterrupt as err:
        err.partial = list(search.branches)
        raise
    out = search.with_mirrors() if mirrors else list(search.branches)
    if progress is not None:
        progress(n_seeds * n_par, n_seeds * n_par)
    if stats is not None:
        stats.update(n_seeds=int(n_seeds), n_par=int(n_par), newton_converged=search.n_converged,
                     continued=search.n_new, branches=len(out), time_newton_s=search.t_newton,
                     time_continuation_s=search.t_cont, time_total_s=time.perf_counter() - t0)
    return out


def _checked_ranges(system: ODESystem, par_range, n_seeds, n_par, par0, bounds):
    """((lo, hi) of the parameter, the full parameter vector, (lo, hi) of the state box); ValueError if bad."""
    lo_p, hi_p = (float(v) for v in par_range)
    if not lo_p < hi_p:
        raise ValueError(f"`par_range` ({lo_p}, {hi_p}) must have lo < hi")
    if not (isinstance(n_seeds, int) and n_seeds >= 1 and isinstance(n_par, int) and n_par >= 1):
        raise ValueError(f"`n_seeds` ({n_seeds!r}) and `n_par` ({n_par!r}) must be integers >= 1")
    if par0 is None:
        par0 = system.meta.get("par0", np.zeros(system.npar) if system.npar == 1 else None)
        if par0 is None:
            raise ValueError("`par0`: the full parameter vector is needed (system.meta has no 'par0')")
    par0 = np.asarray(par0, float)
    if bounds is None:
        bounds = system.state_bounds
    if bounds is None:
        raise ValueError("`bounds`: give a state box (lo, hi) or set ODESystem.state_bounds")
    blo, bhi = (np.asarray(b, float) for b in bounds)
    if not (np.all(np.isfinite(blo)) and np.all(np.isfinite(bhi)) and np.all(blo < bhi)):
        raise ValueError(f"`bounds` must be finite with lo < hi in every state; got lo = {blo.tolist()}, "
                         f"hi = {bhi.tolist()}")
    return (lo_p, hi_p), par0, (blo, bhi)


class _Search:
    """The branches found so far in one `discover_branches` call, the known ones (scaled) and the tests
    for "already known"; counts and timings of the seeds' Newton solves and of the continuations."""

    def __init__(self, system: ODESystem, ifree: int, par0: np.ndarray, options: ContinuationOptions,
                 scale: np.ndarray, known, tol: float, max_branches: int, id_prefix: str):
        self.system, self.ifree, self.par0, self.options = system, ifree, par0, options
        self.scale, self.tol, self.max_branches, self.id_prefix = scale, tol, max_branches, id_prefix
        self.sym_ok = system.symmetry is not None and _symmetry_keeps_slice(system, par0, ifree)
        self.branches: list[Branch] = []
        self.scaled = [_scaled(b, scale) for b in known]
        self.shifts = _angle_shifts(system, scale)
        self.n_converged = self.n_new = 0
        self.t_newton = self.t_cont = 0.0
        self.progress: StepProgress | None = None     # called before each seed: (seeds done, seeds in all)
        self.on_branch: Callable[[list[Branch]], None] | None = None   # called after each branch added

    def on_known(self, x, p) -> bool:
        """(x, p) or its mirror image lies on a known or found branch (angles compared modulo their period)."""
        ys = [np.append(x, p) / self.scale]
        if self.sym_ok:
            Sx, Sp = self.system.symmetry
            pm = Sp(np.where(np.arange(self.par0.size) == self.ifree, p, self.par0))[self.ifree]
            ys.append(np.append(Sx(x), pm) / self.scale)
        return any(distance_to_branch(P, y + s) < self.tol for P in self.scaled for y in ys for s in self.shifts)

    def retraces(self, br: Branch) -> bool:
        """The new branch (or its mirror image) retraces a known or found one."""
        images = [_scaled(br, self.scale)]
        if self.sym_ok:
            images.append(_scaled(mirror_branch(self.system, br, self.ifree, br.id + "m"), self.scale))
        return any(covers(img + s, K, self.tol) for img in images for s in self.shifts for K in self.scaled)

    def add(self, br: Branch) -> None:
        self.branches.append(br)
        self.scaled.append(_scaled(br, self.scale))
        if self.on_branch is not None:
            self.on_branch(list(self.branches))

    def from_seeds(self, seeds: np.ndarray, par_values, newton_tol: float, newton_max_iter: int, blo, bhi):
        """Solve every seed at every parameter value; continue each new solution off the known branches."""
        solutions: list[np.ndarray] = []      # every distinct Newton solution (x, p) so far
        total, done = len(par_values) * len(seeds), 0
        for p in par_values:
            par = self.par0.copy()
            par[self.ifree] = p
            for xs in seeds:
                if len(self.branches) >= self.max_branches:
                    break
                if self.progress is not None:
                    self.progress(done, total)
                done += 1
                t1 = time.perf_counter()
                x = damped_newton(self.system, xs, par, newton_tol, newton_max_iter, blo, bhi)
                self.t_newton += time.perf_counter() - t1
                if x is None:
                    continue
                self.n_converged += 1
                if any(np.linalg.norm((np.append(x, p) - f) / self.scale) < 1e-8 for f in solutions):
                    continue
                solutions.append(np.append(x, p))
                if not self.on_known(x, p):
                    self._continue_from(x, par, p)

    def _continue_from(self, x, par, p) -> None:
        t1 = time.perf_counter()
        try:
            br = continue_equilibrium(self.system, x, par, self.ifree, self.options,
                                      branch_id=f"{self.id_prefix}{len(self.branches)}")
        except StartPointError:
            return
        finally:
            self.t_cont += time.perf_counter() - t1
        if self.retraces(br):
            return
        br.options["discovered_from"] = {"state": x.tolist(), "parameter": float(p)}
        self.add(br)
        self.n_new += 1

    def from_branch_points(self) -> None:
        """Add the branches that leave the found ones at their BPs."""
        t1 = time.perf_counter()
        for br in list(self.branches):
            for sp in br.special_points:
                if sp.type != PointType.BP or len(self.branches) >= self.max_branches:
                    continue
                try:
                    nb = switch_branch(self.system, br, sp, self.options,
                                       branch_id=f"{self.id_prefix}{len(self.branches)}")
                except SwitchError:
                    continue
                mid = nb.n_points // 2
                if self.on_known(nb.states[mid], nb.parameter[mid]):
                    continue
                self.add(nb)
        self.t_cont += time.perf_counter() - t1

    def with_mirrors(self) -> list[Branch]:
        """The branches found, then the mirror image of each that is not its own mirror."""
        out = list(self.branches)
        if not self.sym_ok:
            return out
        for br in self.branches:
            if len(out) >= self.max_branches:
                break
            mb = mirror_branch(self.system, br, self.ifree, br.id + "m")
            mid = mb.n_points // 2
            if distance_to_branch(_scaled(br, self.scale),
                                  np.append(mb.states[mid], mb.parameter[mid]) / self.scale) >= self.tol:
                out.append(mb)
        return out


def _angle_shifts(system: ODESystem, scale: np.ndarray) -> list[np.ndarray]:
    """Scaled shifts by -1, 0, +1 periods of every state that is an angle (x and x + period are one
    solution; `system.meta['periodic_states']`), all combinations."""
    shifts = [np.zeros(system.n + 1)]
    for i, period in dict(system.meta.get("periodic_states", {})).items():
        e = np.zeros(system.n + 1)
        e[i] = period / scale[i]
        shifts = [s + k * e for s in shifts for k in (-1, 0, 1)]
    return shifts


def _symmetry_keeps_slice(system: ODESystem, par0: np.ndarray, ifree: int) -> bool:
    """The mirror map keeps every fixed parameter (so mirror images lie in the same diagram)."""
    Sp = system.symmetry[1]
    m = np.asarray(Sp(par0.copy()), float)
    keep = np.arange(par0.size) != ifree
    return bool(np.allclose(m[keep], par0[keep], rtol=0, atol=1e-14))
