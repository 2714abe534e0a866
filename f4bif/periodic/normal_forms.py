"""Normal-form coefficients of the fold (LPC), flip (PD) and Neimark-Sacker (NS) bifurcations of a periodic
orbit, through the Poincare map with exact derivatives.

The coefficients are those of the periodic normal forms on the centre manifold of the orbit u (period T),
x = u(tau) + xi v(tau) + ..., as MatCont reports them:

    LPC:  dtau/dt = 1 - xi + a xi^2,        dxi/dt = b xi^2,             v' = A v + f(u), v periodic
    PD:   dtau/dt = 1 + a xi^2,             dxi/dt = c xi^3,             v' = A v, v(T) = -v(0)
    NS:   dtau/dt = 1 + a |xi|^2,           dxi/dt = i theta / T xi + d xi |xi|^2,
                                                                          v' = A v - i theta / T v, v(T) = v(0)

(A = f_x(u(t)), tau in [0, T]), with v normalised by int_0^T <v, v> dt = 1 for PD and NS (the LPC's v is
fixed by its equation, up to multiples of f(u), which do not change b). PD: c < 0 supercritical (a stable
period-2 orbit beside the unstable orbit), c > 0 subcritical. NS: Re d < 0 supercritical (a stable torus),
Re d > 0 subcritical. Only the sign of c and Re d is independent of the normalisation of v.

How they are computed: the Poincare map P on the hyperplane through u(0) normal to f(u(0)) (coordinates y
in an orthonormal basis Q of that hyperplane) has a fixed point with the critical multiplier; its
normal-form coefficients follow from the multilinear forms of P (Kuznetsov's formulas for maps, |q| = 1,
p^H q = 1, S = DP):

    fold:  b_map = 1/2 <p, B(q, q)>
    flip:  c_map = 1/6 <p, C(q, q, q)> + 1/2 <p, B(q, (I - S)^-1 B(q, q))>
    NS:    d_map = 1/2 e^{-i theta} <p, C(q, q, qb) + 2 B(q, (I - S)^-1 B(q, qb))
                                        + B(qb, (e^{2 i theta} I - S)^-1 B(q, q))>

and one return of the periodic normal form gives the relation (k: Q^T v(0) = k q)

    b = b_map k / T,   c = -c_map k^2 / T,   Re d = Re(d_map) |k|^2 / T.

The multilinear forms of P along a direction a come from the third-order jet of the flow, x(t) = u(t) +
e x1 + e^2 x2 + e^3 x3 with x(0) = u(0) + e a:

    x1' = A x1,   x2' = A x2 + 1/2 f_xx[x1, x1],   x3' = A x3 + f_xx[x1, x2] + 1/6 f_xxx[x1, x1, x1],

solved on the located orbit's collocation mesh (each level's linear collocation equations, interval by
interval: the orbit's own scheme) or, as an independent check, integrated with the orbit (DOP853, JET_RTOL;
some hundred times slower), and of the return time T + e t1 + e^2 t2 + e^3 t3 to the hyperplane
(solved order by order); mixed forms by polarisation of the jets along sums of directions. f_xx and
f_xxx along x1 come from five exact Jacobians (the system's own, or the complex step on f) at
u + j h x1, j = -2..2, h = H_JET / max|x1| (an absolute step: V in m/s would make a relative one far too
coarse for the angles), by fourth-order stencils: rounding leaves about 1e-12 (f_xx) and 1e-8 (f_xxx) of
the Jacobian's size. On the F-4 (natural cubic splines: f_xxx jumps at the table knots) the wing-rock
torus point's Re d is -0.07716, -0.08231, -0.08533, -0.08629, -0.086277, -0.0862765 for H_JET = 1e-2,
3e-3, 1e-3, 3e-4, 1e-4, 1e-5: converged to about 1e-5 at the default 1e-4 (on some orbits of its
torus curve it is not: the F-4 is not three times differentiable everywhere, docs/api.md). The monodromy
matrix, and the Gram matrix int Phi^T Phi dt of the normalisation, come from the first-order variational
equations on the same orbit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from f4bif.continuation.system import ODESystem
from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.collocation import Collocation, Mesh, reference_basis
from f4bif.periodic.switching import _located_orbit

H_JET = 1e-4           # stencil step along x1 / max|x1| (absolute: see the module docstring)
RTOL = 1e-11           # integration tolerances of the orbit and its monodromy matrix
ATOL = 1e-13
JET_RTOL = 1e-9        # of the integrated jets: the stencil's rounding (1e-8 of f_xxx) is noise to DOP853
JET_ATOL = 1e-11
CRITICAL = {"LPC": 1.0, "PD": -1.0}
JORDAN_MIN = 1e-9      # LPC: the Jordan chain's coupling n^T M Q q, relative to |M|, below which b is undefined


@dataclass
class CycleNormalForm:
    """The normal-form coefficient of a bifurcation of a periodic orbit (see the module docstring)."""

    kind: str                   # 'LPC', 'PD' or 'NS'
    coefficient: float          # b (LPC), c (PD), Re d (NS)
    map_coefficient: complex    # b_map, c_map, d_map of the Poincare map (|q| = 1)
    multiplier: complex         # the critical multiplier of the Poincare map
    period: float
    d: complex | None = None    # NS: the complex d

    @property
    def criticality(self) -> str:
        """'supercritical' (PD: c < 0, NS: Re d < 0), 'subcritical', or '' (LPC, or a zero coefficient)."""
        if self.kind == "LPC" or self.coefficient == 0.0 or not np.isfinite(self.coefficient):
            return ""
        return "supercritical" if self.coefficient < 0 else "subcritical"

    def as_data(self) -> dict:
        """The entries stored on a special point (`data['normal_form']`, `data['criticality']`)."""
        out = {"normal_form": float(self.coefficient)}
        if self.criticality:
            out["criticality"] = self.criticality
        return out


class _Flow:
    """The orbit's flow with its variational equations (batched exact Jacobians)."""

    def __init__(self, system: ODESystem, par, rhs: BatchedRHS | None = None):
        self.rhs = BatchedRHS(system) if rhs is None else rhs
        self.par = np.asarray(par, float)
        self.n = system.n

    def f(self, x):
        return self.rhs.f(np.asarray(x, float)[None, :], self.par)[0]

    def jac(self, X):
        return self.rhs.jac_x(np.asarray(X, float), self.par)

    def stencil(self, x, V):
        """A (n, n) at x and, per row v of V (k, n): d/de and d^2/de^2 of f_x(x + e v) at e = 0 (k, n, n)."""
        k = V.shape[0]
        scale = np.max(np.abs(V), axis=1)
        scale[scale == 0.0] = 1.0
        h = H_JET / scale                                                  # (k,)
        offs = np.array([1.0, -1.0, 2.0, -2.0])
        X = np.concatenate([x[None, :], (x[None, None, :] + offs[None, :, None] * (h[:, None, None] * V[:, None, :]))
                            .reshape(-1, self.n)])
        J = self.jac(X)
        A = J[0]
        Jk = J[1:].reshape(k, 4, self.n, self.n)
        hp = h[:, None, None]
        D1 = (8.0 * (Jk[:, 0] - Jk[:, 1]) - (Jk[:, 2] - Jk[:, 3])) / (12.0 * hp)
        D2 = (16.0 * (Jk[:, 0] + Jk[:, 1]) - (Jk[:, 2] + Jk[:, 3]) - 30.0 * A[None]) / (12.0 * hp * hp)
        return A, D1, D2

    def monodromy(self, u0, T):
        """(u(T), M, G): the end of the orbit, the monodromy matrix, int_0^T Phi^T Phi dt."""
        n = self.n

        def fun(t, y):
            x = y[:n]
            Phi = y[n:n + n * n].reshape(n, n)
            A = self.jac(x[None, :])[0]
            return np.concatenate([self.f(x), (A @ Phi).ravel(), (Phi.T @ Phi).ravel()])

        y0 = np.concatenate([u0, np.eye(n).ravel(), np.zeros(n * n)])
        sol = solve_ivp(fun, (0.0, T), y0, method="DOP853", rtol=RTOL, atol=ATOL)
        if not sol.success:
            raise RuntimeError(f"the orbit's variational equations could not be integrated ({sol.message})")
        y = sol.y[:, -1]
        return y[:n], y[n:n + n * n].reshape(n, n), y[n + n * n:].reshape(n, n)

    def jets(self, u0, T, dirs):
        """(u(T), X (k, 3, n)): the three jet coefficients x1, x2, x3 at T of the k directions `dirs`."""
        n = self.n
        dirs = np.atleast_2d(np.asarray(dirs, float))
        k = dirs.shape[0]

        def fun(t, y):
            x = y[:n]
            Xj = y[n:].reshape(k, 3, n)
            A, D1, D2 = self.stencil(x, Xj[:, 0])
            x1, x2, x3 = Xj[:, 0], Xj[:, 1], Xj[:, 2]
            d1 = x1 @ A.T
            d2 = x2 @ A.T + 0.5 * np.einsum("kij,kj->ki", D1, x1)
            d3 = x3 @ A.T + np.einsum("kij,kj->ki", D1, x2) + np.einsum("kij,kj->ki", D2, x1) / 6.0
            return np.concatenate([self.f(x), np.stack([d1, d2, d3], axis=1).ravel()])

        X0 = np.zeros((k, 3, n))
        X0[:, 0] = dirs
        sol = solve_ivp(fun, (0.0, T), np.concatenate([u0, X0.ravel()]), method="DOP853", rtol=JET_RTOL,
                        atol=JET_ATOL)
        if not sol.success:
            raise RuntimeError(f"the orbit's jets could not be integrated ({sol.message})")
        y = sol.y[:, -1]
        return y[:n], y[n:].reshape(k, 3, n)


