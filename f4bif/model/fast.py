"""Compiled right-hand side of the aircraft model: equations (3.1a-h), the tables and the exact Jacobians.

The same piecewise polynomials as the numpy path (`AeroModel.piecewise`) and the same sequence of
operations as `equations.loads` / `equations.f`, written as scalar code and compiled by numba for float64
and complex128, so the complex step stays exact. One compiled call evaluates f on a batch of states, or
the n (+ chosen control) complex-step columns of the Jacobian at every state of a batch.

Out-of-range input is only flagged by the kernels (nothing is computed then); `CompiledModel` hands such
input to the numpy reference path, which raises `OutOfTableRange` with the variable and the value exactly
as that path does.
"""

from __future__ import annotations

import numpy as np

try:
    from numba import njit
except ImportError:          # pragma: no cover - numba is a dependency; the numpy path still works
    njit = None

from .tables import COEFFICIENTS, TABLE_2D

H = 1e-30
ONE_D = tuple(n for n in COEFFICIENTS if n != TABLE_2D)
_T = {name: k for k, name in enumerate(ONE_D)}
# parameter vector layout (prm)
(P_MASS, P_IXX, P_IYY, P_IZZ, P_IXZ, P_S, P_B, P_C, P_RHO, P_G, P_NX, P_NZ,
 P_KR, P_TAUW, P_TAUA, P_SAS) = range(16)

AVAILABLE = njit is not None

# packed layout of the integer array `iv` (the float array `fv` holds prm, held, rng, then the tables)
I_IA, I_IB, I_IMAP, I_OMAP, I_NG, I_M1, I_KMAX, I_NXS, I_NXT, I_KS, I_KT, I_OBP, I_OCOEF, I_OXS, I_OXT, \
    I_OCC, I_NBP = 0, 1, 2, 10, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30
F_PRM, F_HELD, F_RNG, F_TABLES = 0, 16, 24, 28

