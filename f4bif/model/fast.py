"""Compiled right-hand side of the aircraft model: equations (3.1a-h), the tables and the exact Jacobians.

The same piecewise polynomials as the numpy path (`AeroModel.piecewise`) and the same sequence of
operations as `equations.loads` / `equations.f`, written as scalar code and compiled by numba for float64
and complex128, so the complex step stays exact. One compiled call evaluates f on a batch of states, or
the n (+ chosen control) complex-step columns of the Jacobian at every state of a batch.

Every table is 1-D in alpha or 2-D in alpha and one second variable (beta, delta_stab, phat or rhat);
the 2-D tables are packed one after the other, each with its offsets, the index of its variable and its
target slot (the coefficient): a base table is stored into the slot, an increment table, packed after every
base table, is added to it.

Out-of-range input (alpha, beta or the second variable of a 2-D table outside its grid) is only flagged
by the kernels (nothing is computed then); `compiled_model.CompiledModel` hands such input to the numpy reference path,
which raises `OutOfTableRange` with the variable and the value exactly as that path does.

Built on the same point evaluation: the corrector step of an equilibrium branch (`corrector_step`,
`corrector_run`), the damped Newton of branch discovery (`damped_newton`), and the closed loop of a
simulation with its batch integrator (`closed_loop_rhs`, `dopri5_batch`, `dop853_batch`; packed by
`f4bif.simulate.compiled`). They are all in this file so that numba's cache of them is renewed with it.

The arrays they read are packed by `compiled_model.CompiledModel` (the layout: `layout.py`). The equilibrium
kernels among them are also compiled ahead of time from this same source (`aot.py`); a process that finds
that module current does not import this file, nor numba.
"""

from __future__ import annotations

import math

import numpy as np

try:
    from llvmlite import ir
    from numba import njit, types
    from numba.extending import intrinsic, overload
except ImportError:          # pragma: no cover - numba is a dependency; the numpy path still works
    njit = None


from f4bif.continuation import curve

from .layout import (D2_LXS, D2_LXT, I_OLOC, I_ONEGRID, LOC_M, LOC_NB, LOC_OB, LOC_OFF, LOC_OW, LOC_SIZE)
from .layout import (D2_ADD, D2_COEF, D2_KS, D2_KT, D2_NXS, D2_NXT, D2_OCC, D2_OXS, D2_OXT, D2_SIZE, D2_VAR,
                     F_ALPHA_HI, F_ALPHA_LO, F_BETA_HI, F_BETA_LO, F_HELD, F_VAR, I_IA, I_IB, I_IMAP, I_KMAX,
                     I_M1, I_N1, I_N2, I_NBP, I_NG, I_O2D, I_OBP, I_OCOEF, I_OMAP, I_XVARS, N_U, N_WORK, N_X8,
                     P_B, P_C, P_G, P_IXX, P_IXZ, P_IYY, P_IZZ, P_KR, P_MASS, P_NX, P_NZ, P_RHO, P_S, P_SAS,
                     P_TAUA, P_TAUW, U_AIL, U_RUD, U_STAB, U_THRUST, U_TV, V_BETA, V_PHAT, V_RHAT, V_STAB,
                     W_CD_0, W_CL_0, W_TABLES, W_X8, W_XDOT8, X8_ALPHA, X8_BETA, X8_P, X8_PHI, X8_Q, X8_R,
                     X8_THETA, X8_V, X10_RUDDER, X10_WASHOUT, H, W_CD_de, W_Cl_beta, W_Cl_da, W_CL_de, W_Cl_dr,
                     W_Cl_p, W_CL_q, W_Cl_r, W_Cm_0, W_Cm_adot, W_Cm_de, W_Cm_q, W_Cn_beta, W_Cn_da, W_Cn_dr,
                     W_Cn_p, W_Cn_r, W_CY_beta, W_CY_da, W_CY_dr, W_CY_p, W_CY_r)
from .layout import (BATCH_ROWS, C_FCLAMP, C_FDYN, C_FFB, C_FPART, C_FSCHED, C_FSTATIC, C_FU0, C_HEAD, C_IDYN,
                     C_IFB, C_IPART, C_ISCHED, C_ISTATIC, C_M, C_N, C_NDYN, C_NFB, C_NPART, C_NSCHED, C_NSTATIC,
                     FB_F, FB_I, K_CONSTANT, K_DOUBLET, K_PULSE, K_RAMP, K_STEP, K_TABLE, N_CLAMPED, N_RHS, N_STEPS,
                     RHS_CLAMPED, RHS_GENERAL, RHS_OK)
from .layout import digest as layout_digest
from .tableaus import (D8_A, D8_B, D8_BETA, D8_C, D8_E3, D8_E5, D8_GROW, D8_SAFE, D8_SHRINK, DP_A, DP_B, DP_C,
                       DP_E)

# numba renews its cache of these kernels only when this file changes, and they hold the layout's values:
# the layout's digest is written here, so that a change of layout.py must change this file too
LAYOUT_DIGEST = "2b6cc399bbdf"
if layout_digest() != LAYOUT_DIGEST:
    raise ImportError(f"f4bif.model.fast: f4bif/model/layout.py changed (digest {layout_digest()}); write the new "
                      "digest into fast.LAYOUT_DIGEST so that the compiled kernels are renewed")

AVAILABLE = njit is not None

