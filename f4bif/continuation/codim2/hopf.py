"""Hopf (HB) curves in two parameters: the standard augmented system f = 0, f_x q = i omega q, c^H q = 1.

Unknowns y = (x, Re q, Im q, omega, p_a, p_b) in R^(3n+3), equations in R^(3n+2):
f = 0, A qr + omega qi = 0, A qi - omega qr = 0, Re(c^H q) = 1, Im(c^H q) = 0, with A = f_x and the
phase vector c refreshed to the current q at each accepted point (the current point keeps satisfying
the new normalisation). Codim-2 test functions along the curve: Bogdanov-Takens (BT, omega = 0),
zero-Hopf (ZH, det f_x = 0), generalised Hopf (GH, first Lyapunov coefficient l1 = 0) and double Hopf
(HH, a second pair +-i omega2).
"""

from __future__ import annotations

import numpy as np

from ..lyapunov import first_lyapunov
from ..system import ODESystem
from . import compiled
from .common import TwoPar, dir_jacobians, sum_pairs_product


class HopfProblem(TwoPar):
    """Hopf-curve defining system; `omega0` picks the pair (nearest +i omega0; default: the pair with
    the smallest |Re|)."""

    kind = "HB curve"

    def __init__(self, system: ODESystem, x0, par0, free: tuple, omega0: float | None = None):
        n = system.n
        super().__init__(system, par0, free, n_extra=2 * n + 1)
        x0 = np.asarray(x0, dtype=float)
        w, V = np.linalg.eig(system.dfdx(x0, self.par0))
        up = np.nonzero(w.imag > 1e-12)[0]
        if up.size == 0:
            raise ValueError("no complex eigenvalue pair at the start point of a Hopf curve")
        if omega0 is None:
            k = up[np.argmin(np.abs(w[up].real))]
        else:
            k = up[np.argmin(np.abs(w[up] - 1j * omega0))]
        q = V[:, k] / np.linalg.norm(V[:, k])
        self.c = q.copy()                      # c^H q = 1 with |q| = 1
        self.y0 = self.pack(x0, np.concatenate([q.real, q.imag, [w[k].imag]]),
                            self.par0[self.ia], self.par0[self.ib])
        # a compiled system: G, G_y, the corrector step and l1 as compiled calls
        self.kernels = compiled.kernels(system)
        self._fast = compiled.functions(self, self.kernels) if self.kernels is not None else None
        self._last_eigs = (None, None)

    def q(self, y) -> tuple[np.ndarray, np.ndarray, float]:
        n = self.n
        e = self.extra(y)
        return e[:n], e[n:2 * n], float(e[2 * n])

    def G(self, y) -> np.ndarray:
        if self._fast is not None:
            return self._fast[0](y)
        x, par = self.x(y), self.par(y)
        qr, qi, om = self.q(y)
        A = self.system.dfdx(x, par)
        f = np.asarray(self.system.f(x, par), dtype=float)
        cr, ci = self.c.real, self.c.imag
        return np.concatenate([f, A @ qr + om * qi, A @ qi - om * qr,
                               [cr @ qr + ci @ qi - 1.0, cr @ qi - ci @ qr]])

    def jac(self, y) -> np.ndarray:
        if self._fast is not None:
            return self._fast[1](y)
        n = self.n
        x, par = self.x(y), self.par(y)
        qr, qi, om = self.q(y)
        A = self.system.dfdx(x, par)
        fp = self.fp2(self.system.dfdp(x, par))
        Dxr, Dpr = dir_jacobians(self.system, x, par, qr)
        Dxi, Dpi = dir_jacobians(self.system, x, par, qi)
        I, Z = np.eye(n), np.zeros((n, n))
        z1 = np.zeros((n, 1))
        cr, ci = self.c.real, self.c.imag
        rows = [
            np.hstack([A, Z, Z, z1, fp]),
            np.hstack([Dxr, A, om * I, qi[:, None], self.fp2(Dpr)]),
            np.hstack([Dxi, -om * I, A, -qr[:, None], self.fp2(Dpi)]),
            np.concatenate([np.zeros(n), cr, ci, [0.0, 0.0, 0.0]])[None, :],
            np.concatenate([np.zeros(n), -ci, cr, [0.0, 0.0, 0.0]])[None, :],
        ]
        return np.vstack(rows)

    def refresh(self, y) -> None:
        qr, qi, _ = self.q(y)
        q = qr + 1j * qi
        nq = np.vdot(q, q).real
        if np.isfinite(nq) and nq > 0:
            self.c = q / nq                   # c^H q = 1 still holds at y

    # ------------------------------------------------------------------ codim-2 tests
    def _eigs(self, y):
        key = np.asarray(y, dtype=float).tobytes()
        if self._last_eigs[0] != key:            # the ZH and HH tests at the same point share them
            ev = (compiled.eigenvalues(self, y) if self.kernels is not None
                  else np.linalg.eigvals(self.system.dfdx(self.x(y), self.par(y))))
            self._last_eigs = (key, ev)
        return self._last_eigs[1]

    def bt_test(self, y) -> float:
        """omega (zero at a Bogdanov-Takens point, where the Hopf curve ends on a fold curve)."""
        return self.q(y)[2]

    def zh_test(self, y) -> float:
        """det f_x scaled: Prod l / (1 + |l|) (a real eigenvalue crosses zero at zero-Hopf)."""
        ev = self._eigs(y)
        return float(np.prod(ev / (1.0 + np.abs(ev))).real)

    def gh_test(self, y) -> float:
        """First Lyapunov coefficient (zero at a generalised Hopf / Bautin point)."""
        _, _, om = self.q(y)
        if abs(om) < 1e-8:
            return np.nan
        if self.kernels is not None:
            return float(self.kernels["first_lyapunov"](np.ascontiguousarray(self.x(y), dtype=float),
                                                        self.par(y), abs(om)))
        return first_lyapunov(self.system, self.x(y), self.par(y), abs(om))

    def hh_test(self, y) -> float:
        """Sums of pairs of the eigenvalues other than the Hopf pair (zero at a double Hopf point)."""
        ev = self._eigs(y)
        if ev.size < 4:
            return 1.0
        om = abs(self.q(y)[2])
        k1 = int(np.argmin(np.abs(ev - 1j * om)))
        k2 = int(np.argmin(np.abs(ev + 1j * om)))
        return sum_pairs_product(np.delete(ev, sorted({k1, k2})))

    def tests(self) -> dict:
        return {"BT": self.bt_test, "ZH": self.zh_test, "GH": self.gh_test, "HH": self.hh_test}

    def point_data(self, y) -> dict:
        qr, qi, om = self.q(y)
        return {"frequency": abs(om), "eigenvector": qr + 1j * qi}
