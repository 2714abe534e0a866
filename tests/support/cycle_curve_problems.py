"""Systems whose curves of cycle bifurcations are known in closed form (tests of f4bif/periodic/cycle_curves.py).

- `bautin`: x' = b1 x - y + b2 x r^2 - x r^4, y' = x + b1 y + b2 y r^2 - y r^4 (r^2 = x^2 + y^2). Cycles
  r^2 = rho with b1 + b2 rho - rho^2 = 0, period 2 pi; the fold of cycles (LPC) lies on b1 = -b2^2 / 4,
  at rho = b2 / 2.
- `twisted(kind)`: the circle X^2 + Y^2 = 1, Z = 0, traversed with angular speed 1 (period 2 pi), with the
  transverse coordinates u = (r - 1, Z) obeying u' = L(phi) u - |u|^2 u. For kind 'PD' the frame turns by
  half a revolution per period (L = Rot(phi/2) diag(l1, -1) Rot(-phi/2) + J / 2, l1 = p0 + p1^2): the
  multipliers are -exp(2 pi l1) and -exp(-2 pi), a PD curve p0 = -p1^2. For kind 'NS' L = l I + p1 J with
  l = p0 + (p1 - 0.3)^2: multipliers exp(2 pi l) e^{+-2 pi i p1}, an NS curve p0 = -(p1 - 0.3)^2 with the
  angle theta = 2 pi p1 (R4 at p1 = 1/4, R3 at p1 = 1/3).
"""

from __future__ import annotations

import numpy as np

from f4bif.continuation.system import ODESystem
from f4bif.periodic import OrbitStart


def _bautin(x, p):
    x = np.asarray(x)
    r2 = x[..., 0] ** 2 + x[..., 1] ** 2
    a = p[0] + p[1] * r2 - r2 * r2
    return np.stack([a * x[..., 0] - x[..., 1], x[..., 0] + a * x[..., 1]], axis=-1)


def bautin() -> ODESystem:
    return ODESystem(_bautin, 2, 2, state_names=("x", "y"), par_names=("b1", "b2"))


def _twisted(kind, lam2_at=None, w_at=None, cubic_at=None):
    def f(x, p):
        x = np.asarray(x)
        X, Y, Z = x[..., 0], x[..., 1], x[..., 2]
        r = np.sqrt(X * X + Y * Y)
        c, s = X / r, Y / r
        u1, u2 = r - 1.0, Z
        q = u1 * u1 + u2 * u2
        if kind == "PD":
            l1, l2 = p[0] + p[1] ** 2, (-1.0 if lam2_at is None else p[1] - lam2_at)
            a, b = 0.5 * (l1 + l2), 0.5 * (l1 - l2)
            d1 = (a + b * c) * u1 + b * s * u2 - 0.5 * u2
            d2 = b * s * u1 + (a - b * c) * u2 + 0.5 * u1
        else:
            lam = p[0] + (p[1] - 0.3) ** 2
            d1 = lam * u1 - p[1] * u2
            d2 = p[1] * u1 + lam * u2
        if cubic_at is not None:
            q = (p[1] - cubic_at) * q
        d1, d2 = d1 - q * u1, d2 - q * u2
        out = [c * d1 - Y, s * d1 + X, d2]
        if w_at is not None:
            W = x[..., 3]
            out.append((p[1] - w_at) * W - W ** 3)
        return np.stack(out, axis=-1)
    return f


def twisted(kind: str, lam2_at: float | None = None, w_at: float | None = None,
            cubic_at: float | None = None) -> ODESystem:
    """`lam2_at` (PD): the second transverse rate is p1 - lam2_at (a second multiplier at -1 where p1 =
    lam2_at, R2 on the PD curve); `w_at`: a fourth state w' = (p1 - w_at) w - w^3, a multiplier
    exp(2 pi (p1 - w_at)) that reaches +1 at p1 = w_at (LPPD on the PD curve, LPNS on the NS curve).

    Normal forms (f4bif/periodic/normal_forms.py, period T = 2 pi): the cubic term -s |u|^2 u (s = 1, or
    s = p1 - cubic_at) gives the PD coefficient c = -s / T and the NS coefficient Re d = -2 s / T (GPD,
    CH at p1 = cubic_at)."""
    names = ("X", "Y", "Z") + (("W",) if w_at is not None else ())
    return ODESystem(_twisted(kind, lam2_at, w_at, cubic_at), len(names), 2, state_names=names,
                     par_names=("p0", "p1"))


