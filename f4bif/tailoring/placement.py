"""Eigenvalue-placement continuation (paper §5 step 4, first approach): f = 0, Re λ_sel − target = 0, a control as extra unknown.

Phase 1 (`drag_eigenvalue`): the free parameter is held, the control u_k is an unknown and the target
tau itself is the continuation parameter, moved from the selected eigenvalue's real part at the start
to the wanted value. Phase 2 (`hold_eigenvalue`): tau is held at the target and the original free
parameter moves, tracing the two-parameter curve (p, u_k) along which Re λ_sel stays at the target.
"The same" eigenvalue is selected from step to step by eigenvector overlap with the last accepted point
(weighted with closeness of the eigenvalue), not by ordering, so crossings of other eigenvalues do not
switch it. The row of the Jacobian for Re λ is exact to second-derivative accuracy:
d λ = w^H (d f_x) v / (w^H v).
"""

from __future__ import annotations

import numpy as np

from f4bif.continuation.codim2.common import dir_jacobians
from f4bif.continuation.curve import trace_curve
from f4bif.continuation.eigen import eig_normalised
from f4bif.continuation.options import ContinuationOptions
from f4bif.continuation.system import ODESystem
from f4bif.results import Branch


class EigenvalueSelector:
    """Keeps hold of one eigenvalue of f_x: the one whose right eigenvector overlaps most with the
    reference (|v_ref^H v|, unit vectors), minus a small penalty for a jump in the eigenvalue."""

    def __init__(self, A: np.ndarray, select):
        w, V = eig_normalised(A)
        if isinstance(select, (int, np.integer)):
            order = np.lexsort((-w.imag, -w.real))
            if not 0 <= int(select) < w.size:
                raise ValueError(f"`select` index {select} is out of range 0..{w.size - 1}")
            j = order[int(select)]
        else:
            j = int(np.argmin(np.abs(w - complex(select))))
        self.lam, self.v = complex(w[j]), V[:, j].copy()

    def pick(self, A: np.ndarray):
        w, V = eig_normalised(A)
        ov = np.abs(self.v.conj() @ V)
        jump = np.abs(w - self.lam) / (1.0 + abs(self.lam))
        j = int(np.argmax(ov - 0.1 * jump))
        return complex(w[j]), V[:, j], j

    def accept(self, A: np.ndarray) -> None:
        lam, v, _ = self.pick(A)
        d = self.v.conj() @ v
        self.lam, self.v = lam, v * (abs(d) / d if abs(d) > 0 else 1.0)


def _lambda_row(system: ODESystem, x, par, A, lam, v, ik: int, ip: int):
    """d Re λ / d (x, u_k, p) at an eigenpair (lam, v) of A = f_x."""
    wl, U = np.linalg.eig(A.T)
    u = U[:, int(np.argmin(np.abs(wl - lam)))].conj()        # left eigenvector: u^H A = lam u^H
    denom = u.conj() @ v
    Dxr, Dpr = dir_jacobians(system, x, par, v.real)
    Dxi, Dpi = dir_jacobians(system, x, par, v.imag)
    dx = (u.conj() @ (Dxr + 1j * Dxi)) / denom
    dp = (u.conj() @ (Dpr + 1j * Dpi)) / denom
    return np.concatenate([dx.real, [dp[ik].real, dp[ip].real]])


class _Placement:
    """Unknowns y = (x, u_k, theta); theta is tau (phase 'drag') or the free parameter (phase 'hold')."""

    def __init__(self, system, par0, control, free, phase: str, target: float, selector):
        self.s = system
        self.ik = system.par_index(control)
        self.ip = system.par_index(free) if free is not None else None
        if self.ip is not None and self.ip == self.ik:
            raise ValueError(f"the control {control!r} cannot also be the free parameter")
        self.par0 = np.asarray(par0, dtype=float).copy()
        self.phase, self.target, self.sel = phase, float(target), selector
        self.n = system.n

    def unpack(self, y):
        x = y[: self.n]
        par = self.par0.copy()
        par[self.ik] = y[self.n]
        tau = self.target
        if self.phase == "drag":
            tau = y[-1]
        else:
            par[self.ip] = y[-1]
        return x, par, tau

    def G(self, y):
        x, par, tau = self.unpack(y)
        lam, _, _ = self.sel.pick(self.s.dfdx(x, par))
        return np.append(np.asarray(self.s.f(x, par), dtype=float), lam.real - tau)

    def jac(self, y):
        x, par, tau = self.unpack(y)
        A = self.s.dfdx(x, par)
        fp = self.s.dfdp(x, par)
        lam, v, _ = self.sel.pick(A)
        ipar = self.ip if self.ip is not None else self.ik
        row = _lambda_row(self.s, x, par, A, lam, v, self.ik, ipar)
        if self.phase == "drag":
            top = np.hstack([A, fp[:, [self.ik]], np.zeros((self.n, 1))])
            last = np.concatenate([row[: self.n + 1], [-1.0]])
        else:
            top = np.hstack([A, fp[:, [self.ik]], fp[:, [self.ip]]])
            last = row
        return np.vstack([top, last[None, :]])


