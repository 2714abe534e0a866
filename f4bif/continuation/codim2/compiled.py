"""The fold and Hopf defining systems of a `CompiledSystem` as compiled code (numba).

For a system built by `compiled_system` or `system_from_expressions` (with `compiled_steps`), G and G_y of
the minimally augmented fold system and of the standard augmented Hopf system (`fold.FoldProblem`,
`hopf.HopfProblem`), the whole corrector step of a curve (`curve.CompiledStep`, from
`compiled_system.newton_kernels`), the fold's bordered null vectors and the first Lyapunov coefficient
are single compiled calls on the system's own kernels f, [f_x f_par] and d(f_x v)/d(x, par) (d^2(f_x)/dx^2
[v, w] for the Lyapunov coefficient). The arithmetic is that of the Python problems: the second
derivatives are the system's own where it has them (`CompiledSystem.second_derivative_kernels`: exact for
`system_from_expressions`, for a `compiled_system` whose f SymPy can trace and for one given its Jacobian
`jac`; `system.second_derivatives` says which), else the same central differences of the exact Jacobian
as `common.dir_jacobians` and `lyapunov.Derivatives`; the linear systems are solved by the compiled
Gaussian elimination of `compiled_system.linalg_kernels` (equal to LAPACK's to rounding), so G and G_y
agree with the Python problems' to rounding and the curves to far below the Newton tolerance, not to the
bit. Where the second derivatives are central differences, l1 (from two differences, rounding ~eps / h^2)
differs from the Python one at about 1e-8 relative.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dgeev

from .. import curve
from ..compiled_system import CompiledSystem, linalg_kernels, newton_kernels
from ..lyapunov import H_B, H_C
from .common import H2

CODES = (curve.STEP_ACCEPTED, curve.STEP_NO_CONVERGENCE, curve.STEP_SINGULAR, curve.STEP_NONFINITE_TANGENT,
         curve.STEP_TURNED, curve.STEP_JUMPED)


def kernels(system) -> dict | None:
    """The compiled codim-2 kernels of `system` (built on first use and kept with its kernels), or None when
    it is not a `CompiledSystem` with compiled steps (the Python problems then do everything)."""
    if not isinstance(system, CompiledSystem) or not system.compiled_steps or "f" not in system.kernels:
        return None
    ks = system.kernels.get("codim2")
    if ks is None:
        dj, d2j = system.second_derivative_kernels()
        ks = _build(system.kernels["f"], system.kernels["jac_full"], dj, d2j, system.n, system.npar)
        system.kernels["codim2"] = ks
    return ks


def _build(fu, ju, dj_exact, d2j_exact, n: int, npar: int) -> dict:
    from numba import njit  # deferred: numba
    lu, lu_solve, _ = linalg_kernels()

    @njit
    def dj_fd(x, p, v, Dx, Dp):
        """d(f_x v)/d(x, par) by one central difference of the exact Jacobian along v (`common.dir_jacobians`)."""
        nv = 0.0
        nx = 0.0
        for k in range(n):
            nv += v[k] * v[k]
            nx += x[k] * x[k]
        nv = math.sqrt(nv)
        if nv == 0.0:
            Dx[:, :] = 0.0
            Dp[:, :] = 0.0
            return
        h = H2 * (1.0 + math.sqrt(nx)) / nv
        Jxp, Jpp = np.empty((n, n)), np.empty((n, npar))
        Jxm, Jpm = np.empty((n, n)), np.empty((n, npar))
        ju(x + h * v, p, Jxp, Jpp)
        ju(x - h * v, p, Jxm, Jpm)
        for i in range(n):
            for k in range(n):
                Dx[i, k] = (Jxp[i, k] - Jxm[i, k]) / (2 * h)
            for k in range(npar):
                Dp[i, k] = (Jpp[i, k] - Jpm[i, k]) / (2 * h)

    dj = dj_exact if dj_exact is not None else dj_fd

    @njit
    def par_of(y, base, ia, ib, ca, cb, k):
        p = base.copy()
        p[ia] = y[k] * ca
        p[ib] = y[k + 1] * cb
        return p

    # ---------------------------------------------------------------- fold: y = (x, p_a / ca, p_b / cb)
    @njit
    def bordered(A, b, c, v, w):
        """[[A, b], [c^T, 0]] [v; g] = e and its transpose [w; h] = e: v, w written, g returned (NaN if singular)."""
        M = np.zeros((n + 1, n + 1))
        Mt = np.zeros((n + 1, n + 1))
        for i in range(n):
            for j in range(n):
                M[i, j] = A[i, j]
                Mt[j, i] = A[i, j]
            M[i, n] = b[i]
            M[n, i] = c[i]
            Mt[n, i] = b[i]
            Mt[i, n] = c[i]
        piv = np.empty(n + 1, np.int64)
        z = np.zeros(n + 1)
        z[n] = 1.0
        zt = z.copy()
        if not lu(M, piv):
            v[:] = np.nan
            w[:] = np.nan
            return np.nan
        lu_solve(M, piv, z)
        if not lu(Mt, piv):
            w[:] = np.nan
        else:
            lu_solve(Mt, piv, zt)
            for i in range(n):
                w[i] = zt[i]
        for i in range(n):
            v[i] = z[i]
        return z[n]

    @njit
    def fold_G(y, ctx, out):
        base, ia, ib, ca, cb, b, c = ctx
        p = par_of(y, base, ia, ib, ca, cb, n)
        x = y[:n]
        fx = np.empty(n)
        fu(x, p, fx)
        A, Jp = np.empty((n, n)), np.empty((n, npar))
        ju(x, p, A, Jp)
        v, w = np.empty(n), np.empty(n)
        for i in range(n):
            out[i] = fx[i]
        out[n] = bordered(A, b, c, v, w)

    @njit
    def fold_J(y, ctx, J):
        base, ia, ib, ca, cb, b, c = ctx
        p = par_of(y, base, ia, ib, ca, cb, n)
        x = y[:n]
        A, Jp = np.empty((n, n)), np.empty((n, npar))
        ju(x, p, A, Jp)
        v, w = np.empty(n), np.empty(n)
        bordered(A, b, c, v, w)
        Dx, Dp = np.empty((n, n)), np.empty((n, npar))
        dj(x, p, v, Dx, Dp)
        for i in range(n):
            for j in range(n):
                J[i, j] = A[i, j]
            J[i, n] = Jp[i, ia] * ca
            J[i, n + 1] = Jp[i, ib] * cb
        for k in range(n):
            s = 0.0
            for i in range(n):
                s += w[i] * Dx[i, k]
            J[n, k] = -s
        sa = 0.0
        sb = 0.0
        for i in range(n):
            sa += w[i] * Dp[i, ia]
            sb += w[i] * Dp[i, ib]
        J[n, n] = -sa * ca
        J[n, n + 1] = -sb * cb

    @njit
    def fold_vectors(y, ctx, v, w, D):
        """v, w of the bordered systems at y (unscaled parameters) and D = d(f_x v)/dx; returns g."""
        base, ia, ib, ca, cb, b, c = ctx
        p = par_of(y, base, ia, ib, ca, cb, n)
        x = y[:n]
        A, Jp = np.empty((n, n)), np.empty((n, npar))
        ju(x, p, A, Jp)
        g = bordered(A, b, c, v, w)
        Dp = np.empty((n, npar))
        dj(x, p, v / math.sqrt(np.sum(v * v)), D, Dp)
        return g

    # ---------------------------------------------------------------- Hopf: y = (x, qr, qi, omega, p_a, p_b)
    @njit
    def hopf_G(y, ctx, out):
        base, ia, ib, ca, cb, cr, ci = ctx
        p = par_of(y, base, ia, ib, ca, cb, 3 * n + 1)
        x = y[:n]
        qr, qi, om = y[n:2 * n], y[2 * n:3 * n], y[3 * n]
        fx = np.empty(n)
        fu(x, p, fx)
        A, Jp = np.empty((n, n)), np.empty((n, npar))
        ju(x, p, A, Jp)
        for i in range(n):
            out[i] = fx[i]
            sr = 0.0
            si = 0.0
            for j in range(n):
                sr += A[i, j] * qr[j]
                si += A[i, j] * qi[j]
            out[n + i] = sr + om * qi[i]
            out[2 * n + i] = si - om * qr[i]
        s1 = 0.0
        s2 = 0.0
        for i in range(n):
            s1 += cr[i] * qr[i] + ci[i] * qi[i]
            s2 += cr[i] * qi[i] - ci[i] * qr[i]
        out[3 * n] = s1 - 1.0
        out[3 * n + 1] = s2

    @njit
    def hopf_J(y, ctx, J):
        base, ia, ib, ca, cb, cr, ci = ctx
        p = par_of(y, base, ia, ib, ca, cb, 3 * n + 1)
        x = y[:n]
        qr, qi, om = y[n:2 * n], y[2 * n:3 * n], y[3 * n]
        A, Jp = np.empty((n, n)), np.empty((n, npar))
        ju(x, p, A, Jp)
        Dxr, Dpr = np.empty((n, n)), np.empty((n, npar))
        Dxi, Dpi = np.empty((n, n)), np.empty((n, npar))
        dj(x, p, qr.copy(), Dxr, Dpr)
        dj(x, p, qi.copy(), Dxi, Dpi)
        J[:3 * n + 2, :] = 0.0          # the rows of G_y only (J may be the bordered matrix)
        a, b = 3 * n + 1, 3 * n + 2
        for i in range(n):
            r1, r2 = n + i, 2 * n + i
            for j in range(n):
                J[i, j] = A[i, j]
                J[r1, j] = Dxr[i, j]
                J[r1, n + j] = A[i, j]
                J[r2, j] = Dxi[i, j]
                J[r2, 2 * n + j] = A[i, j]
            J[r1, 2 * n + i] = om
            J[r2, n + i] = -om
            J[r1, 3 * n] = qi[i]
            J[r2, 3 * n] = -qr[i]
            J[i, a] = Jp[i, ia] * ca
            J[i, b] = Jp[i, ib] * cb
            J[r1, a] = Dpr[i, ia] * ca
            J[r1, b] = Dpr[i, ib] * cb
            J[r2, a] = Dpi[i, ia] * ca
            J[r2, b] = Dpi[i, ib] * cb
            J[3 * n, n + i] = cr[i]
            J[3 * n, 2 * n + i] = ci[i]
            J[3 * n + 1, n + i] = -ci[i]
            J[3 * n + 1, 2 * n + i] = cr[i]

    # ---------------------------------------------------------------- first Lyapunov coefficient
    @njit
    def jx(x, p):
        A, Jp = np.empty((n, n)), np.empty((n, npar))
        ju(x, p, A, Jp)
        return A

    @njit
    def dj_l1_fd(x, p, v):
        """d(f_x v)/dx along a real direction by a central difference (`lyapunov.Derivatives._dj`)."""
        h = H_B / math.sqrt(np.sum(v * v))
        return (jx(x + h * v, p) - jx(x - h * v, p)) / (2 * h)

    @njit
    def d2j_l1_fd(x, p, v, w):
        """d^2(f_x)/dx^2 [v, w] along real directions by central differences (`lyapunov.Derivatives._d2j`)."""
        hv = H_C / math.sqrt(np.sum(v * v))
        hw = H_C / math.sqrt(np.sum(w * w))
        return (jx(x + hv * v + hw * w, p) - jx(x + hv * v - hw * w, p) - jx(x - hv * v + hw * w, p)
                + jx(x - hv * v - hw * w, p)) / (4 * hv * hw)

    if dj_exact is not None:
        @njit
        def dj_l1(x, p, v):
            Dx, Dp = np.empty((n, n)), np.empty((n, npar))
            dj_exact(x, p, v, Dx, Dp)
            return Dx
    else:
        dj_l1 = dj_l1_fd
    if d2j_exact is not None:
        @njit
        def d2j_l1(x, p, v, w):
            D = np.empty((n, n))
            d2j_exact(x, p, v, w, D)
            return D
    else:
        d2j_l1 = d2j_l1_fd

    @njit
    def matvec(D, u):
        out = np.zeros(n, np.complex128)
        for i in range(n):
            for j in range(n):
                out[i] += D[i, j] * u[j]
        return out

    @njit
    def form_B(x, p, u, v):
        out = np.zeros(n, np.complex128)
        if np.any(v.real != 0):
            out += matvec(dj_l1(x, p, np.ascontiguousarray(v.real)), u)
        if np.any(v.imag != 0):
            out += 1j * matvec(dj_l1(x, p, np.ascontiguousarray(v.imag)), u)
        return out

    @njit
    def form_C(x, p, u, v, w):
        out = np.zeros(n, np.complex128)
        for sv in range(2):
            ev = np.ascontiguousarray(v.real if sv == 0 else v.imag)
            if not np.any(ev != 0):
                continue
            for sw in range(2):
                ew = np.ascontiguousarray(w.real if sw == 0 else w.imag)
                if not np.any(ew != 0):
                    continue
                cf = (1.0 + 0j if sv == 0 else 1j) * (1.0 + 0j if sw == 0 else 1j)
                out += cf * matvec(d2j_l1(x, p, ev, ew), u)
        return out

    @njit
    def vdot(a, b):
        s = 0j
        for i in range(a.shape[0]):
            s += np.conj(a[i]) * b[i]
        return s

    @njit
    def first_lyapunov(x, p, om):
        """`lyapunov.first_lyapunov` (|q| = 1, p^H q = 1)."""
        A = jx(x, p)
        Ac = A.astype(np.complex128)
        w, V = np.linalg.eig(Ac)
        k = np.argmin(np.abs(w - 1j * om))
        q = V[:, k] / math.sqrt(np.sum(np.abs(V[:, k]) ** 2))
        wl, U = np.linalg.eig(np.ascontiguousarray(Ac.T))
        kl = np.argmin(np.abs(wl + 1j * om))
        pv = U[:, kl].copy()
        pv = pv / np.conj(vdot(pv, q))
        qb = np.conj(q)
        a = np.linalg.solve(Ac, form_B(x, p, q, qb))
        M = -Ac
        for i in range(n):
            M[i, i] += 2j * om
        b = np.linalg.solve(M, form_B(x, p, q, q))
        c = vdot(pv, form_C(x, p, q, q, qb)) - 2 * vdot(pv, form_B(x, p, q, a)) + vdot(pv, form_B(x, p, qb, b))
        return c.real / (2 * om)

    fold_step, fold_run = newton_kernels(fold_G, fold_J, n + 1, CODES)
    hopf_step, hopf_run = newton_kernels(hopf_G, hopf_J, 3 * n + 2, CODES)
    return dict(fold_G=fold_G, fold_J=fold_J, fold_step=fold_step, fold_vectors=fold_vectors, hopf_G=hopf_G,
                hopf_J=hopf_J, hopf_step=hopf_step, first_lyapunov=first_lyapunov)


def functions(prob, ks: dict):
    """(G, jac) of the fold or Hopf problem `prob` (unscaled) as compiled calls; the borders read from `prob`
    at each call (they are refreshed along the curve)."""
    G_k, J_k = (ks["fold_G"], ks["fold_J"]) if prob.kind == "LP curve" else (ks["hopf_G"], ks["hopf_J"])
    m = prob.y0.size - 1

    def G(y):
        out = np.empty(m)
        G_k(np.ascontiguousarray(y, dtype=float), context(prob, 1.0, 1.0), out)
        return out

    def jac(y):
        J = np.empty((m, m + 1))
        J_k(np.ascontiguousarray(y, dtype=float), context(prob, 1.0, 1.0), J)
        return J
    return G, jac


def eigenvalues(prob, y) -> np.ndarray:
    """The eigenvalues of f_x at the point y of `prob`'s curve (complex): LAPACK's dgeev, as
    np.linalg.eigvals, called without its wrapper's checks (which cost more than dgeev itself here)."""
    A = prob.system.dfdx(prob.x(y), prob.par(y))
    wr, wi, _, _, info = dgeev(A, compute_vl=0, compute_vr=0)
    if info != 0:
        return np.linalg.eigvals(A)          # raises LinAlgError as np.linalg.eigvals does
    return wr + 1j * wi


