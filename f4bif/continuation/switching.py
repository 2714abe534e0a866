"""Branch switching at a branch point (BP): onto the bifurcating branch along the second null direction."""

from __future__ import annotations

import time

import numpy as np

from .curve import correct
from .equilibria import continue_from_point, equilibrium_functions
from .options import ContinuationOptions, as_options
from .system import ODESystem
from f4bif.results import Branch, PointType, SpecialPoint


class SwitchError(ValueError):
    """No bifurcating branch could be reached from the given point."""


def bifurcation_directions(J: np.ndarray, t_known: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t1, t2): the known branch tangent projected on the 2-D null space of J (n x n+1) at a simple BP,
    and the unit null direction orthogonal to it (the candidate tangent of the other branch)."""
    _, sv, vt = np.linalg.svd(J)
    P = vt[-2:].T                         # (n+1, 2): right singular vectors of the two smallest values
    c = P.T @ t_known
    if np.linalg.norm(c) < 1e-8:
        raise SwitchError("the branch tangent is not in the null space of [f_x f_p]: not a branch point")
    t1 = P @ c / np.linalg.norm(c)
    t2 = P @ np.array([-c[1], c[0]])
    return t1, t2 / np.linalg.norm(t2)


def _distance_to_branch(branch: Branch, y: np.ndarray) -> float:
    pts = np.column_stack([branch.states, branch.parameter])
    a, b = pts[:-1], pts[1:]
    d = b - a
    lam = np.clip(np.sum((y - a) * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-300), 0, 1)
    return float(np.min(np.linalg.norm(a + lam[:, None] * d - y, axis=1))) if len(a) else np.inf


def switch_branch(system: ODESystem, branch: Branch, bp: SpecialPoint | int,
                  options: ContinuationOptions | None = None, branch_id: str | None = None,
                  h: float | None = None, directions=(+1, -1)) -> Branch:
    """Continue the branch that crosses `branch` at the branch point `bp` (a SpecialPoint or its index in
    branch.special_points).

    The second direction t2 of the two-dimensional null space of [f_x f_p] at the BP (orthogonal to the
    known tangent) is taken as predictor: y = y_BP + h t2, corrected on the hyperplane t2 . (y - y_pred) = 0,
    for h = options.ds (then -h, then smaller). The corrected point must lie off the original branch; it
    is then continued both ways (so the new branch runs through the BP). Raises SwitchError if no point
    off the original branch is found.
    """
    o = as_options(options)
    if isinstance(bp, (int, np.integer)):
        bp = branch.special_points[int(bp)]
    if bp.type != PointType.BP:
        raise ValueError(f"`bp` is a {bp.type.value} point; branch switching needs a BP")
    par0 = np.asarray(branch.options.get("parameters"), dtype=float)
    ifree = int(branch.options.get("free_index", system.par_index(branch.parameter_name)))
    if par0.shape != (system.npar,):
        raise ValueError(f"branch {branch.id!r} does not record its parameter vector (options['parameters'])")
    G, jac, _ = equilibrium_functions(system, par0, ifree)
    y_bp = np.append(bp.state, bp.parameter[branch.parameter_name])
    t_known = bp.data.get("tangent")
    if t_known is None:
        t_known = branch.extra["tangent"][bp.index]
    _, t2 = bifurcation_directions(jac(y_bp), np.asarray(t_known, float))
    t_start = time.perf_counter()
    h0 = o.ds if h is None else float(h)
    tried = []
    for hh in (h0, -h0, 0.3 * h0, -0.3 * h0, 0.1 * h0, -0.1 * h0):
        y_pred = y_bp + hh * t2
        ok, y, _, res = correct(G, jac, y_pred, t2, o.newton_tol, 2 * o.newton_max_iter)
        d = _distance_to_branch(branch, y) if ok else np.nan
        tried.append((hh, ok, d))
        if ok and d > 0.25 * abs(hh):
            nb = continue_from_point(system, y, par0, ifree, o, tuple(directions),
                                     branch_id if branch_id is not None else f"{branch.id}.{bp.index}",
                                     tangent=np.sign(hh) * t2)
            nb.options["switched_from"] = {"branch": branch.id, "index": int(bp.index),
                                           "parameter": float(y_bp[-1])}
            nb.options["time_s"] = time.perf_counter() - t_start
            return nb
    raise SwitchError(f"no bifurcating branch found at the BP of branch {branch.id!r} "
                      f"({branch.parameter_name} = {y_bp[-1]:.6g}); tried (h, converged, distance) {tried}")