def _run(prob: _Placement, y0, options, directions, branch_id, pname):
    parts = []
    lam0, v0 = prob.sel.lam, prob.sel.v.copy()
    for d in directions:
        prob.sel.lam, prob.sel.v = lam0, v0.copy()

        def monitor(y, t, J):
            x, par, _ = prob.unpack(y)
            prob.sel.accept(prob.s.dfdx(x, par))
            return prob.sel.lam

        res = trace_curve(prob.G, prob.jac, y0, options, direction=d, par_index=-1, monitor=monitor)
        parts.append((d, res))
    ys, lams, reasons = [], [], []
    for d, res in sorted(parts, key=lambda p: p[0]):
        reasons.append(f"{'+' if d > 0 else '-'}: {res.stop_reason}")
        if res.n_points == 0:
            continue
        if d < 0 and len(parts) > 1:
            ys.append(res.y[::-1]); lams.append(res.monitor[::-1])
        else:
            skip = 1 if ys else 0
            ys.append(res.y[skip:]); lams.append(res.monitor[skip:])
    if not ys:
        raise RuntimeError(f"eigenvalue placement: the start point did not converge ({'; '.join(reasons)})")
    Y = np.vstack(ys)
    lam = np.concatenate([np.asarray(m, complex) for m in lams])
    W = np.array([np.linalg.eigvals(prob.s.dfdx(*prob.unpack(y)[:2])) for y in Y])
    n_unst = np.sum(W.real > 0, axis=1)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Y, axis=0), axis=1))])
    cname = prob.s.par_names[prob.ik]
    extra = {cname: Y[:, prob.n].copy(), "lambda_selected": lam}
    return Branch(id=branch_id, parameter_name=pname, state_names=tuple(prob.s.state_names),
                  parameter=Y[:, -1].copy(), states=Y[:, : prob.n].copy(), arclength=arc,
                  eigenvalues=W, stable=n_unst == 0, n_unstable=n_unst, extra=extra, kind="placement",
                  stop_reason="; ".join(reasons), options=options.to_dict())


def drag_eigenvalue(system: ODESystem, x0, par0, control, target: float, options: ContinuationOptions,
                    *, select=0, branch_id: str = "drag") -> Branch:
    """Move the real part of the selected eigenvalue from its start value to `target` with `control`.

    `select`: an index into the start eigenvalues sorted by real part (descending), or a complex value
    (the nearest eigenvalue is taken). Returns a Branch of kind 'placement' whose `parameter` is
    tau = Re λ_sel, with `extra[control]` and `extra['lambda_selected']`; it ends at tau = target.
    """
    x0 = np.asarray(x0, dtype=float)
    par0 = np.asarray(par0, dtype=float)
    sel = EigenvalueSelector(system.dfdx(x0, par0), select)
    prob = _Placement(system, par0, control, None, "drag", target, sel)
    tau0 = sel.lam.real
    if tau0 == target:
        raise ValueError(f"the selected eigenvalue already has Re = target ({target!r})")
    lo, hi = sorted((tau0, float(target)))
    opts = options.replace(p_min=lo - 1e-12 * (1 + abs(lo)), p_max=hi)
    if target < tau0:
        opts = options.replace(p_min=lo, p_max=hi + 1e-12 * (1 + abs(hi)))
    y0 = np.concatenate([x0, [par0[prob.ik], tau0]])
    d = +1 if target > tau0 else -1
    return _run(prob, y0, opts, (d,), branch_id, "Re lambda")


def hold_eigenvalue(system: ODESystem, x0, par0, control, free, target: float,
                    options: ContinuationOptions, *, select=0, directions=(+1, -1),
                    branch_id: str = "hold") -> Branch:
    """Keep Re λ_sel = target while `free` moves and `control` follows: a two-parameter curve.

    Start from a point where Re λ_sel = target already (e.g. the end of `drag_eigenvalue`); `parameter`
    holds the free parameter, `extra[control]` the control along the curve.
    """
    x0 = np.asarray(x0, dtype=float)
    par0 = np.asarray(par0, dtype=float)
    sel = EigenvalueSelector(system.dfdx(x0, par0), select)
    prob = _Placement(system, par0, control, free, "hold", target, sel)
    y0 = np.concatenate([x0, [par0[prob.ik], par0[prob.ip]]])
    return _run(prob, y0, options, directions, branch_id, system.par_names[prob.ip])