def circle_start(par, n: int = 3) -> OrbitStart:
    t = np.linspace(0.0, 1.0, 41)[:-1]
    cols = [np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)] + [0 * t] * (n - 2)
    return OrbitStart(t, np.stack(cols, axis=1), 2 * np.pi, np.asarray(par, float))


def _bautin_plus(x, p):
    """`bautin` with two transverse pairs driven by its cycle's angle phi: (z1, z2) turned by half a
    revolution per period with rates (b2 - 1.5, -1) (multipliers -exp(2 pi (b2 - 1.5)), -exp(-2 pi)) and
    (w1, w2) turning by 0.3 revolution with rate b2 - 1.2 (multipliers exp(2 pi (b2 - 1.2)) e^{+-0.6 pi i})."""
    x = np.asarray(x)
    X, Y = x[..., 0], x[..., 1]
    r2 = X * X + Y * Y
    a = p[0] + p[1] * r2 - r2 * r2
    r = np.sqrt(r2)
    c, s = X / r, Y / r
    z1, z2, w1, w2 = x[..., 2], x[..., 3], x[..., 4], x[..., 5]
    l1, l2 = p[1] - 1.5, -1.0
    m, d = 0.5 * (l1 + l2), 0.5 * (l1 - l2)
    dz1 = (m + d * c) * z1 + d * s * z2 - 0.5 * z2 - (z1 * z1 + z2 * z2) * z1
    dz2 = d * s * z1 + (m - d * c) * z2 + 0.5 * z1 - (z1 * z1 + z2 * z2) * z2
    lam, nu = p[1] - 1.2, 0.3
    q = w1 * w1 + w2 * w2
    return np.stack([a * X - Y, X + a * Y, dz1, dz2, lam * w1 - nu * w2 - q * w1, nu * w1 + lam * w2 - q * w2],
                    axis=-1)


def bautin_plus() -> ODESystem:
    """On the LPC curve b1 = -b2^2 / 4: LPPD at b2 = 1.5 and LPNS at b2 = 1.2 (with the angle 0.6 pi)."""
    return ODESystem(_bautin_plus, 6, 2, state_names=("x", "y", "z1", "z2", "w1", "w2"), par_names=("b1", "b2"))


def _cusp_cycles(gamma):
    def f(x, p):
        x = np.asarray(x)
        X, Y = x[..., 0], x[..., 1]
        s = X * X + Y * Y - 1.0
        g = p[0] + p[1] * s - s ** 3
        w = 1.0 + gamma * (s + 1.0)
        return np.stack([g * X - w * Y, w * X + g * Y], axis=-1)
    return f


def cusp_cycles(gamma: float = 0.5) -> ODESystem:
    """x' = g x - w y, y' = w x + g y with g = b1 + b2 s - s^3, s = r^2 - 1, w = 1 + gamma r^2: cycles
    r^2 = 1 + s with g(s) = 0, period 2 pi / (1 + gamma r^2). The fold of cycles (LPC) lies on b2 = 3 s^2,
    b1 = -2 s^3 (a cusp of the curve in (b1, b2) at s = 0: CPC), with the normal-form coefficient
    b = -rho g''(s) (1 + gamma rho) / gamma = 6 s rho (1 + gamma rho) / gamma (rho = 1 + s)."""
    return ODESystem(_cusp_cycles(gamma), 2, 2, state_names=("x", "y"), par_names=("b1", "b2"))


def cusp_cycles_b(s: float, gamma: float = 0.5) -> float:
    rho = 1.0 + s
    return 6.0 * s * rho * (1.0 + gamma * rho) / gamma
