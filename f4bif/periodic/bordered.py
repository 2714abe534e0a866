"""Defining systems of curves of cycle bifurcations in two parameters, on the collocation discretisation.

Unknowns z = (U, T, p_a, p_b) (and the NS angle theta), with U the NTST*NCOL+1 node values as in
`Collocation`. Equations: the collocation residuals, periodicity u(0) = u(1), the integral phase condition
and the defining condition (two real equations for NS):

- LPC, PD, NS: g = 0 (for NS: Re g = 0 and Im g / sin(theta) = 0), g the last component of the solution
  of the bordered system

      [ J(theta)  b ] [ v ]   [ 0 ]
      [ c^T       0 ] [ g ] = [ 1 ],

  where J(theta) is the Jacobian of (collocation, boundary condition e^{i theta} v(0) - v(1), phase)
  with respect to (U, T): the linearised collocation operator v' - T f_x v - v_T f with its T column
  and the phase row. J(theta) is singular exactly when e^{i theta} is a Floquet multiplier (for
  theta = 0: when the trivial multiplier is double, a fold of cycles; the T column and the phase row
  remove the trivial multiplier from the count). LPC: theta = 0; PD: theta = pi; NS: theta an unknown
  and v, g complex (minimally augmented systems, as MatCont's LPC, PD and NS curves of cycles).
  For PD and NS the phase row of J(theta) is <v(0), q> with q the vector field at u(0) of the last
  accepted orbit (a fixed row, as the borders).
  The borders b, c are refreshed to the left and right null vectors at every accepted point.
  Derivatives: g_z = -w^T J_z v with w^T the last row of the inverse (w from the transposed system);
  J_z v is the second derivative of f along v, one central difference of the exact (complex-step or the
  system's own) Jacobians along v at every collocation point, as the equilibrium codim-2 curves do.
- T (fixed period): g = T - T0, for the curves of orbits of one large period that approximate a
  homoclinic orbit.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.collocation import Collocation, Mesh

# Central-difference step on the exact Jacobians along a unit direction, relative to 1 + max|x|
H2 = 1e-5
NULL_ITERATIONS = 3     # inverse iterations for the initial borders
SIN_MIN = 1e-10         # |sin(theta)| used at theta within 1e-10 of 0 or pi


def _real_part(v: np.ndarray) -> np.ndarray:
    """Re(v e^{i phi}) / |.|, phi maximising the norm of the real part (v itself when real)."""
    if np.iscomplexobj(v):
        v = np.real(v * np.exp(-0.5j * np.angle(np.sum(v * v))))
    return np.asarray(v, dtype=float) / np.linalg.norm(v)


class CurveSystem:
    """The defining system of one kind ('LPC', 'PD', 'NS' or 'T') on one mesh, free parameters ia, ib."""

    def __init__(self, rhs: BatchedRHS, mesh: Mesh, ia: int, ib: int, par0: np.ndarray, kind: str,
                 period0: float | None = None):
        if kind not in ("LPC", "PD", "NS", "T"):
            raise ValueError(f"unknown curve kind {kind!r}")
        self.rhs, self.ia, self.ib, self.kind = rhs, int(ia), int(ib), kind
        self.par0 = np.array(par0, dtype=float, copy=True)
        self.n = rhs.n
        self.period0 = period0
        self.b = self.c = None
        self.q = None
        self.set_mesh(mesh)

    # ---- layout -----------------------------------------------------------------------------------
    def set_mesh(self, mesh: Mesh) -> None:
        self.mesh = mesh
        self.col = Collocation(self.rhs, mesh, self.ia)
        self.nU = self.col.nU
        self.N = self.nU + 3 + (self.kind == "NS")
        self.n_eq = self.N - 1
        self._pattern()

    @property
    def complex(self) -> bool:
        return self.kind == "NS"

    def split(self, z):
        """(U, T, p_a, p_b, theta)"""
        nU = self.nU
        return (z[:nU].reshape(-1, self.n), float(z[nU]), float(z[nU + 1]), float(z[nU + 2]), self.theta(z))

    def theta(self, z) -> float:
        if self.kind == "NS":
            return float(z[self.nU + 3])
        return np.pi if self.kind == "PD" else 0.0

    def join(self, U, T, pa, pb, theta=None) -> np.ndarray:
        out = [np.ravel(U), [T, pa, pb]]
        if self.kind == "NS":
            out.append([theta])
        return np.concatenate(out)

    def par(self, z) -> np.ndarray:
        p = self.par0.copy()
        p[self.ia], p[self.ib] = z[self.nU + 1], z[self.nU + 2]
        return p

    # ---- the collocation part ---------------------------------------------------------------------
    def _colloc(self, z, gph, Uref):
        """Residual (nU + 1) and the pieces of its Jacobian at z."""
        col, n, m = self.col, self.n, self.mesh
        U, T, pa, pb, _ = self.split(z)
        par = self.par(z)
        ucol, dcol = col.at_points(U)
        X = ucol.reshape(-1, n)
        f, A, Ba = self.rhs.f_jac(X, par, self.ia)
        Bb = self.rhs.f_par(X, par, self.ib)
        A4 = A.reshape(m.ntst, m.ncol, n, n)
        blk = (col.D[None, :, :, None, None] / m.h[:, None, None, None, None]) * np.eye(n) \
            - T * col.L[None, :, :, None, None] * A4[:, :, None, :, :]
        r = np.concatenate([(dcol.reshape(-1, n) - T * f).ravel(), U[0] - U[-1], [np.sum(gph * (U - Uref))]])
        return dict(U=U, T=T, par=par, X=X, f=f, A=A, Ba=Ba, Bb=Bb, blk=blk, r=r)

    def _pattern(self) -> None:
        """Row and column indices of the collocation part (blocks, T column, periodicity, phase row)."""
        col, n, nU = self.col, self.n, self.nU
        nc = col.n_colloc
        rr = np.arange(nc)
        ci = np.arange(n)
        self._rows = np.concatenate([col._blk_rows, rr, nc + ci, nc + ci, np.full(nU, nc + n)])
        self._cols = np.concatenate([col._blk_cols, np.full(nc, nU), ci, nU - n + ci, np.arange(nU)])
        self._rr = rr
        # J(theta) of PD and NS: the phase row is <v(0), q> (q: f at u(0) of the last accepted orbit)
        self._rows_op = np.concatenate([self._rows[:-nU], np.full(n, nc + n)])
        self._cols_op = np.concatenate([self._cols[:-nU], ci])

    def _colloc_values(self, lin, gph, lam=1.0):
        n = self.n
        return [lin["blk"].ravel(), -lin["f"].ravel(), np.full(n, lam), -np.ones(n), gph.ravel()]

    def _colloc_jacobian(self, lin, gph, extra_rows=None):
        """Sparse Jacobian (collocation, periodicity, phase rows, then the dense `extra_rows`) x N."""
        nU, nc, T = self.nU, self.col.n_colloc, lin["T"]
        rows = [self._rows, self._rr, self._rr]
        cols = [self._cols, np.full(nc, nU + 1), np.full(nc, nU + 2)]
        vals = self._colloc_values(lin, gph) + [(-T * lin["Ba"]).ravel(), (-T * lin["Bb"]).ravel()]
        m = nU + 1
        if extra_rows is not None:
            k = extra_rows.shape[0]
            rows.append(np.repeat(np.arange(m, m + k), self.N))
            cols.append(np.tile(np.arange(self.N), k))
            vals.append(extra_rows.ravel())
            m += k
        return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(m, self.N))

    # ---- the bordered test ------------------------------------------------------------------------
    def _lam(self, theta):
        return {"LPC": 1.0, "PD": -1.0}.get(self.kind, np.exp(1j * theta))

    def _operator(self, lin, gph, theta, border: bool = True):
        """J(theta): the (U, T) columns of the collocation Jacobian with the boundary rows
        e^{i theta} v(0) - v(1), bordered by b and c (size nU + 2) or not (nU + 1). Its phase row: the
        integral phase condition for LPC, <v(0), q> for PD and NS (q the vector field at u(0) of the last
        accepted orbit: with the integral row, the function v = u'(t) (t - 1/2) would be a null vector
        of the PD operator of an orbit of constant speed)."""
        nU = self.nU
        if self.kind == "LPC":
            rows, cols = [self._rows], [self._cols]
            vals = self._colloc_values(lin, gph)
        else:
            rows, cols = [self._rows_op], [self._cols_op]
            vals = self._colloc_values(lin, gph, self._lam(theta))[:-1] + [self.q]
        size = nU + 1
        if border:
            ar = np.arange(nU + 1)
            rows += [ar, np.full(nU + 1, nU + 1)]
            cols += [np.full(nU + 1, nU + 1), ar]
            vals += [self.b, self.c]
            size = nU + 2
        v = np.concatenate([np.asarray(x, dtype=self._dtype()) for x in vals])
        return sp.csc_matrix((v, (np.concatenate(rows), np.concatenate(cols))), shape=(size, size))

    def _dtype(self):
        return complex if self.kind == "NS" else float

    def init_borders(self, z, Uref=None) -> None:
        """Borders b, c from the left and right near-null vectors of J(theta) at z (inverse iteration)."""
        Uref = self.split(z)[0] if Uref is None else Uref
        gph = self.col.phase_gradient(Uref)
        self.set_q(z)
        lin = self._colloc(z, gph, Uref)
        Jop = self._operator(lin, gph, self.theta(z), border=False)
        size = Jop.shape[0]
        try:
            lu = splu(Jop)
        except RuntimeError:             # exactly singular: shift it off the null space
            lu = splu((Jop + 1e-12 * sp.identity(size, format="csc")).tocsc())
        rng = np.random.default_rng(7)
        v = rng.standard_normal(size).astype(self._dtype())
        w = rng.standard_normal(size).astype(self._dtype())
        if self.complex:
            v = v + 1j * rng.standard_normal(size)
            w = w + 1j * rng.standard_normal(size)
        for _ in range(NULL_ITERATIONS):
            v = lu.solve(v)
            v = v / np.linalg.norm(v)
            w = lu.solve(w, trans="T")
            w = w / np.linalg.norm(w)
        self.set_borders(v, w)

    def set_q(self, z) -> None:
        """q = f(u(0)) / |f(u(0))| at z (the phase row of the PD and NS operators)."""
        f0 = np.asarray(self.rhs.f(self.split(z)[0][:1], self.par(z)), dtype=float)[0]
        self.q = f0 / max(float(np.linalg.norm(f0)), 1e-300)

    def set_borders(self, v, w) -> None:
        """Real borders c, b: the real parts of v and w, each turned in the complex plane so that its real
        part is largest, normalised (real v, w: c = v / |v|, b = w / |w|). Real borders make the NS test
        g(e^{-i theta}) the conjugate of g(e^{i theta}), so that Im g / sin(theta) is smooth."""
        self.c = _real_part(v)
        self.b = _real_part(w)

    def bordered(self, lin, gph, theta):
        """(g, v, w) of the bordered system at the linearisation `lin` and angle theta."""
        B = self._operator(lin, gph, theta)
        lu = splu(B)
        e = np.zeros(B.shape[0], dtype=self._dtype())
        e[-1] = 1.0
        vg = lu.solve(e)
        wh = lu.solve(e, trans="T")
        return vg[-1], vg[:-1], wh[:-1]

    def _second(self, X, par, V):
        """d/de of (A, B_a, B_b) at X + e V (V real (M, n)), one central difference of the exact Jacobians."""
        scale = float(np.max(np.abs(V)))
        if scale == 0.0:
            M, n = X.shape
            return np.zeros((M, n, n)), np.zeros((M, n)), np.zeros((M, n))
        h = H2 * (1.0 + float(np.max(np.abs(X)))) / scale
        XX = np.concatenate([X + h * V, X - h * V])
        _, A, Ba = self.rhs.f_jac(XX, par, self.ia)
        Bb = self.rhs.f_par(XX, par, self.ib)
        M = X.shape[0]
        d = lambda Y: (Y[:M] - Y[M:]) / (2 * h)
        return d(A), d(Ba), d(Bb)

    def test_gradient(self, lin, v, w, theta):
        """dg/dz (N,) of the bordered test at the linearisation `lin` (complex for NS)."""
        col, n, m = self.col, self.n, self.mesh
        nU, nc = self.nU, col.n_colloc
        vU = v[:nU].reshape(-1, n)
        vT = v[nU]
        vcol, _ = col.at_points(vU)
        V = vcol.reshape(-1, n)
        Wc = w[:nc].reshape(-1, n)
        X, par, T = lin["X"], lin["par"], lin["T"]
        A, Ba, Bb = lin["A"], lin["Ba"], lin["Bb"]
        Q, Pa, Pb = self._second(X, par, V.real)
        if self.complex and np.any(V.imag):
            Qi, Pai, Pbi = self._second(X, par, V.imag)
            Q, Pa, Pb = Q + 1j * Qi, Pa + 1j * Pai, Pb + 1j * Pbi
        cU = T * np.einsum("mlk,ml->mk", Q, Wc) + vT * np.einsum("mlk,ml->mk", A, Wc)      # (M, n)
        cU = cU.reshape(m.ntst, m.ncol, n)
        gU = np.zeros((m.n_nodes, n), dtype=cU.dtype)
        idx = np.arange(m.ntst)[:, None] * m.ncol + np.arange(m.ncol + 1)[None, :]
        np.add.at(gU, idx, np.einsum("kj,ikc->ijc", col.L, cU))
        gT = np.sum(Wc * np.einsum("mlk,mk->ml", A, V))
        ga = np.sum(Wc * (T * Pa + vT * Ba))
        gb = np.sum(Wc * (T * Pb + vT * Bb))
        out = [gU.ravel(), [gT, ga, gb]]
        if self.kind == "NS":
            lam = np.exp(1j * theta)
            out.append([-np.sum(w[nc:nc + n] * (1j * lam * vU[0]))])
        return np.concatenate(out)

    # ---- the whole system -------------------------------------------------------------------------
    def linearise(self, z, Uref, gph=None, arc_row=None):
        """Residual (n_eq,), the sparse Jacobian (n_eq x N; with `arc_row` appended as its last row), the
        collocation blocks and (v, w) of the test (None for a fixed-period curve)."""
        gph = self.col.phase_gradient(Uref) if gph is None else gph
        lin = self._colloc(z, gph, Uref)
        extra = [] if arc_row is None else [arc_row]
        if self.kind == "T":
            row = np.zeros(self.N)
            row[self.nU] = 1.0
            J = self._colloc_jacobian(lin, gph, np.vstack([row] + extra))
            return np.append(lin["r"], lin["T"] - self.period0), J, lin["blk"], None
        theta = self.theta(z)
        g, v, w = self.bordered(lin, gph, theta)
        dg = self.test_gradient(lin, v, w, theta)
        if self.kind == "NS":
            # Im g is odd in theta about 0 and pi: H = Im g / sin(theta) keeps the curve regular where the
            # pair e^{+-i theta} meets at +1 or -1 (R1, R2), where Im g = 0 has a second branch theta = 0, pi
            sn = np.sin(theta)
            sn = sn if abs(sn) > SIN_MIN else (SIN_MIN if sn >= 0 else -SIN_MIN)
            H = g.imag / sn
            dH = dg.imag / sn
            dH[self.nU + 3] = (dg.imag[self.nU + 3] - H * np.cos(theta)) / sn
            res = np.concatenate([lin["r"], [g.real, H]])
            rows = [dg.real, dH]
        else:
            res = np.append(lin["r"], float(np.real(g)))
            rows = [np.real(dg)]
        return res, self._colloc_jacobian(lin, gph, np.vstack(rows + extra)), lin["blk"], (v, w)
