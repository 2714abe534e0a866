"""First Lyapunov coefficient of a Hopf point from the exact Jacobian and its directional derivatives."""

from __future__ import annotations

import numpy as np

from .system import ODESystem

# Central-difference steps on the exact Jacobian along unit directions (absolute: relative steps would be
# too coarse when |x| is dominated by a large state such as V in m/s):
# B (one difference): truncation ~h^2, rounding ~eps/h  -> ~1e-10 relative with h = 1e-5;
# C (two differences): truncation ~h^2, rounding ~eps/h^2 -> ~1e-8 relative with h = 1e-4.
H_B = 1e-5
H_C = 1e-4


def _split(v: np.ndarray) -> list[tuple[complex, np.ndarray]]:
    """v = sum c_k e_k with real e_k (drops zero parts)."""
    out = []
    if np.any(v.real != 0):
        out.append((1.0, v.real.copy()))
    if np.any(v.imag != 0):
        out.append((1j, v.imag.copy()))
    return out


class Derivatives:
    """Multilinear forms B(u, v) = f_xx[u, v] and C(u, v, w) = f_xxx[u, v, w] at (x, par).

    Both are built from the system's exact Jacobian: B(u, v) = d/de J(x + e v) u and
    C(u, v, w) = d^2/(de1 de2) J(x + e1 v + e2 w) u, by central differences (steps H_B, H_C along unit
    directions); complex arguments are handled by multilinearity over their real and imaginary parts.
    A system with `dir_jacobians(x, par, v)` / `dir2_jacobian(x, par, v, w)` (exact d(f_x v)/dx and
    d^2(f_x)/dx^2 [v, w], e.g. `compiled_system.system_from_expressions`) gives them exactly instead (a
    `compiled_system` with a given `jac`: B exactly, C as one central difference of the exact B).
    """

    def __init__(self, system: ODESystem, x: np.ndarray, par: np.ndarray):
        self.s, self.x, self.par = system, np.asarray(x, float), np.asarray(par, float)
        self.scale = 1.0

    def _dj(self, v: np.ndarray) -> np.ndarray:
        exact = getattr(self.s, "dir_jacobians", None)       # a system that knows its second derivatives
        if exact is not None:
            out = exact(self.x, self.par, v)
            if out is not None:
                return out[0]
        nv = np.linalg.norm(v)
        h = H_B * self.scale / nv
        J = self.s.dfdxp
        return (J(self.x + h * v, self.par, ()) - J(self.x - h * v, self.par, ())) / (2 * h)

    def _d2j(self, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        exact = getattr(self.s, "dir2_jacobian", None)       # and its third derivatives
        if exact is not None:
            out = exact(self.x, self.par, v, w)
            if out is not None:
                return out
        hv = H_C * self.scale / np.linalg.norm(v)
        hw = H_C * self.scale / np.linalg.norm(w)
        J = lambda a, b: self.s.dfdxp(self.x + a * hv * v + b * hw * w, self.par, ())
        return (J(1, 1) - J(1, -1) - J(-1, 1) + J(-1, -1)) / (4 * hv * hw)

    def B(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        u = np.asarray(u, complex)
        out = np.zeros(self.x.size, complex)
        for c, e in _split(np.asarray(v, complex)):
            out += c * (self._dj(e) @ u)
        return out

    def C(self, u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        u = np.asarray(u, complex)
        out = np.zeros(self.x.size, complex)
        for cv, ev in _split(np.asarray(v, complex)):
            for cw, ew in _split(np.asarray(w, complex)):
                out += cv * cw * (self._d2j(ev, ew) @ u)
        return out


def hopf_vectors(A: np.ndarray, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """q, p with A q = i omega q, A^T p = -i omega p, |q| = 1, p^H q = 1 (omega > 0 is the frequency)."""
    w, V = np.linalg.eig(A)
    k = int(np.argmin(np.abs(w - 1j * omega)))
    q = V[:, k] / np.linalg.norm(V[:, k])
    wl, U = np.linalg.eig(A.T)
    kl = int(np.argmin(np.abs(wl + 1j * omega)))
    p = U[:, kl]
    p = p / np.conj(np.vdot(p, q))      # now vdot(p, q) = p^H q = 1
    return q, p


def first_lyapunov(system: ODESystem, x, par, omega: float, A: np.ndarray | None = None) -> float:
    """First Lyapunov coefficient l1 at a Hopf point (Kuznetsov's formula; l1 < 0: supercritical).

    l1 = Re[ p^H C(q,q,q*) - 2 p^H B(q, A^-1 B(q,q*)) + p^H B(q*, (2 i omega I - A)^-1 B(q,q)) ] / (2 omega)
    Normalisation |q| = 1, p^H q = 1 (as MatCont): only the sign of l1 is invariant. For
    x' = -omega y + f(x, y), y' = omega x + g(x, y) this l1 equals 2 a / omega with a the
    Guckenheimer-Holmes coefficient; e.g. x' = b x - w y + s x r^2, y' = w x + b y + s y r^2 gives 2 s / w.
    """
    x = np.asarray(x, float)
    par = np.asarray(par, float)
    A = system.dfdxp(x, par, ()) if A is None else A
    q, p = hopf_vectors(A, omega)
    d = Derivatives(system, x, par)
    qb = q.conj()
    n = x.size
    a = np.linalg.solve(A, d.B(q, qb))
    b = np.linalg.solve(2j * omega * np.eye(n) - A, d.B(q, q))
    c = np.vdot(p, d.C(q, q, qb)) - 2 * np.vdot(p, d.B(q, a)) + np.vdot(p, d.B(qb, b))
    return float(c.real / (2 * omega))
