"""A brute-force oracle for the normal-form coefficients of f4bif/periodic/normal_forms.py: the Poincare
map of an orbit of a three-dimensional system on the plane through u0 normal to f(u0), integrated to
1e-13 (DOP853 with event location) at a 9 x 9 grid of section points, its derivatives up to third order
from a least-squares polynomial of degree 6 on that grid, and Kuznetsov's formulas for maps; the scale
factor k of the periodic normalisation from central differences of the flow along the monodromy
eigenvector. Slow (a few hundred integrations) and for the tests only."""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-13, 1e-15


def _flow(f, par, x0, t1, **kw):
    return solve_ivp(lambda t, x: f(x, par), (0.0, t1), x0, method="DOP853", rtol=RTOL, atol=ATOL, **kw)


class Oracle:
    def __init__(self, f, u0, T, par, h=0.02, grid=9, degree=6):
        self.f, self.u0, self.T, self.par = f, np.asarray(u0, float), float(T), np.asarray(par, float)
        f0 = np.asarray(f(self.u0, self.par), float)
        self.nhat = f0 / np.linalg.norm(f0)
        Qf, _ = np.linalg.qr(np.column_stack([self.nhat, np.eye(3)]))
        self.Q = Qf[:, 1:3]
        g = np.linspace(-h, h, grid)
        pts = np.array(list(itertools.product(g, g)))
        vals = np.array([self.P(y) for y in pts])
        self.powers = [(i, j) for i in range(degree + 1) for j in range(degree + 1 - i)]
        V = np.column_stack([pts[:, 0] ** i * pts[:, 1] ** j for i, j in self.powers])
        self.coef = np.linalg.lstsq(V, vals, rcond=None)[0]          # (terms, 2)

    def P(self, y):
        x0 = self.u0 + self.Q @ y
        a = _flow(self.f, self.par, x0, 0.5 * self.T).y[:, -1]

        def ev(t, x):
            return float((x - self.u0) @ self.nhat)
        ev.terminal, ev.direction = True, 1.0
        sol = _flow(self.f, self.par, a, self.T, events=ev)
        return self.Q.T @ (sol.y_events[0][0] - self.u0)

    def deriv(self, i, j):
        """d^{i+j} P / dy1^i dy2^j at 0."""
        return self.coef[self.powers.index((i, j))] * math.factorial(i) * math.factorial(j)

    def forms(self):
        S = np.column_stack([self.deriv(1, 0), self.deriv(0, 1)])
        B = np.zeros((2, 2, 2))
        C = np.zeros((2, 2, 2, 2))
        for a, b in itertools.product(range(2), repeat=2):
            B[:, a, b] = self.deriv((a == 0) + (b == 0), (a == 1) + (b == 1))
            for c in range(2):
                k = (a == 1) + (b == 1) + (c == 1)
                C[:, a, b, c] = self.deriv(3 - k, k)
        return S, B, C

    def coefficients(self, kind):
        """(map coefficient, the periodic normal form's coefficient, multiplier) as in normal_forms.py."""
        S, Bt, Ct = self.forms()
        Bf = lambda u, v: np.einsum("iab,a,b->i", Bt, u, v)
        Cf = lambda u, v, w: np.einsum("iabc,a,b,c->i", Ct, u, v, w)
        w, V = np.linalg.eig(S)
        target = -1.0 if kind == "PD" else (1.0 if kind == "LPC" else w[np.argmax(w.imag)])
        i = int(np.argmin(np.abs(w - target)))
        lam, q = w[i], V[:, i] / np.linalg.norm(V[:, i])
        wl, U = np.linalg.eig(S.T)
        p = U[:, int(np.argmin(np.abs(wl - np.conj(lam))))]
        p = p / np.conj(np.vdot(p, q))
        if kind == "PD":
            q, p, lam = q.real, p.real, lam.real
            cm = np.vdot(p, Cf(q, q, q)) / 6 + 0.5 * np.vdot(p, Bf(q, np.linalg.solve(np.eye(2) - S, Bf(q, q))))
        else:
            qb = q.conj()
            c1 = 0.5 * np.vdot(p, Cf(q, q, qb) + 2 * Bf(q, np.linalg.solve(np.eye(2) - S, Bf(q, qb)))
                               + Bf(qb, np.linalg.solve(lam * lam * np.eye(2) - S, Bf(q, q))))
            cm = np.exp(-1j * np.angle(lam)) * c1
        # k: Q^T v(0) = k q, v(0) the monodromy eigenvector with int_0^T |Phi(t) v(0)|^2 dt = 1
        he = 1e-6
        M = np.column_stack([(_flow(self.f, self.par, self.u0 + he * e, self.T).y[:, -1]
                              - _flow(self.f, self.par, self.u0 - he * e, self.T).y[:, -1]) / (2 * he)
                             for e in np.eye(3)])
        wM, VM = np.linalg.eig(M)
        e = VM[:, int(np.argmin(np.abs(wM - lam)))]
        ts = np.linspace(0.0, self.T, 2001)
        norm2 = np.zeros(ts.size)
        for part in ([e.real, e.imag] if np.iscomplexobj(e) else [e]):
            if not np.any(part):
                continue
            a = _flow(self.f, self.par, self.u0 + he * part, self.T, t_eval=ts).y
            b = _flow(self.f, self.par, self.u0 - he * part, self.T, t_eval=ts).y
            norm2 += np.sum(((a - b) / (2 * he)) ** 2, axis=0)
        dt = ts[1] - ts[0]
        integral = dt / 3 * (norm2[0] + norm2[-1] + 4 * norm2[1:-1:2].sum() + 2 * norm2[2:-1:2].sum())
        e = e / np.sqrt(integral)
        k = np.vdot(q, self.Q.T @ e)
        if kind == "PD":
            return float(np.real(cm)), float(-np.real(cm) * np.real(k) ** 2 / self.T), lam
        return complex(cm), float(np.real(cm) * abs(k) ** 2 / self.T), lam