def context(prob, ca: float, cb: float) -> tuple:
    """The fixed data of the compiled G and G_y of `prob`, the parameters traced divided by (ca, cb)."""
    if prob.kind == "LP curve":
        b, c = np.ascontiguousarray(prob.b, dtype=float), np.ascontiguousarray(prob.c, dtype=float)
    else:
        b, c = np.ascontiguousarray(prob.c.real, dtype=float), np.ascontiguousarray(prob.c.imag, dtype=float)
    return np.ascontiguousarray(prob.par0, dtype=float), int(prob.ia), int(prob.ib), float(ca), float(cb), b, c


def step(prob, ks: dict, ca: float, cb: float):
    """The corrector step (`curve.CompiledStep`) of the curve of `prob` traced in (x, ..., p_a / ca, p_b / cb)."""
    step_k = ks["fold_step"] if prob.kind == "LP curve" else ks["hopf_step"]
    m1 = prob.y0.size

    def one(y, t, J, ds, tol, max_iter, chord, cos_max):
        y_out, t_out, J_out = np.empty(m1), np.empty(m1), np.empty((m1 - 1, m1))
        code, it, res = step_k(np.ascontiguousarray(y, dtype=float), np.ascontiguousarray(t, dtype=float),
                               np.ascontiguousarray(J, dtype=float), ds, tol, max_iter, chord, curve.CHORD_RATE,
                               cos_max, context(prob, ca, cb), y_out, t_out, J_out)
        return code, y_out, t_out, J_out, it, res
    return one