if AVAILABLE:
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
            if z == 0.0:                      # sin(+-0) = +-0, cos(+-0) = 1 exactly (a nozzle at rest)
                return z, 1.0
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

    # One compiled signature per entry point: x, u, iv, fv read-only (a writeable array converts to a
    # read-only one at the call), C-contiguous, so that read-only input (a broadcast view, say) and
    # writeable input share the compiled (and cached) code instead of each compiling its own.
    def _arr(dtype, ndim, readonly):
        return types.Array(dtype, ndim, "C", readonly=readonly)

    _IV_T, _FV_T = _arr(types.int64, 1, True), _arr(types.float64, 1, True)
    _DTYPES = (types.float64, types.complex128)

    @njit(cache=True, inline="always")
    def _find(iv, fv, loc, v):
        """The interval of v on the grid of the locator record iv[loc:] (`LOC_*`): the largest i
        with a[i] <= v, limited to size - 2 (0 for NaN), as a binary search finds it, from the bucket table's interval of v's bucket,
        moved down while a[i] > v and up while a[i + 1] <= v (a step or none where the buckets are no
        wider than the grid's intervals: a uniform grid's bucket is its interval)."""
        off = iv[loc + LOC_OFF]
        top = iv[loc + LOC_M] - 2
        nb = iv[loc + LOC_NB]
        q = (v - fv[off]) * fv[iv[loc + LOC_OW]]
        k = 0
        if q >= nb - 1:
            k = nb - 1
        elif q > 0.0:
            k = int(q)
        i = iv[iv[loc + LOC_OB] + k]
        while i > 0 and fv[off + i] > v:
            i -= 1
        while i < top and fv[off + i + 1] <= v:
            i += 1
        return i

    @njit(cache=True, inline="always")
    def _locate_near(a, off, m1, v, hint, iv, loc):
        """`_find`, trying the interval `hint` first: the same answer (the grid increases strictly, so one
        interval holds v), without the search where the hint holds it (`_find` where it does not;
        iv[loc:] the grid's locator record)."""
        if 0 <= hint <= m1 - 2 and a[off + hint] <= v and (hint == m1 - 2 or v < a[off + hint + 1]):
            return hint
        return _find(iv, a, loc, v)

    # the range checks below are inlined where they are called (numba IR): they run before every evaluation
    @njit(cache=True, inline="always")
    def _state_real(x, k, iv, fv):
        """The real part of rigid-body state k (X8_* index) at x: from x where free, the held value otherwise."""
        j = iv[I_IMAP + k]
        if j >= 0:
            return x[j].real
        return fv[F_HELD + k]

    @njit(cache=True, inline="always")
    def _outside_var(v, var, fv):
        return not (fv[F_VAR + 2 * var] <= v <= fv[F_VAR + 2 * var + 1])

    @njit(cache=True, inline="always")
    def _extra_in_range(x, u, iv, fv):
        """True if delta_stab, phat and rhat at state x (n,), controls u are inside the grids of the 2-D tables
        in them (phat and rhat computed as `_point` does)."""
        if iv[I_XVARS] == 0:
            return True
        if _outside_var(u[U_STAB].real, V_STAB, fv):
            return False
        bspan = fv[P_B]
        two_v = 2.0 * _state_real(x, X8_V, iv, fv)
        if _outside_var(_state_real(x, X8_P, iv, fv) * bspan / two_v, V_PHAT, fv):
            return False
        return not _outside_var(_state_real(x, X8_R, iv, fv) * bspan / two_v, V_RHAT, fv)

    @njit(cache=True)
    def _inside(x, u, iv, fv):
        """True if alpha, beta and the second variables of the 2-D tables at x (n,), u (N_U,) are inside the
        tables."""
        ia, ib = iv[I_IA], iv[I_IB]
        if not (fv[F_ALPHA_LO] <= x[ia].real <= fv[F_ALPHA_HI]):
            return False
        if not (fv[F_BETA_LO] <= x[ib].real <= fv[F_BETA_HI]):
            return False
        return _extra_in_range(x, u, iv, fv)

    @njit(cache=True)
    def _in_range(x, u, iv, fv):
        """0 if alpha, beta of every row of x and the second variables of the 2-D tables at every row of
        (x, u) are inside the tables, else 1 (alpha), 2 (beta) or 3 (delta_stab, phat or rhat)."""
        ia, ib = iv[I_IA], iv[I_IB]
        for b in range(x.shape[0]):
            v = x[b, ia].real
            if not (fv[F_ALPHA_LO] <= v <= fv[F_ALPHA_HI]):
                return 1
        for b in range(x.shape[0]):
            v = x[b, ib].real
            if not (fv[F_BETA_LO] <= v <= fv[F_BETA_HI]):
                return 2
        for b in range(x.shape[0]):
            if not _extra_in_range(x[b], u[b], iv, fv):
                return 3
        return 0

    # The steps of one point (`_point`), inlined into it by numba. The packed data are read through
    # offsets (no array views: those cost more than the arithmetic).

    @njit(cache=True, inline="always")
    def _gather_states(x, work, iv, fv):
        """The 8 rigid-body states into work[W_X8:]: from x where free, the held values otherwise."""
        for k in range(N_X8):
            j = iv[I_IMAP + k]
            if j >= 0:
                work[W_X8 + k] = x[j]
            else:
                work[W_X8 + k] = fv[F_HELD + k]

    @njit(cache=True, inline="always")
    def _tables_1d(alpha, work, iv, fv):
        """The 1-D tables at alpha into their places in work[W_TABLES:]: one interval search per alpha grid,
        Horner per table. Returns the alpha interval of the first table's grid (the 2-D tables' hint)."""
        m1, kmax, n1 = iv[I_M1], iv[I_KMAX], iv[I_N1]
        obp, ocoef = iv[I_OBP], iv[I_OCOEF]
        otg = I_NBP + iv[I_NG]            # the alpha grid of each table
        okd = otg + n1                    # the number of polynomial coefficients of each table
        ocf = okd + n1                    # the coefficient index of each table
        ar = alpha.real
        if n1 > 0 and iv[I_ONEGRID] != 0 and kmax == 4:
            # every table cubic on one grid: the same operations as below, the Horner loop unrolled
            i = _find(iv, fv, iv[I_OLOC], ar)
            dt = alpha - fv[obp + i]
            z = 0.0 * dt
            base = ocoef + i * n1 * 4
            cell = fv[base:base + 4 * n1]     # indexed from 0 up: no negative-index handling per load
            for t in range(n1):
                acc = cell[4 * t] + z
                acc = acc * dt + cell[4 * t + 1]
                acc = acc * dt + cell[4 * t + 2]
                acc = acc * dt + cell[4 * t + 3]
                work[W_TABLES + iv[ocf + t]] = acc
            return i
        last_g = -1
        i = 0
        first = -1
        dt = alpha
        for t in range(n1):
            g = iv[otg + t]
            if g != last_g:
                i = _find(iv, fv, iv[I_OLOC] + g * LOC_SIZE, ar)
                dt = alpha - fv[obp + g * m1 + i]
                last_g = g
                if first < 0:
                    first = i
            base = ocoef + (i * n1 + t) * kmax
            acc = fv[base] + 0.0 * dt
            for k in range(1, iv[okd + t]):
                acc = acc * dt + fv[base + k]
            work[W_TABLES + iv[ocf + t]] = acc
        return first

    @njit(cache=True, inline="always")
    def _table_2d(alpha, beta, h, iv, fv, hint):
        """The 2-D table of record iv[h:] at (alpha, beta), beta its second variable:
        sum c[k, i, l, j] da^(ks-1-k) db^(kt-1-l), Horner in alpha of each coefficient in the second
        variable, then in that variable. `hint`: an alpha interval to try first (`_locate_near`)."""
        oxs, oxt, occ = iv[h + D2_OXS], iv[h + D2_OXT], iv[h + D2_OCC]
        nxs, nxt, ks, kt = iv[h + D2_NXS], iv[h + D2_NXT], iv[h + D2_KS], iv[h + D2_KT]
        i2 = _locate_near(fv, oxs, nxs, alpha.real, hint, iv, iv[h + D2_LXS])
        j2 = _find(iv, fv, iv[h + D2_LXT], beta.real)
        das = alpha - fv[oxs + i2]
        dbt = beta - fv[oxt + j2]
        cbase = occ + (i2 * (nxt - 1) + j2) * kt * ks     # cell (i2, j2): ks * kt values, [l, k]
        cell = fv[cbase:cbase + kt * ks]
        clb = dbt
        for l in range(kt):
            acc = cell[l * ks] + 0.0 * das
            for k in range(1, ks):
                acc = acc * das + cell[l * ks + k]
            if l == 0:
                clb = acc + 0.0 * dbt
            else:
                clb = clb * dbt + acc
        return clb

    @njit(cache=True, inline="always")
    def _tables_2d(alpha, beta, d_stab, phat, rhat, work, iv, fv, hint):
        """Every 2-D table at (alpha, its second variable) into its slot in work[W_TABLES:]: a base table
        stored, an increment table (after all base tables) added. `hint`: the alpha interval of the 1-D
        tables' grid (the 2-D tables on the same alpha grid find theirs without a search)."""
        o2 = iv[I_O2D]
        for t in range(iv[I_N2]):
            h = o2 + t * D2_SIZE
            var = iv[h + D2_VAR]
            if var == V_BETA:
                s = beta
            elif var == V_STAB:
                s = d_stab
            elif var == V_PHAT:
                s = phat
            else:
                s = rhat
            v = _table_2d(alpha, s, h, iv, fv, hint)
            slot = W_TABLES + iv[h + D2_COEF]
            if iv[h + D2_ADD] != 0:
                work[slot] = work[slot] + v
            else:
                work[slot] = v

    @njit(cache=True, inline="always")
    def _coefficients(work, beta, phat, qhat, rhat, d_stab, d_ail, d_rud):
        """CL, CD, CY, Cl, Cm without its alpha-dot term, the Cm_adot table value and Cn (`aero.build_up`)."""
        CL = work[W_CL_0] + work[W_CL_de] * d_stab + work[W_CL_q] * qhat
        CD = work[W_CD_0] + work[W_CD_de] * d_stab
        CY = (work[W_CY_beta] * beta + work[W_CY_da] * d_ail + work[W_CY_dr] * d_rud + work[W_CY_p] * phat
              + work[W_CY_r] * rhat)
        Cl = (work[W_Cl_beta] * beta + work[W_Cl_da] * d_ail + work[W_Cl_dr] * d_rud + work[W_Cl_p] * phat
              + work[W_Cl_r] * rhat)
        Cm_static = work[W_Cm_0] + work[W_Cm_de] * d_stab + work[W_Cm_q] * qhat
        Cn = (work[W_Cn_beta] * beta + work[W_Cn_da] * d_ail + work[W_Cn_dr] * d_rud + work[W_Cn_p] * phat
              + work[W_Cn_r] * rhat)
        return CL, CD, CY, Cl, Cm_static, work[W_Cm_adot], Cn

    @njit(cache=True, inline="always")
    def _rigid_body(work, fv, qbar_s, two_v, CL, CD, CY, Cl, Cm_static, Cm_adot, Cn, thrust, d_tv):
        """Forces, moments and the 8 derivatives (`equations.loads`, `equations.f`) into work[W_XDOT8:]."""
        p, q, r = work[W_X8 + X8_P], work[W_X8 + X8_Q], work[W_X8 + X8_R]
        alpha, beta, V = work[W_X8 + X8_ALPHA], work[W_X8 + X8_BETA], work[W_X8 + X8_V]
        phi, theta = work[W_X8 + X8_PHI], work[W_X8 + X8_THETA]
        bspan, cbar = fv[P_B], fv[P_C]
        sa, ca = sincos(alpha)
        sb, cb = sincos(beta)
        tb = tangent(beta, sb, cb)
        sth, cth = sincos(theta)
        tth = tangent(theta, sth, cth)
        sphi, cphi = sincos(phi)
        stv, ctv = sincos(d_tv)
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
        work[W_XDOT8 + X8_P] = (Izz * a_rhs + Ixz * n_rhs) / det
        work[W_XDOT8 + X8_Q] = (r * p * (Izz - Ixx) + Ixz * (r * r - p * p) + M) / Iyy
        work[W_XDOT8 + X8_R] = (Ixz * a_rhs + Ixx * n_rhs) / det
        work[W_XDOT8 + X8_ALPHA] = alpha_dot
        work[W_XDOT8 + X8_BETA] = p * sa - r * ca + yw / (m * V)
        work[W_XDOT8 + X8_V] = xw / m
        work[W_XDOT8 + X8_PHI] = p + tth * (q * sphi + r * cphi)
        work[W_XDOT8 + X8_THETA] = q * cphi - r * sphi

    # `_point` once for float64 and once for complex128 (the complex-step Jacobians), whichever kernel calls it
    POINT_SIGNATURES = [types.void(_arr(d, 1, True), _arr(d, 1, True), _arr(d, 1, False), _arr(d, 1, False),
                                   _IV_T, _FV_T) for d in _DTYPES]

    @njit(POINT_SIGNATURES, cache=True)
    def _point(x, u, out, work, iv, fv):
        """x-dot of one state x (n,) at controls u (N_U,) into out (n,); float64 or complex128.

        The operations are those of `equations.loads` and `equations.f`, in the same order; `work`
        (N_WORK,) is scratch space.
        """
        _gather_states(x, work, iv, fv)
        p, q, r = work[W_X8 + X8_P], work[W_X8 + X8_Q], work[W_X8 + X8_R]
        alpha, beta, V = work[W_X8 + X8_ALPHA], work[W_X8 + X8_BETA], work[W_X8 + X8_V]
        d_stab, d_ail, d_rud, thrust, d_tv = u[U_STAB], u[U_AIL], u[U_RUD], u[U_THRUST], u[U_TV]
        sas = fv[P_SAS] != 0.0
        if sas:
            d_rud = x[X10_RUDDER]             # the aerodynamics see the actuator's rudder
        rho, S, bspan, cbar = fv[P_RHO], fv[P_S], fv[P_B], fv[P_C]
        qbar_s = 0.5 * rho * V * V * S
        two_v = 2.0 * V
        phat = p * bspan / two_v
        qhat = q * cbar / two_v
        rhat = r * bspan / two_v

        hint = _tables_1d(alpha, work, iv, fv)
        _tables_2d(alpha, beta, d_stab, phat, rhat, work, iv, fv, hint)
        CL, CD, CY, Cl, Cm_static, Cm_adot, Cn = _coefficients(work, beta, phat, qhat, rhat, d_stab, d_ail, d_rud)
        _rigid_body(work, fv, qbar_s, two_v, CL, CD, CY, Cl, Cm_static, Cm_adot, Cn, thrust, d_tv)
        for k in range(N_X8):
            o = iv[I_OMAP + k]
            if o >= 0:
                out[o] = work[W_XDOT8 + k]
        if sas:
            w = x[X10_WASHOUT]
            rw = r - w
            out[X10_WASHOUT] = rw / fv[P_TAUW]
            dr_cmd = u[U_RUD] + fv[P_KR] * rw
            out[X10_RUDDER] = (dr_cmd - x[X10_RUDDER]) / fv[P_TAUA]

    # `_point` inlined (numba IR) into the closed loop, which the batch kernels call at every stage
    _point_inline = njit(inline="always")(_point.py_func)

    F_BATCH_SIGNATURES = [types.int64(_arr(d, 2, True), _arr(d, 2, True), _arr(d, 2, False), _IV_T, _FV_T)
                          for d in (types.float64, types.complex128)]
    JAC_BATCH_SIGNATURE = types.int64(_arr(types.float64, 2, True), _arr(types.float64, 2, True),
                                      _arr(types.int64, 1, True), _arr(types.float64, 1, True),
                                      _arr(types.float64, 3, False), _arr(types.float64, 2, False), _IV_T, _FV_T)

    @njit(F_BATCH_SIGNATURES, cache=True)
    def f_batch(x, u, out, iv, fv):
        """out[b] = f(x[b], u[b]) for every row; returns 0, or 1/2/3 (alpha/beta/the second variable of a 2-D
        table out of range: nothing done)."""
        code = _in_range(x, u, iv, fv)
        if code != 0:
            return code
        work = np.empty(N_WORK, out.dtype)
        for b in range(x.shape[0]):
            _point(x[b], u[b], out[b], work, iv, fv)
        return 0

    @njit([JAC_BATCH_SIGNATURE], cache=True)
    def jac_batch(x, u, cols, uscale, out, fout, iv, fv):
        """out[b] (n, len(cols)): complex-step columns; cols[c] < n is d f/d x[cols[c]], cols[c] = n + k is
        uscale[c] * d f/d u[k]. If fout has as many rows as x, fout[b] = f(x[b], u[b]) too (real
        arithmetic). Returns 0, or 1/2/3 (alpha/beta/the second variable of a 2-D table out of range: nothing
        done)."""
        code = _in_range(x, u, iv, fv)
        if code != 0:
            return code
        if fout.shape[0] == x.shape[0]:
            wr = np.empty(N_WORK, np.float64)
            for b in range(x.shape[0]):
                _point(x[b], u[b], fout[b], wr, iv, fv)
        n = x.shape[1]
        xc = np.empty(n, np.complex128)
        uc = np.empty(N_U, np.complex128)
        fc = np.empty(out.shape[1], np.complex128)
        work = np.empty(N_WORK, np.complex128)
        for b in range(x.shape[0]):
            for c in range(cols.shape[0]):
                for k in range(n):
                    xc[k] = x[b, k]
                for k in range(N_U):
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