if AVAILABLE:
    import math

    from numba import types
    from numba.extending import overload

    def sincos(z):
        """(sin z, cos z); compiled for float64 and complex128 below."""
        return np.sin(z), np.cos(z)

    def tangent(z, s, c):
        """tan z, given s = sin z and c = cos z; compiled for float64 and complex128 below."""
        return np.tan(z)

    @njit(cache=True)
    def _sinh_cosh(b):
        if abs(b) < 1e-5:                     # series, exact to rounding (next terms b^5/120, b^4/24)
            b2 = b * b
            return b * (1.0 + b2 / 6.0), 1.0 + 0.5 * b2
        return math.sinh(b), math.cosh(b)

    @overload(sincos, jit_options={"cache": True})
    def _sincos_impl(z):
        if isinstance(z, types.Complex):
            def impl(z):
                a = z.real
                s, c = math.sin(a), math.cos(a)
                sh, ch = _sinh_cosh(z.imag)
                return complex(s * ch, c * sh), complex(c * ch, -(s * sh))
            return impl

        def impl_real(z):
            return math.sin(z), math.cos(z)
        return impl_real

    @overload(tangent, jit_options={"cache": True})
    def _tangent_impl(z, s, c):
        if isinstance(z, types.Complex):
            def impl(z, s, c):
                # tan(a + ib) = (sin a cos a + i sinh b cosh b) / (cos^2 a + sinh^2 b): no cancellation
                sa, ca = math.sin(z.real), math.cos(z.real)
                sh, ch = _sinh_cosh(z.imag)
                d = ca * ca + sh * sh
                return complex(sa * ca / d, sh * ch / d)
            return impl

        def impl_real(z, s, c):
            return math.tan(z)
        return impl_real

    @njit(cache=True)
    def _locate(a, off, m1, v):
        """Largest i with a[off + i] <= v, limited to m1 - 2 (v known to be inside [a[off], a[off + m1 - 1]])."""
        lo = 0
        hi = m1 - 1
        while hi - lo > 1:
            mid = (lo + hi) >> 1
            if a[off + mid] <= v:
                lo = mid
            else:
                hi = mid
        return lo

    @njit(cache=True)
    def _in_range(x, iv, fv):
        """0 if alpha, beta of every row of x are inside the tables, else 1 (alpha) or 2 (beta)."""
        ia, ib = iv[I_IA], iv[I_IB]
        for b in range(x.shape[0]):
            v = x[b, ia].real
            if not (fv[F_RNG] <= v <= fv[F_RNG + 1]):
                return 1
        for b in range(x.shape[0]):
            v = x[b, ib].real
            if not (fv[F_RNG + 2] <= v <= fv[F_RNG + 3]):
                return 2
        return 0

    @njit(cache=True)
    def _point(x, u, out, work, iv, fv):
        """x-dot of one state x (n,) at controls u (5,) into out (n,); float64 or complex128.

        The operations are those of `equations.loads` and `equations.f`, in the same order.
        """
        # the packed data are read through offsets (no array views: those cost more than the arithmetic)
        ng, m1, kmax = iv[I_NG], iv[I_M1], iv[I_KMAX]
        obp, ocoef, oxs, oxt, occ = iv[I_OBP], iv[I_OCOEF], iv[I_OXS], iv[I_OXT], iv[I_OCC]
        otg = I_NBP + ng
        okd = I_NBP + ng + 23
        nxs, nxt, ks, kt = iv[I_NXS], iv[I_NXT], iv[I_KS], iv[I_KT]
        for k in range(8):
            j = iv[I_IMAP + k]
            if j >= 0:
                work[k] = x[j]
            else:
                work[k] = fv[F_HELD + k]
        p, q, r, alpha, beta, V, phi, theta = (work[0], work[1], work[2], work[3], work[4], work[5],
                                               work[6], work[7])
        ds, da, dr, thrust, dtv = u[0], u[1], u[2], u[3], u[4]
        sas = fv[P_SAS] != 0.0
        if sas:
            dr = x[9]
        rho, S, bspan, cbar = fv[P_RHO], fv[P_S], fv[P_B], fv[P_C]
        qbar_s = 0.5 * rho * V * V * S
        two_v = 2.0 * V
        phat = p * bspan / two_v
        qhat = q * cbar / two_v
        rhat = r * bspan / two_v

        # 1-D tables: one interval search per alpha grid, Horner per table
        ar = alpha.real
        last_g = -1
        i = 0
        dt = alpha
        for t in range(23):
            g = iv[otg + t]
            if g != last_g:
                i = _locate(fv, obp + g * m1, iv[I_NBP + g], ar)
                dt = alpha - fv[obp + g * m1 + i]
                last_g = g
            base = ocoef + (i * 23 + t) * kmax
            acc = fv[base] + 0.0 * dt
            for k in range(1, iv[okd + t]):
                acc = acc * dt + fv[base + k]
            work[8 + t] = acc
        (CL_0, CL_de, CL_q, CD_0, CD_de, CY_beta, CY_da, CY_dr, CY_p, CY_r, Cl_da, Cl_dr, Cl_p, Cl_r,
         Cm_0, Cm_de, Cm_q, Cm_adot, Cn_beta, Cn_da, Cn_dr, Cn_p, Cn_r) = (
            work[8], work[9], work[10], work[11], work[12], work[13], work[14], work[15], work[16],
            work[17], work[18], work[19], work[20], work[21], work[22], work[23], work[24], work[25],
            work[26], work[27], work[28], work[29], work[30])
        # Cl_beta(alpha, beta) = sum c[k, i, l, j] da^(ks-1-k) db^(kt-1-l); Horner in alpha of each beta coefficient, then in beta
        i2 = _locate(fv, oxs, nxs, ar)
        j2 = _locate(fv, oxt, nxt, beta.real)
        das = alpha - fv[oxs + i2]
        dbt = beta - fv[oxt + j2]
        cbase = occ + (i2 * (nxt - 1) + j2) * kt * ks     # cell (i2, j2): ks * kt values, [l, k]
        clb = dbt
        for l in range(kt):
            acc = fv[cbase + l * ks] + 0.0 * das
            for k in range(1, ks):
                acc = acc * das + fv[cbase + l * ks + k]
            if l == 0:
                clb = acc + 0.0 * dbt
            else:
                clb = clb * dbt + acc

        CL = CL_0 + CL_de * ds + CL_q * qhat
        CD = CD_0 + CD_de * ds
        CY = CY_beta * beta + CY_da * da + CY_dr * dr + CY_p * phat + CY_r * rhat
        Cl = clb * beta + Cl_da * da + Cl_dr * dr + Cl_p * phat + Cl_r * rhat
        Cm_static = Cm_0 + Cm_de * ds + Cm_q * qhat
        Cn = Cn_beta * beta + Cn_da * da + Cn_dr * dr + Cn_p * phat + Cn_r * rhat

        sa, ca = sincos(alpha)
        sb, cb = sincos(beta)
        tb = tangent(beta, sb, cb)
        sth, cth = sincos(theta)
        tth = tangent(theta, sth, cth)
        sphi, cphi = sincos(phi)
        stv, ctv = sincos(dtv)
        m = fv[P_MASS]
        g0 = fv[P_G]
        fx = -m * g0 * sth + thrust * ctv
        fy = m * g0 * sphi * cth
        fz = m * g0 * cphi * cth + thrust * stv
        xw = qbar_s * (-CD + CY * sb) + fx * ca * cb + fy * sb + fz * sa * cb
        yw = qbar_s * CY * cb - fx * ca * sb + fy * cb - fz * sa * sb
        zw = -qbar_s * CL - fx * sa + fz * ca

        alpha_dot = q - tb * (p * ca + r * sa) + zw / (m * V * cb)
        cm = Cm_static + Cm_adot * alpha_dot * cbar / two_v
        thrust_moment = fv[P_NZ] * thrust * ctv - fv[P_NX] * thrust * stv
        L = qbar_s * bspan * Cl
        M = qbar_s * cbar * cm + thrust_moment
        N = qbar_s * bspan * Cn

        Ixx, Iyy, Izz, Ixz = fv[P_IXX], fv[P_IYY], fv[P_IZZ], fv[P_IXZ]
        a_rhs = q * r * (Iyy - Izz) + Ixz * p * q + L
        n_rhs = p * q * (Ixx - Iyy) - Ixz * q * r + N
        det = Ixx * Izz - Ixz ** 2
        work[31] = (Izz * a_rhs + Ixz * n_rhs) / det
        work[32] = (r * p * (Izz - Ixx) + Ixz * (r * r - p * p) + M) / Iyy
        work[33] = (Ixz * a_rhs + Ixx * n_rhs) / det
        work[34] = alpha_dot
        work[35] = p * sa - r * ca + yw / (m * V)
        work[36] = xw / m
        work[37] = p + tth * (q * sphi + r * cphi)
        work[38] = q * cphi - r * sphi
        for k in range(8):
            o = iv[I_OMAP + k]
            if o >= 0:
                out[o] = work[31 + k]
        if sas:
            w = x[8]
            rw = r - w
            out[8] = rw / fv[P_TAUW]
            dr_cmd = u[2] + fv[P_KR] * rw
            out[9] = (dr_cmd - x[9]) / fv[P_TAUA]

    @njit(cache=True)
    def f_batch(x, u, out, iv, fv):
        """out[b] = f(x[b], u[b]) for every row; returns 0, or 1/2 (alpha/beta out of range: nothing done)."""
        code = _in_range(x, iv, fv)
        if code != 0:
            return code
        work = np.empty(39, out.dtype)
        for b in range(x.shape[0]):
            _point(x[b], u[b], out[b], work, iv, fv)
        return 0

    @njit(cache=True)
    def jac_batch(x, u, cols, uscale, out, fout, iv, fv):
        """out[b] (n, len(cols)): complex-step columns; cols[c] < n is d f/d x[cols[c]], cols[c] = n + k is
        uscale[c] * d f/d u[k]. If fout has as many rows as x, fout[b] = f(x[b], u[b]) too (real
        arithmetic). Returns 0, or 1/2 (alpha/beta out of range: nothing done)."""
        code = _in_range(x, iv, fv)
        if code != 0:
            return code
        if fout.shape[0] == x.shape[0]:
            wr = np.empty(39, np.float64)
            for b in range(x.shape[0]):
                _point(x[b], u[b], fout[b], wr, iv, fv)
        n = x.shape[1]
        xc = np.empty(n, np.complex128)
        uc = np.empty(5, np.complex128)
        fc = np.empty(out.shape[1], np.complex128)
        work = np.empty(39, np.complex128)
        for b in range(x.shape[0]):
            for c in range(cols.shape[0]):
                for k in range(n):
                    xc[k] = x[b, k]
                for k in range(5):
                    uc[k] = u[b, k]
                j = cols[c]
                if j < n:
                    xc[j] += 1j * H
                else:
                    uc[j - n] += 1j * (H * uscale[c])
                _point(xc, uc, fc, work, iv, fv)
                for k in range(out.shape[1]):
                    out[b, k, c] = fc[k].imag / H
        return 0


