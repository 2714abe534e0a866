"""Small analytic models for the simulation tests (batched and complex-safe like `Aircraft.f`)."""

from __future__ import annotations

import numpy as np


class Oscillator:
    """x'' + 2 zeta w x' + w^2 x = w^2 u: states (x, v), one control u."""

    state_names = ("x", "v")
    control_names = ("u",)
    n = 2

    def __init__(self, w=2.0, zeta=0.1, bounds=None):
        self.w, self.zeta = w, zeta
        self.state_bounds = bounds

    def f(self, x, u):
        x, u = np.asarray(x), np.asarray(u)
        xd = x[..., 1]
        vd = self.w ** 2 * (u[..., 0] - x[..., 0]) - 2 * self.zeta * self.w * x[..., 1]
        return np.stack([xd, vd], axis=-1)

    def exact(self, t, x0, v0, u):
        """Closed-form solution for a constant input u (underdamped)."""
        w, z = self.w, self.zeta
        wd = w * np.sqrt(1 - z * z)
        a = x0 - u
        b = (v0 + z * w * a) / wd
        e = np.exp(-z * w * t)
        x = u + e * (a * np.cos(wd * t) + b * np.sin(wd * t))
        v = e * ((-z * w) * (a * np.cos(wd * t) + b * np.sin(wd * t)) + (-a * wd * np.sin(wd * t) + b * wd * np.cos(wd * t)))
        return x, v


class Integrator:
    """x' = u (one state, one control): the simplest plant for feedback and actuator tests."""

    state_names = ("x",)
    control_names = ("u",)
    n = 1

    def __init__(self, bounds=None):
        self.state_bounds = bounds

    def f(self, x, u):
        return np.asarray(u)[..., :1] + 0 * np.asarray(x)


class FirstOrder:
    """tau x' = u - x."""

    state_names = ("x",)
    control_names = ("u",)
    n = 1

    def __init__(self, tau=0.5):
        self.tau = tau

    def f(self, x, u):
        return (np.asarray(u)[..., :1] - np.asarray(x)) / self.tau


class Stiff:
    """x1' = -1000 (x1 - cos t) , x2' = -x2 + x1: stiff linear, input-free."""

    state_names = ("a", "b")
    control_names = ("u",)
    n = 2

    def f(self, x, u):
        x = np.asarray(x)
        return np.stack([-1000.0 * (x[..., 0] - u[..., 0]), -x[..., 1] + x[..., 0]], axis=-1)