# ----------------------------------------------------------------------------------------------------
# The corrector step of an equilibrium branch in one compiled call: `curve.CurveTracer.correct` (Keller's
# bordered Newton with chord iterations, the new tangent, the turn and jump tests) for y = (x, p / c),
# with G(y) = f(x, u) and G_y = [f_x, c mult[ifree] d f/d u_ifree] from `_point`. The linear algebra is
# LAPACK's (dgesv, dgetrf, dgetrs) and BLAS's ddot, the same routines the Python corrector calls (so the
# points are the same to the last bit), called through their addresses given as an argument (so that
# the compiled code can be cached).

# The codes of `curve.CompiledStep`, written out here: numba keeps a global's value in its cache of this
# file, so the codes are compared with curve's at import instead of read from there (and the chord rate
# is an argument of the compiled corrector).
STEP_ACCEPTED, STEP_NO_CONVERGENCE, STEP_SINGULAR, STEP_NONFINITE_TANGENT, STEP_TURNED, STEP_JUMPED = range(6)
STEP_GENERAL = -1
if (STEP_ACCEPTED, STEP_NO_CONVERGENCE, STEP_SINGULAR, STEP_NONFINITE_TANGENT, STEP_TURNED, STEP_JUMPED,
        STEP_GENERAL) != (curve.STEP_ACCEPTED, curve.STEP_NO_CONVERGENCE, curve.STEP_SINGULAR,
                          curve.STEP_NONFINITE_TANGENT, curve.STEP_TURNED, curve.STEP_JUMPED, curve.STEP_GENERAL):
    raise ImportError("f4bif.model.fast: the STEP_* codes differ from f4bif.continuation.curve's")
