"""Standard periodic-orbit problems with known answers, shared by the periodic-orbit tests and benchmark."""

from __future__ import annotations

import numpy as np

from f4bif.continuation.system import ODESystem

OMEGA = 2.0
SQ2 = np.sqrt(2.0)


def hopf_normal_form(omega: float = OMEGA) -> ODESystem:
    """x' = mu x - w y - x r^2, y' = w x + mu y - y r^2: orbits r = sqrt(mu), period 2 pi / w."""
    def f(x, p):
        x = np.asarray(x)
        mu = p[0]
        r2 = x[..., 0] ** 2 + x[..., 1] ** 2
        return np.stack([mu * x[..., 0] - omega * x[..., 1] - x[..., 0] * r2,
                         omega * x[..., 0] + mu * x[..., 1] - x[..., 1] * r2], axis=-1)
    return ODESystem(f, 2, 1, par_names=("mu",))


def quintic_hopf() -> ODESystem:
    """r' = r (mu + r^2 - r^4), theta' = 1: subcritical Hopf at mu = 0, fold of cycles at mu = -1/4,
    r^2 = 1/2, period 2 pi."""
    def f(x, p):
        x = np.asarray(x)
        r2 = x[..., 0] ** 2 + x[..., 1] ** 2
        g = p[0] + r2 - r2 * r2
        return np.stack([g * x[..., 0] - x[..., 1], x[..., 0] + g * x[..., 1]], axis=-1)
    return ODESystem(f, 2, 1, par_names=("mu",))


def torus_problem() -> ODESystem:
    """Hopf normal form (omega = 1) in (x, y) driving an oscillator in (z, w) whose growth rate is
    r^2 - 1: on the orbit r^2 = mu the (z, w) multipliers are exp(2 pi (mu - 1) +- 2 pi sqrt(2) i),
    so a torus (NS) bifurcation sits at mu = 1 with angle 2 pi (sqrt 2 - 1)."""
    def f(x, p):
        x = np.asarray(x)
        mu = p[0]
        r2 = x[..., 0] ** 2 + x[..., 1] ** 2
        q2 = x[..., 2] ** 2 + x[..., 3] ** 2
        g = r2 - 1.0 - q2
        return np.stack([mu * x[..., 0] - x[..., 1] - x[..., 0] * r2,
                         x[..., 0] + mu * x[..., 1] - x[..., 1] * r2,
                         g * x[..., 2] - SQ2 * x[..., 3],
                         SQ2 * x[..., 2] + g * x[..., 3]], axis=-1)
    return ODESystem(f, 4, 1, par_names=("mu",))


def rossler() -> ODESystem:
    """Rossler: x' = -y - z, y' = x + a y, z' = b + z (x - c); for a = b = 0.2 the period-1 orbit
    period-doubles near c = 2.83."""
    def f(x, p):
        x = np.asarray(x)
        a, b, c = p[0], p[1], p[2]
        return np.stack([-x[..., 1] - x[..., 2], x[..., 0] + a * x[..., 1],
                         b + x[..., 2] * (x[..., 0] - c)], axis=-1)
    return ODESystem(f, 3, 3, par_names=("a", "b", "c"))


def hopf_with_stable_modes(n: int = 8, omega: float = 5.5) -> ODESystem:
    """An n-state test bed of the aircraft's size: the Hopf normal form plus n - 2 stable, coupled
    linear states driven by x^2 (orbit amplitude sqrt(mu); non-trivial multipliers known only
    numerically)."""
    rates = -np.linspace(0.5, 3.0, n - 2)

    def f(x, p):
        x = np.asarray(x)
        mu = p[0]
        r2 = x[..., 0] ** 2 + x[..., 1] ** 2
        head = [mu * x[..., 0] - omega * x[..., 1] - x[..., 0] * r2,
                omega * x[..., 0] + mu * x[..., 1] - x[..., 1] * r2]
        tail = [rates[k] * x[..., 2 + k] + x[..., 0] ** 2 + 0.1 * x[..., 2 + (k + 1) % (n - 2)]
                for k in range(n - 2)]
        return np.stack(head + tail, axis=-1)
    return ODESystem(f, n, 1, par_names=("mu",))
