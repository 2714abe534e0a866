"""Rotating (spin, autorotation) equilibria at fixed alpha with delta_stab free, found by multi-start Newton."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from f4bif.calibration.trimline import ALPHA

UNKNOWN_STATES = (0, 1, 2, 4, 5, 6, 7)     # p, q, r, beta, V, phi, theta; alpha is the parameter


@dataclass
class RotatingPoint:
    alpha: float
    x: np.ndarray
    u: np.ndarray
    eig: np.ndarray

    @property
    def stable(self) -> bool:
        return bool(np.max(self.eig.real) < 0)


def _pack(alpha, z, u_fixed, free):
    dt = complex if np.iscomplexobj(z) else float
    x = np.zeros(8, dtype=dt)
    x[ALPHA] = alpha
    x[list(UNKNOWN_STATES)] = z[:7]
    u = np.array(u_fixed, dtype=dt)
    u[free] = z[7]
    return x, u


def solve_at_alpha(model, alpha, z0, u_fixed, free=0, tol=1e-10, max_iter=40):
    """Newton on f(x, u) = 0 for z = [p, q, r, beta, V, phi, theta, u[free]] at fixed alpha; None if it fails."""
    z = np.array(z0, dtype=float)
    for _ in range(max_iter):
        x, u = _pack(alpha, z, u_fixed, free)
        try:
            g = model.f(x, u)
        except ValueError:
            return None
        J = np.empty((8, 8))
        for j in range(8):
            zc = z.astype(complex)
            zc[j] += 1e-30j
            xc, uc = _pack(alpha, zc, u_fixed, free)
            try:
                J[:, j] = np.imag(model.f(xc, uc)) / 1e-30
            except ValueError:
                return None
        try:
            dz = np.linalg.solve(J, -g)
        except np.linalg.LinAlgError:
            return None
        lim = np.array([1.0, 1.0, 1.0, 0.3, 0.3 * abs(z[4]), 0.5, 0.3, 0.3])
        sc = np.max(np.abs(dz) / lim)
        if sc > 1:
            dz = dz / sc
        z = z + dz
        if not (np.all(np.isfinite(z)) and z[4] > 5.0 and abs(z[3]) < 0.5 and abs(z[6]) < 1.55):
            return None
        if np.max(np.abs(dz)) < tol * max(1.0, abs(z[4])):
            x, u = _pack(alpha, z, u_fixed, free)
            return RotatingPoint(alpha, np.real(x), np.real(u), np.linalg.eigvals(model.jac_x(np.real(x), np.real(u))))
    return None


def spin_guesses(model, alpha, omegas=(-3, -2, -1.2, -0.6, -0.3, 0.3, 0.6, 1.2, 2, 3), cd=1.5):
    """Steady vertical-axis rotation guesses: theta = alpha - 90 deg (or + 90 at negative alpha), beta = 0."""
    P = model.params
    V = np.sqrt(2 * P.mass * P.g / (P.rho * P.S * max(cd, 0.3)))
    out = []
    for th in (alpha - np.pi / 2 if alpha > 0 else alpha + np.pi / 2, 0.3 * alpha):
        for w in omegas:
            k = np.array([-np.sin(th), 0.0, np.cos(th)])       # Earth vertical in body axes, phi = 0
            p, q, r = w * k
            out.append(np.array([p, q, r, 0.0, V, 0.0, th, -0.2]))
    return out


def scan(model, alphas, u_fixed, free=0, guesses=spin_guesses, min_rate=0.05):
    """All distinct rotating equilibria (|p|+|r| > min_rate rad/s) at each alpha."""
    found = []
    for a in alphas:
        sols = []
        for z0 in guesses(model, a):
            sp = solve_at_alpha(model, a, z0, u_fixed, free)
            if sp is None or abs(sp.x[0]) + abs(sp.x[2]) < min_rate:
                continue
            if any(np.allclose(sp.x, s.x, atol=1e-5) for s in sols):
                continue
            sols.append(sp)
        found.extend(sols)
    return found


# ---------------------------------------------------------------------------------------------------
# Spin-axis reduction: rotation Omega about the Earth vertical, omega_body = Omega (-sin th, sin ph cos th,
# cos ph cos th), which satisfies phi_dot = theta_dot = 0 identically. At fixed alpha the five equations
# (p_dot, q_dot, alpha_dot, beta_dot, V_dot) fix (beta, V, phi, theta, delta_stab or Omega); the yaw
# acceleration r_dot left over measures how far the yawing moment is from balance.

def rotating_state(alpha, Om, beta, V, phi, theta):
    k = np.array([-np.sin(theta), np.sin(phi) * np.cos(theta), np.cos(phi) * np.cos(theta)])
    p, q, r = Om * k
    return np.array([p, q, r, alpha, beta, V, phi, theta])


def _f5(model, alpha, y, Om, u):
    beta, V, phi, theta = y[:4]
    x = rotating_state(alpha, Om, beta, V, phi, theta)
    return model.f(x, u)


def _newton(fun, y0, tol=1e-11, max_iter=40, lim=None):
    y = np.array(y0, dtype=float)
    for _ in range(max_iter):
        g = fun(y)
        J = np.empty((y.size, y.size))
        for j in range(y.size):
            yc = y.astype(complex)
            yc[j] += 1e-30j
            J[:, j] = np.imag(fun(yc)) / 1e-30
        dy = np.linalg.solve(J, -g)
        if lim is not None:
            s = np.max(np.abs(dy) / lim)
            if s > 1:
                dy /= s
        y = y + dy
        if np.max(np.abs(dy)) < tol * max(1.0, np.max(np.abs(y))):
            return y
    raise RuntimeError("spin-axis Newton did not converge")


def omega_sweep(model, alpha, u_fixed, omegas):
    """(Omega, [beta, V, phi, theta, delta_stab], r_dot) along Omega at fixed alpha, delta_stab solved."""
    P = model.params
    # vertical descent: upright (phi = 0, theta = alpha - 90 deg) or inverted (phi = 180, theta = -90 - alpha)
    ph0, th0 = (0.0, alpha - np.pi / 2) if alpha > 0 else (np.pi, -np.pi / 2 - alpha)
    y = np.array([0.0, np.sqrt(2 * P.mass * P.g / (P.rho * P.S * 1.5)), ph0, th0, -0.3 if alpha > 0 else 0.3])
    out = []
    lim = np.array([0.1, 20.0, 0.2, 0.2, 0.3])

    for Om in omegas:
        def fun(z, Om=Om):
            u = np.array(u_fixed, dtype=z.dtype)
            u[0] = z[4]
            return _f5(model, alpha, z, Om, u)[[0, 1, 3, 4, 5]]
        try:
            y = _newton(fun, y, lim=lim)
        except (RuntimeError, ValueError, np.linalg.LinAlgError):
            break
        u = np.array(u_fixed, float)
        u[0] = y[4]
        out.append((float(Om), y.copy(), float(_f5(model, alpha, y, Om, u)[2])))
    return out


def yaw_imbalance(model, alpha, delta_stab, u_fixed, omegas=np.arange(0.2, 4.01, 0.1)):
    """r_dot (rad/s^2) of the rotating state at (alpha, delta_stab) with the other five equations met,
    Omega > 0 taken from a sweep; returns (r_dot, Omega, [beta, V, phi, theta]) or None if none reaches it."""
    sw = omega_sweep(model, alpha, u_fixed, omegas)
    for (o0, y0, _), (o1, y1, _) in zip(sw[:-1], sw[1:]):
        if (y0[4] - delta_stab) * (y1[4] - delta_stab) <= 0:
            t = (delta_stab - y0[4]) / (y1[4] - y0[4])
            g = np.r_[(1 - t) * y0[:4] + t * y1[:4], (1 - t) * o0 + t * o1]
            u = np.array(u_fixed, float)
            u[0] = delta_stab

            def fun(z):
                uu = u.astype(z.dtype)
                return _f5(model, alpha, z[:4], z[4], uu)[[0, 1, 3, 4, 5]]
            z = _newton(fun, g, lim=np.array([0.1, 20.0, 0.2, 0.2, 0.3]))
            return float(_f5(model, alpha, z[:4], z[4], u)[2]), float(z[4]), z[:4]
    return None