# the LAPACK/BLAS addresses the corrector kernels take (`compiled_model.lapack_addresses`), in this order
LA_GESV, LA_GETRF, LA_GETRS, LA_DOT = range(4)

if AVAILABLE:
    def _pointer_call(nargs: int, returns_double: bool):
        """An intrinsic call(address, (p1, ..., p_nargs)) of the C function at `address` taking nargs
        pointers (integer addresses), returning a double or nothing: the address is a run-time value, so
        the code calling it can be cached."""
        @intrinsic
        def call(typingctx, address, pointers):
            res = types.float64 if returns_double else types.void

            def codegen(context, builder, signature, args):
                addr, tup = args
                vp = ir.IntType(8).as_pointer()
                fnty = ir.FunctionType(ir.DoubleType() if returns_double else ir.VoidType(), [vp] * nargs)
                fn = builder.inttoptr(addr, fnty.as_pointer())
                out = builder.call(fn, [builder.inttoptr(builder.extract_value(tup, i), vp) for i in range(nargs)])
                return out if returns_double else context.get_dummy_value()
            return res(address, pointers), codegen
        return call

    _call5d = _pointer_call(5, True)
    _call6 = _pointer_call(6, False)
    _call8 = _pointer_call(8, False)
    _call9 = _pointer_call(9, False)


if AVAILABLE:
    @njit(cache=True)
    def _y_point(y, c, ub, ifree, mf, x, u, out, work, iv, fv):
        """f at y = (x, p / c) into out; False when alpha, beta or a 2-D table's second variable is outside
        the tables."""
        n = x.shape[0]
        for k in range(n):
            x[k] = y[k]
        for k in range(N_U):
            u[k] = ub[k]
        u[ifree] = (y[n] * c) * mf
        if not _inside(x, u, iv, fv):
            return False
        _point(x, u, out, work, iv, fv)
        return True

    @njit(cache=True)
    def _y_jac(y, c, ub, ifree, mf, x, u, J, iv, fv):
        """G_y at y = (x, p / c) into the first n rows of J (n + 1 columns), as `jac_batch` computes it with
        the parameter column scaled by c afterwards; False when alpha, beta or a 2-D table's second variable
        is outside the tables."""
        n = x.shape[0]
        for k in range(n):
            x[k] = y[k]
        for k in range(N_U):
            u[k] = ub[k]
        u[ifree] = (y[n] * c) * mf
        if not _inside(x, u, iv, fv):
            return False
        xc = np.empty(n, np.complex128)
        uc = np.empty(N_U, np.complex128)
        fc = np.empty(n, np.complex128)
        work = np.empty(N_WORK, np.complex128)
        for col in range(n + 1):
            for k in range(n):
                xc[k] = x[k]
            for k in range(N_U):
                uc[k] = u[k]
            if col < n:
                xc[col] += 1j * H
            else:
                uc[ifree] += 1j * (H * mf)
            _point(xc, uc, fc, work, iv, fv)
            for k in range(n):
                J[k, col] = fc[k].imag / H
        if c != 1.0:
            for k in range(n):
                J[k, n] *= c
        return True

    @njit(cache=True)
    def _copy_2d(dst, src):
        """dst[:, :] = src, element by element (slice assignment would compile numba's shape-mismatch
        message formatting into every kernel that uses it)."""
        for i in range(src.shape[0]):
            for k in range(src.shape[1]):
                dst[i, k] = src[i, k]

    @njit(cache=True)
    def _maxabs(v):
        """max |v[k]| as numpy's np.abs(v).max() (NaN if any entry is NaN)."""
        s = 0.0
        for k in range(v.shape[0]):
            a = abs(v[k])
            if a != a:
                return a
            if a > s:
                s = a
        return s

    @njit(cache=True)
    def _dot(a, b, la, ints):
        """BLAS ddot of two contiguous vectors of the same size (ints: scratch int32 (4,))."""
        ints[0] = a.shape[0]
        ints[1] = 1
        return _call5d(la[LA_DOT], (ints.ctypes.data, a.ctypes.data, ints[1:].ctypes.data, b.ctypes.data,
                                    ints[1:].ctypes.data))

    @njit(cache=True)
    def _gesv(F, rhs, piv, ints, la):
        """Solve F x = rhs in place (F: Fortran-ordered copy, overwritten); the LAPACK info."""
        ints[0] = F.shape[0]
        ints[1] = 1
        ints[2] = 0
        _call8(la[LA_GESV], (ints.ctypes.data, ints[1:].ctypes.data, F.ctypes.data, ints.ctypes.data,
                             piv.ctypes.data, rhs.ctypes.data, ints.ctypes.data, ints[2:].ctypes.data))
        return ints[2]

    @njit(cache=True)
    def corrector_step(yprev, tprev, Jprev, ds, tol, max_iter, chord, chord_rate, cos_max, c, ub, ifree, mf, iv,
                       fv, la, y_out, t_out, J_out):
        """One corrector step from the accepted point (yprev, tprev, Jprev) with arclength step ds.

        Returns (code, iterations, residual): STEP_ACCEPTED with the new point, tangent and G_y in y_out,
        t_out, J_out; a STEP_* code saying why the step is refused; STEP_GENERAL when the point left the
        tables (the step is then done again on the Python path)."""
        m1 = yprev.shape[0]
        m = m1 - 1
        x = np.empty(m)
        u = np.empty(N_U)
        r = np.empty(m)
        work = np.empty(N_WORK)
        ints = np.zeros(4, np.int32)
        piv = np.empty(m1, np.int32)
        lpiv = np.empty(m1, np.int32)
        ypred = np.empty(m1)
        for k in range(m1):
            ypred[k] = yprev[k] + ds * tprev[k]
        y = ypred.copy()
        A = np.empty((m1, m1))               # [G_y; normal] in C order: rows are written
        for k in range(m1):
            A[m, k] = tprev[k]
        F = np.empty((m1, m1)).T             # Fortran-ordered copies handed to LAPACK
        LU = np.empty((m1, m1)).T
        have_lu = False
        if chord:
            for i in range(m):
                for k in range(m1):
                    A[i, k] = Jprev[i, k]
            _copy_2d(LU, A)
            ints[0] = m1
            ints[2] = 0
            _call6(la[LA_GETRF], (ints.ctypes.data, ints.ctypes.data, LU.ctypes.data, ints.ctypes.data,
                                  lpiv.ctypes.data, ints[2:].ctypes.data))
            have_lu = True
        trans = np.array([78], np.uint8)          # 'N': dgetrs solves with LU itself
        rhs = np.empty(m1)
        dy = np.empty(m1)
        diff = np.empty(m1)
        step = np.inf
        res = np.inf
        n_newton = 0
        it = 0
        converged = False
        while True:
            if not _y_point(y, c, ub, ifree, mf, x, u, r, work, iv, fv):
                return STEP_GENERAL, it, res
            res = _maxabs(r) if m else 0.0
            if not math.isfinite(res):
                return STEP_NO_CONVERGENCE, it, res
            if res <= tol and (it == 0 or step <= tol * (1.0 + _maxabs(y))):
                converged = True
                break
            if n_newton >= max_iter or it >= 3 * max_iter:
                break
            for k in range(m):
                rhs[k] = r[k]
            for k in range(m1):
                diff[k] = y[k] - ypred[k]
            rhs[m] = _dot(tprev, diff, la, ints)
            use_dy = False
            size = 0.0
            if have_lu:
                for k in range(m1):
                    dy[k] = rhs[k]
                ints[0] = m1
                ints[1] = 1
                ints[2] = 0
                _call9(la[LA_GETRS], (trans.ctypes.data, ints.ctypes.data, ints[1:].ctypes.data, LU.ctypes.data,
                                      ints.ctypes.data, lpiv.ctypes.data, dy.ctypes.data, ints.ctypes.data,
                                      ints[2:].ctypes.data))
                size = _maxabs(dy)
                use_dy = True
                if not math.isfinite(size) or (step < np.inf and size > chord_rate * step):
                    have_lu = False
                    use_dy = not (not math.isfinite(size) or size > step)
            if not use_dy:
                if not _y_jac(y, c, ub, ifree, mf, x, u, A, iv, fv):
                    return STEP_GENERAL, it, res
                _copy_2d(F, A)
                for k in range(m1):
                    dy[k] = rhs[k]
                if _gesv(F, dy, piv, ints, la) > 0:
                    return STEP_NO_CONVERGENCE, it, res
                n_newton += 1
                size = _maxabs(dy)
            if not math.isfinite(size):
                return STEP_NO_CONVERGENCE, it, res
            for k in range(m1):
                y[k] = y[k] - dy[k]
            step = size
            it += 1
        if not converged:
            return STEP_NO_CONVERGENCE, it, res
        # the tangent at the new point: [G_y; tprev] t = e_m, normalised (`curve.null_tangent`)
        if not _y_jac(y, c, ub, ifree, mf, x, u, J_out, iv, fv):
            return STEP_GENERAL, it, res
        for i in range(m):
            for k in range(m1):
                F[i, k] = J_out[i, k]
        for k in range(m1):
            F[m, k] = tprev[k]
            t_out[k] = 0.0
        t_out[m] = 1.0
        if _gesv(F, t_out, piv, ints, la) > 0:
            return STEP_SINGULAR, it, res
        for k in range(m1):
            if not math.isfinite(t_out[k]):
                return STEP_NONFINITE_TANGENT, it, res
        nt = math.sqrt(_dot(t_out, t_out, la, ints))
        for k in range(m1):
            t_out[k] = t_out[k] / nt
            y_out[k] = y[k]
        if _dot(t_out, tprev, la, ints) < cos_max:
            return STEP_TURNED, it, res
        for k in range(m1):
            diff[k] = y[k] - yprev[k] - ds * tprev[k]
        if math.sqrt(_dot(diff, diff, la, ints)) > ds:
            return STEP_JUMPED, it, res
        return STEP_ACCEPTED, it, res