class _CollocationFlow(_Flow):
    """The same jets on the collocation discretisation of a located orbit (node values U on `mesh`, u' =
    T f(u) in normalised time): each level x1, x2, x3 solves its linear collocation equations interval by
    interval from the one before (the orbit's own scheme, superconvergent at the mesh points), with all
    exact Jacobians of a level in one batched call."""

    def __init__(self, system: ODESystem, par, mesh: Mesh, U, T, rhs: BatchedRHS | None = None):
        super().__init__(system, par, rhs)
        self.mesh, self.U, self.T = mesh, np.asarray(U, float), float(T)
        _, self.w, self.L, self.D, _, _ = reference_basis(mesh.ncol)
        n, m, N = self.n, mesh.ncol, mesh.ntst
        nodes = mesh.interval_nodes(self.U)                                   # (N, m+1, n)
        self.Xc = np.einsum("ck,jkn->jcn", self.L, nodes)                     # (N, m, n)
        A = self.jac(self.Xc.reshape(-1, n)).reshape(N, m, n, n)
        self.Ac = A
        h = mesh.h
        eye = np.eye(n)
        blk = (self.D[None, :, :, None, None] / h[:, None, None, None, None]) * eye \
            - self.T * self.L[None, :, :, None, None] * A[:, :, None, :, :]          # (N, m, m+1, n, n)
        self.Mj = np.transpose(blk[:, :, 1:], (0, 1, 3, 2, 4)).reshape(N, m * n, m * n)
        R0 = blk[:, :, 0].reshape(N, m * n, n)
        self.K = np.linalg.solve(self.Mj, -R0)                                  # (N, m n, n)
        # the fundamental matrix at the nodes and collocation points
        Phi = np.empty((N, m + 1, n, n))
        Y0 = eye
        for j in range(N):
            Phi[j, 0] = Y0
            Phi[j, 1:] = (self.K[j] @ Y0).reshape(m, n, n)
            Y0 = Phi[j, m]
        self.Phi_nodes = Phi
        self.Phi_c = np.einsum("ck,jkab->jcab", self.L, Phi)

    def _solve(self, g):
        """Node values (N, m+1, k, n) of x' = T (A x + g), x(0) = 0, g (N, m, k, n) at the collocation points."""
        N, m, k, n = g.shape
        rhs = self.T * g.transpose(0, 1, 3, 2).reshape(N, m * n, k)
        F = np.linalg.solve(self.Mj, rhs)                                       # (N, m n, k)
        out = np.empty((N, m + 1, k, n))
        Y0 = np.zeros((n, k))
        for j in range(N):
            out[j, 0] = Y0.T
            Y = (self.K[j] @ Y0 + F[j]).reshape(m, n, k)
            out[j, 1:] = Y.transpose(0, 2, 1)
            Y0 = Y[-1]
        return out

    def monodromy(self, u0, T):
        N, m = self.mesh.ntst, self.mesh.ncol
        Pc = self.Phi_c
        wts = (self.mesh.h[:, None] * self.w[None, :]) * self.T                # (N, m)
        G = np.einsum("jc,jcab,jcad->bd", wts, Pc, Pc)
        return self.U[-1], self.Phi_nodes[N - 1, m].copy(), G

    def jets(self, u0, T, dirs):
        dirs = np.atleast_2d(np.asarray(dirs, float))
        k, n = dirs.shape
        N, m = self.mesh.ntst, self.mesh.ncol
        x1c = np.einsum("jcab,kb->jcka", self.Phi_c, dirs)                    # (N, m, k, n)
        x1n = np.einsum("jcab,kb->jcka", self.Phi_nodes, dirs)
        # d/de and d^2/de^2 of f_x(u + e x1) at every collocation point and direction: one batched call
        X = self.Xc.reshape(-1, n)
        V = x1c.reshape(-1, k, n).transpose(1, 0, 2).reshape(-1, n)            # (k M, n)
        base = np.repeat(X[None], k, axis=0).reshape(-1, n)
        scale = np.max(np.abs(V), axis=1)
        scale[scale == 0.0] = 1.0
        hs = H_JET / scale                                                     # (k M,)
        offs = np.array([1.0, -1.0, 2.0, -2.0])
        pts = base[:, None, :] + offs[None, :, None] * (hs[:, None, None] * V[:, None, :])
        J = self.jac(pts.reshape(-1, n)).reshape(-1, 4, n, n)
        A0 = np.repeat(self.Ac.reshape(1, -1, n, n), k, axis=0).reshape(-1, n, n)
        hp = hs[:, None, None]
        D1 = (8.0 * (J[:, 0] - J[:, 1]) - (J[:, 2] - J[:, 3])) / (12.0 * hp)
        D2 = (16.0 * (J[:, 0] + J[:, 1]) - (J[:, 2] + J[:, 3]) - 30.0 * A0) / (12.0 * hp * hp)
        shape = lambda a: a.reshape(k, N, m, n).transpose(1, 2, 0, 3)           # -> (N, m, k, n)
        g2 = shape(0.5 * np.einsum("pij,pj->pi", D1, V))
        x2n = self._solve(g2)
        x2c = np.einsum("ck,jkqn->jcqn", self.L, x2n)
        V2 = x2c.transpose(2, 0, 1, 3).reshape(-1, n)
        g3 = shape(np.einsum("pij,pj->pi", D1, V2) + np.einsum("pij,pj->pi", D2, V) / 6.0)
        x3n = self._solve(g3)
        X = np.stack([x1n[N - 1, m], x2n[N - 1, m], x3n[N - 1, m]], axis=1)   # (k, 3, n)
        return self.U[-1], X