class CompiledModel:
    """The compiled f and Jacobians of one `Aircraft` (its params, order, held states and SAS), frozen."""

    def __init__(self, aircraft):
        from .equations import STATE_NAMES
        P = aircraft.params
        aero = P.aero
        prm = np.zeros(16)
        prm[[P_MASS, P_IXX, P_IYY, P_IZZ, P_IXZ, P_S, P_B, P_C, P_RHO, P_G, P_NX, P_NZ]] = (
            P.mass, P.Ixx, P.Iyy, P.Izz, P.Ixz, P.S, P.b, P.c, P.rho, P.g, P.nozzle_x, P.nozzle_z)
        if aircraft.order == 10:
            sas = aircraft.sas
            prm[[P_KR, P_TAUW, P_TAUA, P_SAS]] = sas.yaw_rate_gain, sas.washout_tau, sas.actuator_tau, 1.0
        names = aircraft.state_names
        imap = [names.index(s) if s in names else -1 for s in STATE_NAMES]
        held = [float(aircraft._fixed_all.get(s, 0.0)) if imap[k] < 0 else 0.0 for k, s in enumerate(STATE_NAMES)]
        # 1-D tables: breakpoints per distinct alpha grid (padded), coefficients per table (padded)
        grids, tg, pieces = [], [], []
        for name in ONE_D:
            a, c = aero.piecewise(name)
            a = np.asarray(a, float)
            for gi, ga in enumerate(grids):
                if ga.shape == a.shape and np.array_equal(ga, a):
                    break
            else:
                grids.append(a)
                gi = len(grids) - 1
            tg.append(gi)
            pieces.append(np.asarray(c, float))
        m1 = max(g.size for g in grids)
        bp = np.zeros((len(grids), m1))
        for gi, g in enumerate(grids):
            bp[gi, :g.size] = g
            bp[gi, g.size:] = g[-1]
        kmax = max(c.shape[0] for c in pieces)
        coef = np.zeros((m1 - 1, len(ONE_D), kmax))          # [interval, table, power]: one cell contiguous
        for t, c in enumerate(pieces):
            coef[:c.shape[1], t, :c.shape[0]] = c.T
        xs, xt, cc = (np.asarray(v, float) for v in aero.piecewise(TABLE_2D))
        rng = [max([g[0] for g in grids] + [xs[0]]), min([g[-1] for g in grids] + [xs[-1]]), xt[0], xt[-1]]
        head = np.concatenate([prm, held, rng])
        assert head.size == F_TABLES
        parts = [bp.ravel(), coef.ravel(), xs, xt, np.transpose(cc, (1, 3, 2, 0)).ravel()]  # [i, j, l, k]
        offs = np.cumsum([F_TABLES] + [q.size for q in parts])
        self.fv = np.ascontiguousarray(np.concatenate([head] + parts))
        iv = [names.index("alpha"), names.index("beta")] + imap + imap + [
            len(grids), m1, kmax, xs.size, xt.size, cc.shape[0], cc.shape[2]] + [int(o) for o in offs[:5]]
        assert len(iv) == I_NBP
        iv += [g.size for g in grids] + tg + [c.shape[0] for c in pieces]
        self.iv = np.array(iv, dtype=np.int64)
        self.n = aircraft.n
        self._cols_x = np.arange(self.n, dtype=np.int64)
        self._cols_u = self.n + np.arange(5, dtype=np.int64)
        self._ones = np.ones(self.n + 5)
        self._xp_cache = {}
        self._nof = np.empty((0, self.n))

    # ----------------------------------------------------------------- input handling
    def _rows(self, x, u, real: bool = False):
        """(shape, X (k, n), U (k, 5)) C-contiguous float64 or complex128, broadcast over the leading
        dimensions; None when the input is not for the kernels (wrong sizes or dtypes): the numpy path
        then raises its own error."""
        x = np.asarray(x)
        u = np.asarray(u)
        if x.ndim == 0 or u.ndim == 0 or x.shape[-1] != self.n or u.shape[-1] != 5:
            return None
        kx, ku = x.dtype.kind, u.dtype.kind
        if kx not in "fciub" or ku not in "fciub":
            return None
        if real:
            if kx == "c" or ku == "c":
                x, u = np.real(x), np.real(u)
            dt = np.float64
        else:
            dt = np.complex128 if (kx == "c" or ku == "c") else np.float64
        if x.ndim == 1 and u.ndim == 1:
            return (), np.ascontiguousarray(x, dt).reshape(1, self.n), np.ascontiguousarray(u, dt).reshape(1, 5)
        shape = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
        X = np.ascontiguousarray(np.broadcast_to(x, shape + (self.n,)), dt).reshape(-1, self.n)
        U = np.ascontiguousarray(np.broadcast_to(u, shape + (5,)), dt).reshape(-1, 5)
        return shape, X, U

    def f(self, x, u):
        """f (..., n) (complex if x or u is); None when some alpha/beta is outside the tables or the input
        is not for the kernels."""
        rows = self._rows(x, u)
        if rows is None:
            return None
        shape, X, U = rows
        out = np.empty(X.shape, X.dtype)
        if f_batch(X, U, out, self.iv, self.fv):
            return None
        return out.reshape(shape + (self.n,)) if shape != () else out[0]

    def jac(self, x, u, cols, uscale=None):
        """Columns (..., n, len(cols)): d f/d x[j] for j = cols[c] < n, uscale[c] d f/d u[j - n] otherwise
        (real parts of x and u used); None when out of range or the input is not for the kernels."""
        rows = self._rows(x, u, real=True)
        if rows is None:
            return None
        shape, X, U = rows
        cols = np.asarray(cols, dtype=np.int64)
        uscale = self._ones[:cols.size] if uscale is None else np.ascontiguousarray(uscale, float)
        out = np.empty((X.shape[0], self.n, cols.size))
        if jac_batch(X, U, cols, uscale, out, self._nof, self.iv, self.fv):
            return None
        return out.reshape(shape + out.shape[1:]) if shape != () else out[0]

    def point_functions(self, u0, ifree: int, mult):
        """(G, jac) of y = (x, p) for one state: G(y) = f(x, u), jac(y) = [f_x, mult[ifree] d f/d u_ifree]
        with u = par * mult, par = u0 except par[ifree] = p: one compiled call each, no broadcasting. Each
        returns None when alpha/beta is outside the tables (the caller then takes the general path, which
        raises)."""
        n = self.n
        mult = np.asarray(mult, float)
        base = np.asarray(u0, float) * mult
        mf = float(mult[ifree])
        cols = self.cols_xp([ifree])
        scale = self.scale_xp(mult, [ifree])
        iv, fv, nof = self.iv, self.fv, self._nof

        X = np.empty((1, n))                 # inputs only: copied in at each call, read by the kernel
        U = base.reshape(1, 5).copy()

        def G(y):
            X[0] = y[:n]
            U[0, ifree] = y[n] * mf
            out = np.empty((1, n))
            return None if f_batch(X, U, out, iv, fv) else out[0]

        def jac(y):
            X[0] = y[:n]
            U[0, ifree] = y[n] * mf
            out = np.empty((1, n, n + 1))
            return None if jac_batch(X, U, cols, scale, out, nof, iv, fv) else out[0]

        return G, jac

    def cols_xp(self, cols) -> np.ndarray:
        """Column indices for [f_x, f_u[:, cols]] (cached per cols)."""
        key = tuple(cols)
        c = self._xp_cache.get(key)
        if c is None:
            c = self._xp_cache[key] = np.concatenate([self._cols_x, self.n + np.asarray(key, dtype=np.int64)])
        return c

    def scale_xp(self, mult, cols) -> np.ndarray:
        """Column scales for [f_x, mult[cols] * f_u[:, cols]]."""
        s = np.ones(self.n + len(cols))
        s[self.n:] = np.asarray(mult, float)[list(cols)]
        return s

    def jac_x(self, x, u):
        return self.jac(x, u, self._cols_x)

    def jac_u(self, x, u):
        return self.jac(x, u, self._cols_u)