if AVAILABLE:
    @njit(cache=True)
    def _closes(y0, t0, ya, yb, ds, la, ints):
        """`curve._closes` (the chord ya -> yb crosses the start hyperplane close to the start point)."""
        m1 = y0.shape[0]
        a = np.empty(m1)
        b = np.empty(m1)
        for k in range(m1):
            a[k] = ya[k] - y0[k]
            b[k] = yb[k] - y0[k]
        if not (_dot(a, t0, la, ints) < 0 <= _dot(b, t0, la, ints)):
            return False
        d = np.empty(m1)
        for k in range(m1):
            d[k] = yb[k] - ya[k]
            a[k] = y0[k] - ya[k]
        lam = min(max(_dot(a, d, la, ints) / max(_dot(d, d, la, ints), 1e-300), 0.0), 1.0)
        for k in range(m1):
            b[k] = ya[k] + lam * d[k] - y0[k]
        return math.sqrt(_dot(b, b, la, ints)) < 0.1 * abs(ds) + 1e-9

    @njit(cache=True)
    def corrector_run(y0, t0, J0, ds, ds_max, grow, easy_iter, k_max, tol, max_iter, chord, chord_rate, cos_max, c,
                      ub, ifree, mf, iv, fv, la, box_lo, box_hi, pi, p_lo, p_hi, y_start, t_start, n_before, Y, T,
                      JJ, NIT):
        """Up to k_max steps of `corrector_step` from (y0, t0, J0), each as `arclength.trace` would take it
        with nothing else to do: the step grown after an easy correction (times grow, at most ds_max, after
        at most easy_iter iterations). It stops before the first step that is refused, whose prediction
        leaves the box [box_lo, box_hi], whose point has component pi outside [p_lo, p_hi], or after which
        the curve closes on itself (`curve._closes` against y_start, t_start; n_before points stored
        before). Returns the number of steps taken, their points, tangents, G_y and iterations in Y, T,
        JJ, NIT."""
        m1 = y0.shape[0]
        ints = np.zeros(4, np.int32)
        k = 0
        yp, tp, Jp = y0, t0, J0
        while k < k_max:
            for i in range(m1):
                v = yp[i] + ds * tp[i]
                if v < box_lo[i] or v > box_hi[i]:
                    return k
            code, it, res = corrector_step(yp, tp, Jp, ds, tol, max_iter, chord, chord_rate, cos_max, c, ub, ifree,
                                           mf, iv, fv, la, Y[k], T[k], JJ[k])
            if code != STEP_ACCEPTED:
                return k
            v = Y[k, pi]
            if v > p_hi or v < p_lo:
                return k
            if n_before + k + 1 > 3 and _closes(y_start, t_start, yp, Y[k], ds, la, ints):
                return k
            NIT[k] = it
            if it <= easy_iter:
                ds = min(ds * grow, ds_max)
            yp, tp, Jp = Y[k], T[k], JJ[k]
            k += 1
        return k