class _Section:
    """The Poincare map of the orbit through u0 on the hyperplane normal to f(u0), by jets."""

    def __init__(self, flow: _Flow, u0, T):
        self.flow, self.u0, self.T = flow, np.asarray(u0, float), float(T)
        self.f0 = flow.f(self.u0)
        nf = float(np.linalg.norm(self.f0))
        if not nf > 0:
            raise ValueError("the vector field vanishes at the orbit's first point")
        self.nhat = self.f0 / nf
        # orthonormal basis of the hyperplane: the last n - 1 columns of a Householder-completed basis
        Qf, _ = np.linalg.qr(np.column_stack([self.nhat, np.eye(flow.n)]))
        self.Q = Qf[:, 1:flow.n]
        self.uT, self.M, self.G = flow.monodromy(self.u0, self.T)
        self.S = self.Q.T @ self.M @ self.Q       # DP (the projection along nhat is orthogonal)

    def jets(self, dirs):
        """(P1, P2, P3) (k, n-1) each: the map's jet coefficients along the section directions `dirs`
        (k, n-1): P(e a) = P1 e + P2 e^2 + P3 e^3 + O(e^4) (P1 = S a, P2 = B(a,a)/2, P3 = C(a,a,a)/6)."""
        dirs = np.atleast_2d(np.asarray(dirs, float))
        full = dirs @ self.Q.T
        x0, X = self.flow.jets(self.u0, self.T, full)
        nh = self.nhat
        F0 = self.flow.f(x0)
        A, D1, _ = self.flow.stencil(x0, np.vstack([X[:, 0], F0[None, :]]))
        Df = D1[-1]                                   # d/de f_x(x0 + e F0)
        G0 = A @ F0
        H = Df @ F0 + A @ G0
        fn = float(F0 @ nh)
        out = []
        for j in range(dirs.shape[0]):
            x1, x2, x3 = X[j]
            Dj = D1[j]
            d1 = -float(x1 @ nh) / fn
            Y1 = x1 + d1 * F0
            F1 = A @ x1
            Y2 = x2 + d1 * F1 + 0.5 * d1 * d1 * G0
            d2 = -float(Y2 @ nh) / fn
            Y2 = Y2 + d2 * F0
            F2 = A @ x2 + 0.5 * (Dj @ x1)
            G1 = Dj @ F0 + A @ F1
            Y3 = x3 + d2 * F1 + d1 * F2 + d1 * d2 * G0 + 0.5 * d1 * d1 * G1 + d1 ** 3 * H / 6.0
            d3 = -float(Y3 @ nh) / fn
            Y3 = Y3 + d3 * F0
            out.append([self.Q.T @ Y1, self.Q.T @ Y2, self.Q.T @ Y3])
        out = np.asarray(out)
        return out[:, 0], out[:, 1], out[:, 2]

    def bilinear(self, pairs, single: dict) -> list:
        """B(a, b) of the map for real unit-scaled pairs (a, b), by polarisation: P2[a+b] - P2[a] - P2[b]
        (`single`: P2 of the directions already integrated, keyed by their bytes; updated)."""
        dirs, keys = [a + b for a, b in pairs], []
        for a, b in pairs:
            for v in (a, b):
                key = v.tobytes()
                if key not in single and key not in keys:
                    keys.append(key)
                    dirs.append(v)
        _, P2, _ = self.jets(np.array(dirs))
        k = len(pairs)
        for key, val in zip(keys, P2[k:]):
            single[key] = val
        return [P2[i] - single[a.tobytes()] - single[b.tobytes()] for i, (a, b) in enumerate(pairs)]