if AVAILABLE:
    @njit(cache=True)
    def _fx(x, u, J, iv, fv):
        """f_x at (x, u) into J (n, n) by the complex step, as `jac_batch` with the n state columns."""
        n = x.shape[0]
        xc = np.empty(n, np.complex128)
        uc = np.empty(N_U, np.complex128)
        fc = np.empty(n, np.complex128)
        work = np.empty(N_WORK, np.complex128)
        for col in range(n):
            for k in range(n):
                xc[k] = x[k]
            for k in range(N_U):
                uc[k] = u[k]
            xc[col] += 1j * H
            _point(xc, uc, fc, work, iv, fv)
            for k in range(n):
                J[k, col] = fc[k].imag / H

    @njit(cache=True)
    def damped_newton(x0, u, tol, max_iter, lo, hi, bounded, iv, fv, la, x_out):
        """`discovery.damped_newton` at the controls u: 1 (solution in x_out), 0 (none) or -1 (the point
        left the tables: the Python path decides)."""
        n = x0.shape[0]
        x = x0.copy()
        xn = np.empty(n)
        r = np.empty(n)
        rn = np.empty(n)
        dx = np.empty(n)
        J = np.empty((n, n))
        F = np.empty((n, n)).T
        piv = np.empty(n, np.int32)
        ints = np.zeros(4, np.int32)
        work = np.empty(N_WORK)
        if not _inside(x, u, iv, fv):
            return -1
        _point(x, u, r, work, iv, fv)
        nr = _maxabs(r)
        for _ in range(max_iter):
            if not _inside(x, u, iv, fv):
                return -1
            _fx(x, u, J, iv, fv)
            _copy_2d(F, J)
            for k in range(n):
                dx[k] = r[k]
            if _gesv(F, dx, piv, ints, la) > 0:
                return 0
            lam = 1.0
            found = False
            for _h in range(12):
                for k in range(n):
                    xn[k] = x[k] - lam * dx[k]
                if bounded:
                    out = False
                    for k in range(n):
                        if xn[k] < lo[k] or xn[k] > hi[k]:
                            out = True
                    if out:
                        lam *= 0.5
                        continue
                if not _inside(xn, u, iv, fv):
                    return -1
                _point(xn, u, rn, work, iv, fv)
                finite = True
                for k in range(n):
                    if not math.isfinite(rn[k]):
                        finite = False
                if finite and _maxabs(rn) < nr * (1 - 1e-4 * lam) + tol:
                    found = True
                    break
                lam *= 0.5
            if not found:
                return 0
            for k in range(n):
                x[k] = xn[k]
                r[k] = rn[k]
            nr = _maxabs(r)
            if nr <= tol:
                for k in range(n):
                    x_out[k] = x[k]
                return 1
        if _maxabs(r) <= tol:
            for k in range(n):
                x_out[k] = x[k]
            return 1
        return 0


# ----------------------------------------------------------------------------------------------------
# The closed loop of a simulation (`f4bif.simulate.compiled` packs the control chain into the arrays ci,
# cf these read): programs, schedules, feedback, actuators and `_point` in one call; and the batch
# integrator over it. They live here, beside `_point`, so that numba's cache of them is renewed whenever
# this file (and so the model) changes.

# (their layout constants, RHS_*, K_*, C_*, FB_*: `layout.py`)



if AVAILABLE:
    @njit(cache=True, inline="always")
    def _clip(v, lo, hi):
        """np.clip of one float: min(max(v, lo), hi)."""
        return min(max(v, lo), hi)

    @njit(cache=True, inline="always")
    def _count_at_most(a, off, n, v):
        """How many of the increasing a[off:off + n] are <= v (`np.searchsorted(..., side='right')`)."""
        lo, hi = 0, n
        while lo < hi:
            mid = (lo + hi) >> 1
            if a[off + mid] <= v:
                lo = mid + 1
            else:
                hi = mid
        return lo

    @njit(cache=True, inline="always")
    def _table_value(t, cf, off, nb):
        """`np.interp(t, times, values)` of the table with nb times at cf[off:] and its values after them, with
        its operations."""
        if nb == 1:
            return cf[off + 1]
        if t != t:
            return t
        if t < cf[off]:
            return cf[off + nb]
        if t >= cf[off + nb - 1]:
            return cf[off + 2 * nb - 1]
        j = _count_at_most(cf, off, nb, t) - 1  # the largest j with times[j] <= t (times[0] <= t < times[-1])
        xj, yj = cf[off + j], cf[off + nb + j]
        if xj == t:
            return yj
        x1, y1 = cf[off + j + 1], cf[off + nb + j + 1]
        slope = (y1 - yj) / (x1 - xj)
        v = slope * (t - xj) + yj
        if v != v:
            v = slope * (t - x1) + y1
            if v != v and yj == y1:
                v = yj
        return v

    @njit(cache=True, inline="always")
    def _part_value(kind, t, a, b, c, d, cf):
        """The value of one program part at t, with the operations of `programs.<kind>.value` (a table's data
        in cf)."""
        if kind == K_CONSTANT:
            return 0.0 + a
        if kind == K_STEP:
            return b if t < a else c
        if kind == K_RAMP:
            s = _clip((t - a) / (b - a), 0.0, 1.0)
            return c + s * (d - c)
        if kind == K_PULSE:
            on = (t >= a) and (t < a + b)
            return d + c if on else d
        if kind == K_TABLE:
            return _table_value(t, cf, int(a), int(b))
        first = 1.0 if (t >= a) and (t < a + b) else 0.0
        second = 1.0 if (t >= a + b) and (t < a + 2 * b) else 0.0
        return d + c * (first - second)

    @njit(cache=True, inline="always")
    def _schedule_value(xi, uk, ci, cf, j):
        """`Schedule.control_value(xi, uk)` of schedule j (beyond='hold')."""
        hb = ci[C_ISCHED] + 6 * j
        nbp, K, obp, oc = ci[hb + 2], ci[hb + 3], ci[hb + 4], ci[hb + 5]
        fb = ci[C_FSCHED] + 4 * j
        start, end, blend, last = cf[fb], cf[fb + 1], cf[fb + 2], cf[fb + 3]
        if xi < start:
            return uk
        if xi > end:
            s = last + 0.0 * xi
        else:
            # `interp.locate` (searchsorted right, minus one, at most the last interval) and `horner`
            i = min(_count_at_most(cf, obp, nbp, xi) - 1, nbp - 2)
            dt = xi - cf[obp + i]
            base = oc + i * K
            s = cf[base] * 1.0
            for k in range(1, K):
                s = s * dt + cf[base + k]
        if blend > 0 and xi < start + blend:
            w = (xi - start) / blend
            w = w * w * (3.0 - 2.0 * w)
            return uk + w * (s - uk)
        return s

    # `_inside` inlined (numba IR) into the closed loop
    _inside_inline = njit(inline="always")(_inside.py_func)

    @njit(cache=True, inline="always")
    def _controls(t, y, xc, eng, ci, cf, u, ucmd):
        """The applied controls u and the commands ucmd at time t, (clamped) states xc, actuator states
        y[n:] and engagement flags eng."""
        n, m = ci[C_N], ci[C_M]
        # programs (`ControlPrograms.__call__`)
        fu = ci[C_FU0]
        for k in range(m):
            ucmd[k] = cf[fu + k]
        for p in range(ci[C_NPART]):
            h = ci[C_IPART] + 4 * p
            f0 = ci[C_FPART] + 4 * p
            v = _part_value(ci[h], t, cf[f0], cf[f0 + 1], cf[f0 + 2], cf[f0 + 3], cf)
            k = ci[h + 1]
            if ci[h + 3] == 0:
                ucmd[k] = v
            elif ci[h + 2] == 1:
                ucmd[k] = 0.0 + v
            else:
                ucmd[k] = ucmd[k] + v
        # schedules, then feedback (`ControlSystem.command`)
        for j in range(ci[C_NSCHED]):
            hb = ci[C_ISCHED] + 6 * j
            i, k = ci[hb], ci[hb + 1]
            ucmd[k] = _schedule_value(xc[i], ucmd[k], ci, cf, j)
        for j in range(ci[C_NFB]):
            h = ci[C_IFB] + FB_I * j
            f0 = ci[C_FFB] + FB_F * j
            k = ci[h]
            if eng[j]:
                ucmd[k] = ucmd[k] + cf[f0] * (xc[ci[h + 1]] - cf[f0 + 1])
            else:
                ucmd[k] = ucmd[k] + 0.0
        # limits (`ControlSystem.applied`)
        for k in range(m):
            u[k] = ucmd[k]
        for j in range(ci[C_NSTATIC]):
            k = ci[ci[C_ISTATIC] + j]
            f0 = ci[C_FSTATIC] + 2 * j
            u[k] = _clip(u[k], cf[f0], cf[f0 + 1])
        for j in range(ci[C_NDYN]):
            u[ci[ci[C_IDYN] + j]] = y[n + j]

    @njit(cache=True, inline="always")
    def _fixed_controls(ci):
        """True if the controls are the same at every time and state: constant programs only, no schedule,
        feedback law or actuator with dynamics."""
        if ci[C_NSCHED] != 0 or ci[C_NFB] != 0 or ci[C_NDYN] != 0:
            return False
        for p in range(ci[C_NPART]):
            if ci[ci[C_IPART] + 4 * p] != K_CONSTANT:
                return False
        return True

    @njit(cache=True, inline="always")
    def _closed_loop(t, y, eng, ci, cf, iv, fv, out, u, ucmd, xc, work, fixed):
        """The body of `closed_loop_rhs`, inlined (numba IR) into its callers. `fixed`: u already holds the
        controls (`_fixed_controls`), which are then not computed again."""
        n = ci[C_N]
        code = RHS_OK
        fcl = ci[C_FCLAMP]
        for k in range(n):
            v = y[k]
            c = _clip(v, cf[fcl + k], cf[fcl + n + k])
            if c != v:
                code = RHS_CLAMPED
            xc[k] = c
        if code == RHS_CLAMPED:              # `integrate._SingleRun.rhs`: x = clip(x) + (x - x)
            for k in range(n):
                xc[k] = xc[k] + 0.0
        if not fixed:
            _controls(t, y, xc, eng, ci, cf, u, ucmd)
        if not _inside_inline(xc, u, iv, fv):
            return RHS_GENERAL
        _point_inline(xc, u, out, work, iv, fv)      # it writes out[:n] only
        # the actuator rates (`ControlSystem.actuator_rhs`)
        for j in range(ci[C_NDYN]):
            k = ci[ci[C_IDYN] + j]
            f0 = ci[C_FDYN] + 4 * j
            c = _clip(ucmd[k], cf[f0], cf[f0 + 1])
            out[n + j] = _clip((c - y[n + j]) / cf[f0 + 2], -cf[f0 + 3], cf[f0 + 3])
        return code

    @njit(cache=True)
    def closed_loop_rhs(t, y, eng, ci, cf, iv, fv, out, u, ucmd, xc, work):
        """out = (f(x, u), actuator rates) at time t (already inside its segment) for y = (x, actuator
        states) and engagement flags eng; u, ucmd (m,), xc (n,), work (N_WORK,) scratch. Returns
        RHS_OK, RHS_CLAMPED or RHS_GENERAL (nothing done)."""
        return _closed_loop(t, y, eng, ci, cf, iv, fv, out, u, ucmd, xc, work, False)



# ----------------------------------------------------------------------------------------------------
# ----------------------------------------------------------------------------------------------------
# Batches: every trajectory integrated on its own with its own step, as `integrate_batch._BatchRun`
# steps each row (the same tableau, error norm, step-size rule, first stage carried over, segment ends,
# range stops, clamping, feedback engagement after each step and samples inside a step), in one
# compiled loop over the trajectories. Two embedded pairs (`tableaus`): Dormand-Prince 5(4) ("dopri5") and
# Dormand-Prince 8(5,3) ("dop853", the pair and step-size control of Hairer's DOP853).

# (the per-trajectory counters N_* and BATCH_ROWS: `layout.py`)

if AVAILABLE:
    @njit(cache=True)
    def _holds(op, v, threshold):
        if op == 0:
            return v >= threshold
        if op == 1:
            return v > threshold
        if op == 2:
            return v <= threshold
        return v < threshold

    @njit(cache=True, inline="always")
    def _update_engaged(y, eng, ci, cf):
        """`ControlSystem.update_engaged` of one trajectory in place; True if a flag changed."""
        changed = False
        for j in range(ci[C_NFB]):
            h = ci[C_IFB] + FB_I * j
            if ci[h + 2] == 0:
                continue
            now = _holds(ci[h + 3], y[ci[h + 5]], cf[ci[C_FFB] + FB_F * j + 2])
            new = (eng[j] or now) if ci[h + 4] == 1 else now
            if new != eng[j]:
                changed = True
                eng[j] = new
        return changed

    @njit(cache=True)
    def _stage_time(t, dt, seg_last):
        """`integrate_batch._tclip`: seg_last is the last float before the segment end."""
        return min(t + dt, seg_last)

    # The integrator runs without numba's reference counting (`_nrt=False`), which otherwise counts the
    # references of every array handed from function to function at each evaluation of f: every function it
    # calls with arrays is inlined into it, and its scratch arrays are made by its callers. The closed loop
    # (the whole model) is inlined at one place only: every evaluation of a step (its first stage unless
    # carried over, the stages, then dop853's f at the new state) goes through that place, so that the model
    # is compiled once into it. The stage sums run over the stages outside and the states inside (each state's
    # sum term by term in the order of the stages, so the numbers are those of a sum per state). With `high` a
    # constant in each pair's kernel, these took 60 s F-4 flights from about 600 to about 1000 trajectories/s
    # (`benchmarks/bench_batch_sim.py`), with the same results to the last bit.
    @njit(cache=True, _nrt=False)
    def _rk_batch(high, Y, eng, active, t_cur, cuts, rtol, atol, h0, h_max, max_steps, stop_lo, stop_hi,
                  ci, cf, iv, fv, sample_t, samples, status, stop_var, counts, rows_lo, rows_hi, beta,
                  K, y, ys, ynew, kk, u, ucmd, xc, work, e):
        """`dopri5_batch` (high False) or `dop853_batch` (high True; `beta` of its step-size control);
        scratch K (7 or 13, ny), y, ys, ynew, kk (ny,), u, ucmd (m,), xc (n,), work (N_WORK,), e (flags,)."""
        N, ny = Y.shape
        n = stop_lo.shape[0]
        M = sample_t.shape[0]
        n_stages = 12 if high else 7
        fixed = _fixed_controls(ci)
        if fixed:                                    # the controls once: they depend on nothing
            _controls(0.0, y, xc, e, ci, cf, u, ucmd)
        expo = 0.125 - 0.2 * beta
        for r in range(rows_lo, rows_hi):
            if not active[r]:                        # stopped at the start: its samples are X0
                for q in range(1, M):
                    for k in range(n):
                        samples[q, r, k] = Y[r, k]
                continue
            for k in range(ny):
                y[k] = Y[r, k]
            for j in range(e.shape[0]):
                e[j] = eng[r, j]
            t = t_cur[r]
            h = min(h0, h_max)
            nxt = 1
            steps = 0
            stopped = False
            err_old = 1e-4
            refused = False
            for seg_end in cuts:
                if stopped:
                    break
                k1_valid = False
                seg_last = np.nextafter(seg_end, -np.inf)
                while t < seg_end - 1e-12 and steps < max_steps:
                    steps += 1
                    hh = min(h, seg_end - t)
                    # the evaluations of this step: s = 0 (unless carried over), the stages up to
                    # n_stages - 1, the error estimate, then (dop853, accepted inside the range) s = 12
                    s = 1 if k1_valid else 0
                    outcome = 0                      # 1 refused, 2 left the range, 3 accepted
                    accepted = False
                    while outcome == 0:
                        if s == 0:
                            for k in range(ny):
                                ys[k] = y[k]
                            ts = _stage_time(t, 0.0, seg_last)
                        elif s == 12:
                            for k in range(ny):
                                ys[k] = ynew[k]
                            ts = _stage_time(t, hh, seg_last)
                        else:                        # y + hh sum_j A[s, j] K[j], zero entries skipped,
                            for k in range(ny):      # term by term in the order of j
                                ys[k] = 0.0
                            for j in range(s):
                                a = D8_A[s, j] if high else DP_A[s, j]
                                if a != 0.0:
                                    w = hh * a
                                    for k in range(ny):
                                        ys[k] = ys[k] + w * K[j, k]
                            for k in range(ny):
                                ys[k] = y[k] + ys[k]
                            ts = _stage_time(t, (D8_C[s] if high else DP_C[s]) * hh, seg_last)
                        code = _closed_loop(ts, ys, e, ci, cf, iv, fv, kk, u, ucmd, xc, work, fixed)
                        counts[r, N_RHS] += 1
                        if code == RHS_GENERAL:
                            return -1 - r
                        counts[r, N_CLAMPED] += code == RHS_CLAMPED
                        for k in range(ny):
                            K[s, k] = kk[k]
                        k1_valid = True
                        if s == 12:
                            outcome = 3
                        elif s < n_stages - 1:
                            s += 1
                        elif high:
                            sq5 = 0.0
                            sq3 = 0.0
                            for k in range(ny):
                                acc = 0.0
                                er5 = 0.0
                                er3 = 0.0
                                for q in range(12):
                                    acc = acc + D8_B[q] * K[q, k]
                                    er5 = er5 + D8_E5[q] * K[q, k]
                                    er3 = er3 + D8_E3[q] * K[q, k]
                                ynew[k] = y[k] + hh * acc
                                sc = atol + rtol * max(abs(y[k]), abs(ynew[k]))
                                sq5 += (hh * er5 / sc) ** 2
                                sq3 += (hh * er3 / sc) ** 2
                            den = sq5 + 0.01 * sq3
                            en = sq5 / math.sqrt(den * ny) if den > 0 else 0.0
                            f11 = en ** expo
                            if not en <= 1.0:
                                h = min(hh / min(1.0 / D8_SHRINK, f11 / D8_SAFE), h_max)
                                refused = True
                                outcome = 1          # refused: the same first stage, a smaller step
                            else:
                                fac = max(1.0 / D8_GROW, min(1.0 / D8_SHRINK, f11 / err_old ** beta / D8_SAFE))
                                h = hh / fac
                                if refused:
                                    h = min(h, hh)
                                h = min(h, h_max)
                                err_old = max(en, 1e-4)
                                refused = False
                                s = 12
                                accepted = True
                        else:
                            sq = 0.0
                            for k in range(ny):
                                acc = 0.0
                                for q in range(6):
                                    acc = acc + DP_B[q] * K[q, k]
                                ynew[k] = y[k] + hh * acc
                                er = 0.0
                                for q in range(7):
                                    er = er + DP_E[q] * K[q, k]
                                er = hh * er
                                sc = atol + rtol * max(abs(y[k]), abs(ynew[k]))
                                sq += (er / sc) ** 2
                            en = math.sqrt(sq / ny)
                            fac = min(max(0.9 * (en if en > 0 else 1e-10) ** -0.2, 0.2), 5.0)
                            h = min(hh * fac, h_max)
                            outcome = 3 if en <= 1.0 else 1
                            accepted = outcome == 3
                        if accepted:
                            for k in range(n):       # a step that leaves the range stops before its f
                                if not (stop_lo[k] <= ynew[k] <= stop_hi[k]):
                                    status[r] = 1
                                    stop_var[r] = k
                                    outcome = 2
                                    break
                            accepted = False
                    if outcome == 1:
                        continue                     # refused: the same first stage, a smaller step
                    if outcome == 2:                 # stops at its last state inside the range
                        stopped = True
                        break
                    fl = 12 if high else 6           # the next step's first stage
                    t_new = t + hh
                    while nxt < M and sample_t[nxt] <= t_new + 1e-12:
                        w = (sample_t[nxt] - t) / max(t_new - t, 1e-300)
                        if high:                     # cubic Hermite on the states and slopes at both ends
                            w1 = 1.0 - w
                            a0, a1 = (1.0 + 2.0 * w) * w1 * w1, w * w * (3.0 - 2.0 * w)
                            b0, b1 = hh * w * w1 * w1, -hh * w * w * w1
                            for k in range(n):
                                samples[nxt, r, k] = a0 * y[k] + b0 * K[0, k] + a1 * ynew[k] + b1 * K[12, k]
                        else:
                            for k in range(n):
                                samples[nxt, r, k] = (1 - w) * y[k] + w * ynew[k]
                        nxt += 1
                    for k in range(ny):
                        K[0, k] = K[fl, k]
                    t = t_new
                    for k in range(ny):
                        y[k] = ynew[k]
                    if _update_engaged(y, e, ci, cf):
                        k1_valid = False
            for k in range(ny):
                Y[r, k] = y[k]
            for j in range(e.shape[0]):
                eng[r, j] = e[j]
            t_cur[r] = t
            counts[r, N_STEPS] = steps
            while nxt < M:                           # frozen (stopped) or at the end: the last state
                for k in range(n):
                    samples[nxt, r, k] = y[k]
                nxt += 1
        return 0

    # one kernel per pair, each compiled for its own pair (the flag `high` a constant in each)
    @njit(cache=True)
    def dopri5_batch(Y, eng, active, t_cur, cuts, rtol, atol, h0, h_max, max_steps, stop_lo, stop_hi,
                     ci, cf, iv, fv, sample_t, samples, status, stop_var, counts, rows_lo, rows_hi):
        """Integrate rows rows_lo .. rows_hi - 1 of Y (N, n + n_act) in place from t_cur to the last of
        `cuts` (the segment ends) by Dormand-Prince 5(4). Returns 0, or the row whose evaluation left the
        tables (-1 - row; the caller then raises through the Python chain). `samples` (M, N, n) on the times
        `sample_t` (empty: none), linear inside a step; status 1 and stop_var (state index) where a row left
        [stop_lo, stop_hi]; counts (N, 3)."""
        ny, n, m = Y.shape[1], stop_lo.shape[0], ci[C_M]
        return _rk_batch(False, Y, eng, active, t_cur, cuts, rtol, atol, h0, h_max, max_steps, stop_lo, stop_hi,
                         ci, cf, iv, fv, sample_t, samples, status, stop_var, counts, rows_lo, rows_hi, 0.0,
                         np.empty((13, ny)), np.empty(ny), np.empty(ny), np.empty(ny), np.empty(ny), np.empty(m),
                         np.empty(m), np.empty(n), np.empty(N_WORK), np.empty(eng.shape[1], np.bool_))

    @njit(cache=True)
    def dop853_batch(Y, eng, active, t_cur, cuts, rtol, atol, h0, h_max, max_steps, stop_lo, stop_hi,
                     ci, cf, iv, fv, sample_t, samples, status, stop_var, counts, rows_lo, rows_hi):
        """`dopri5_batch` by Dormand-Prince 8(5,3) with DOP853's error norm and step-size control (beta
        D8_BETA); samples by the cubic Hermite interpolant of the states and f at both ends of a step."""
        ny, n, m = Y.shape[1], stop_lo.shape[0], ci[C_M]
        return _rk_batch(True, Y, eng, active, t_cur, cuts, rtol, atol, h0, h_max, max_steps, stop_lo, stop_hi,
                         ci, cf, iv, fv, sample_t, samples, status, stop_var, counts, rows_lo, rows_hi, D8_BETA,
                         np.empty((13, ny)), np.empty(ny), np.empty(ny), np.empty(ny), np.empty(ny), np.empty(m),
                         np.empty(m), np.empty(n), np.empty(N_WORK), np.empty(eng.shape[1], np.bool_))