def _eig(S, target):
    """(lambda, q, p): S q = lambda q (lambda nearest `target`), |q| = 1, S^T p = conj(lambda) p, p^H q = 1."""
    w, V = np.linalg.eig(S)
    i = int(np.argmin(np.abs(w - target)))
    q = V[:, i] / np.linalg.norm(V[:, i])
    wl, U = np.linalg.eig(S.T)
    j = int(np.argmin(np.abs(wl - np.conj(w[i]))))
    p = U[:, j]
    p = p / np.conj(np.vdot(p, q))
    return w[i], q, p


def _scaled_bilinear(sec: _Section, pairs, single):
    """B(a, b) for real pairs of any size: polarisation on unit vectors, scaled back."""
    unit, scale = [], []
    for a, b in pairs:
        na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
        if na == 0.0 or nb == 0.0:
            unit.append(None)
            scale.append(0.0)
            continue
        unit.append((a / na, b / nb))
        scale.append(na * nb)
    todo = [u for u in unit if u is not None]
    vals = iter(sec.bilinear(todo, single)) if todo else iter(())
    m = sec.S.shape[0]
    return [np.zeros(m) if u is None else s * next(vals) for u, s in zip(unit, scale)]


def cycle_normal_form(system: ODESystem, orbit, period: float, par, kind: str, *, mesh: Mesh | None = None,
                      theta: float | None = None, rhs: BatchedRHS | None = None) -> CycleNormalForm:
    """The normal-form coefficient of an LPC, PD or NS point of the orbit of period `period` at the
    parameters `par` (see the module docstring). With `mesh`: `orbit` holds the node values of a located
    collocation orbit on that mesh, and the jets are solved on it; without: `orbit` is the orbit's state
    at t = 0 (or its node values, of which the first is used), and the orbit and its jets are integrated
    (DOP853, RTOL) -- slower, an independent check. `theta` (NS): the angle of the multiplier pair
    (default: the non-real multiplier nearest the unit circle)."""
    if kind not in ("LPC", "PD", "NS"):
        raise ValueError(f"unknown bifurcation kind {kind!r} (LPC, PD or NS)")
    T = float(period)
    U = np.asarray(orbit, float)
    if mesh is not None:
        flow = _CollocationFlow(system, par, mesh, U, T, rhs)
        u0 = U[0]
    else:
        flow = _Flow(system, par, rhs)
        u0 = U[0] if U.ndim == 2 else U
    sec = _Section(flow, u0, T)
    S = sec.S
    m = S.shape[0]
    if kind == "NS":
        if theta is None:
            w = np.linalg.eigvals(S)
            cand = w[np.abs(w.imag) > 1e-8]
            if cand.size == 0:
                raise ValueError("no non-real multiplier: not an NS point")
            target = cand[int(np.argmin(np.abs(np.abs(cand) - 1.0)))]
        else:
            target = np.exp(1j * float(theta))
        target = complex(target.real, abs(target.imag))
    else:
        target = CRITICAL[kind]
    lam, q, p = _eig(S, target)
    if kind in ("LPC", "PD"):
        q = np.real(q * np.exp(-1j * np.angle(q[int(np.argmax(np.abs(q)))])))
        q = q / np.linalg.norm(q)
        p = np.real(p) / float(np.real(p) @ q)
        lam = float(np.real(lam))
    if kind == "LPC":
        _, P2, _ = sec.jets(q[None, :])
        b_map = float(p @ P2[0])
        chain = float(sec.nhat @ sec.M @ sec.Q @ q)
        if not abs(chain) > JORDAN_MIN * float(np.linalg.norm(sec.M)):
            raise ValueError("the multiplier 1 has two eigenvectors (the period does not vary along the family "
                             "at this fold): b is not defined")
        k = -T * float(np.linalg.norm(sec.f0)) / chain
        return CycleNormalForm("LPC", b_map * k / T, b_map, lam, T)
    # the critical eigenvector of the monodromy matrix, normalised by int_0^T |Phi e|^2 dt = 1
    wM, VM = np.linalg.eig(sec.M)
    e = VM[:, int(np.argmin(np.abs(wM - lam)))]
    e = e / np.sqrt(float(np.real(np.vdot(e, sec.G @ e))))
    kq = np.vdot(q, sec.Q.T @ e)                      # Q^T v(0) = k q
    single: dict = {}
    if kind == "PD":
        _, P2, P3 = sec.jets(q[None, :])
        single[q.tobytes()] = P2[0]
        Bqq = 2.0 * P2[0]
        Cqqq = 6.0 * P3[0]
        w = np.linalg.solve(np.eye(m) - S, Bqq)
        (Bqw,) = _scaled_bilinear(sec, [(q, w)], single)
        c_map = float(p @ Cqqq / 6.0 + 0.5 * (p @ Bqw))
        return CycleNormalForm("PD", -c_map * float(np.real(kq)) ** 2 / T, c_map, lam, T)
    # NS: q = r + i s
    r, s = q.real.copy(), q.imag.copy()
    _, P2, P3 = sec.jets(np.array([r, s, r + s, r - s]))
    single[r.tobytes()], single[s.tobytes()] = P2[0], P2[1]
    Brr, Bss, Brs = 2 * P2[0], 2 * P2[1], P2[2] - P2[0] - P2[1]
    Crrr, Csss = 6 * P3[0], 6 * P3[1]
    Crrs = P3[2] - P3[3] - 2 * P3[1]
    Crss = P3[2] + P3[3] - 2 * P3[0]
    Bqqb = Brr + Bss
    Bqq = Brr - Bss + 2j * Brs
    Cqqqb = Crrr + Crss + 1j * (Crrs + Csss)
    w1 = np.linalg.solve(np.eye(m) - S, Bqqb).real
    w2 = np.linalg.solve(lam * lam * np.eye(m) - S, Bqq)
    B_rw1, B_sw1, B_rw2r, B_rw2i, B_sw2r, B_sw2i = _scaled_bilinear(
        sec, [(r, w1), (s, w1), (r, w2.real), (r, w2.imag), (s, w2.real), (s, w2.imag)], single)
    Bq_w1 = B_rw1 + 1j * B_sw1
    Bqb_w2 = B_rw2r + B_sw2i + 1j * (B_rw2i - B_sw2r)
    c1 = 0.5 * np.vdot(p, Cqqqb + 2 * Bq_w1 + Bqb_w2)
    d_map = complex(np.exp(-1j * np.angle(lam)) * c1)
    k2 = float(abs(kq) ** 2)
    return CycleNormalForm("NS", d_map.real * k2 / T, d_map, complex(lam), T, d=complex(d_map * k2 / T))


def point_normal_form(system: ODESystem, sp, *, integrate: bool = False,
                      rhs: BatchedRHS | None = None) -> CycleNormalForm:
    """The normal form at a located LPC, PD or NS point of `continue_periodic` (or a point of a curve of
    cycle bifurcations: its `data['curve']` names the kind), on its collocation orbit (`integrate`: on
    the orbit integrated from its first point instead)."""
    kind = sp.type.value
    curve = sp.data.get("curve")
    if kind not in ("LPC", "PD", "NS") and curve is not None:
        kind = str(curve).split()[0]
    if kind not in ("LPC", "PD", "NS"):
        raise ValueError(f"a normal form of an LPC, PD or NS point, not {sp.type.value}")
    if "profile" not in sp.data or "par" not in sp.data:
        raise ValueError(f"the {sp.type.value} point has no orbit (bracketed, not located)")
    mesh, U, T, par = _located_orbit(sp, ("profile", "mesh", "period", "par"))
    return cycle_normal_form(system, U, T, par, kind, mesh=None if integrate else mesh, rhs=rhs,
                             theta=sp.data.get("ns_angle"))


def orbit_residual(system: ODESystem, sp) -> float:
    """max |collocation residual| of the stored orbit of a located point of `continue_periodic` under
    `system` (the periodicity and collocation equations; e.g. to check that an orbit read from a result
    file still solves a model whose tables may have changed since)."""
    mesh, U, T, par = _located_orbit(sp, ("profile", "mesh", "period", "par"))
    col = Collocation(BatchedRHS(system), mesh, 0)
    r = col.residual(col.join(U, T, par[0]), par, U)
    return float(np.max(np.abs(r)))
