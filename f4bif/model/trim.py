"""Trim: damped Newton on exact (complex-step) Jacobians, for general and symmetric equilibria."""

from __future__ import annotations

import numpy as np

from f4bif.facts import CONTROL_NAMES
from f4bif.units import display_unit, to_display

from .interp import OutOfTableRange

H = 1e-30   # complex step


class TrimError(RuntimeError):
    """Newton did not find an equilibrium; the message says how far it got."""


def batched_jacobian(fun, z: np.ndarray) -> np.ndarray:
    """d fun/d z at real z (m,) by the complex step, all columns in one batched call of fun."""
    z = np.asarray(z, dtype=float)
    zz = z[None, :] + 1j * H * np.eye(z.size)
    return (np.imag(fun(zz)) / H).T


def newton(fun, z0, *, names=None, tol: float = 1e-10, max_iter: int = 50, what: str = "trim") -> np.ndarray:
    """Solve fun(z) = 0 (fun vectorised over a leading batch axis, complex-safe) from z0.

    Damped Newton: the full step is halved until the residual max-norm decreases (or a step leaving the
    table range is avoided). Converged when max|fun| <= tol. Raises `TrimError` otherwise.
    """
    z = np.asarray(z0, dtype=float).copy()
    names = list(names) if names is not None else [f"z{i}" for i in range(z.size)]
    try:
        res = np.real(fun(z[None, :])[0])
    except OutOfTableRange as e:
        raise TrimError(f"{what}: the starting guess is outside the tables ({e})") from e
    norm = np.max(np.abs(res))
    for it in range(max_iter):
        if norm <= tol:
            return z
        J = batched_jacobian(fun, z)
        try:
            step = np.linalg.solve(J, -res)
        except np.linalg.LinAlgError:
            raise TrimError(f"{what}: singular Jacobian at iteration {it} "
                            f"({_fmt(names, z)}); try another guess") from None
        lam = 1.0
        while lam > 1e-6:
            trial = z + lam * step
            try:
                r_t = np.real(fun(trial[None, :])[0])
            except OutOfTableRange:
                lam *= 0.5
                continue
            n_t = np.max(np.abs(r_t))
            if np.isfinite(n_t) and n_t < norm:
                break
            lam *= 0.5
        else:
            raise TrimError(f"{what}: Newton stalled at iteration {it}, residual max|f| = {norm:.3e} "
                            f"({_fmt(names, z)}); try another guess")
        z, res, norm = trial, r_t, n_t
    if norm <= tol:
        return z
    raise TrimError(f"{what}: no convergence in {max_iter} iterations, residual max|f| = {norm:.3e} "
                    f"({_fmt(names, z)})")


def _fmt(names, z) -> str:
    return ", ".join(f"{n} = {to_display(n, v):.5g} {display_unit(n)}".rstrip() for n, v in zip(names, z))


LONGITUDINAL = ("q", "alpha", "V", "theta")


def trim_symmetric(ac, alpha: float, u, *, unknown: str = "delta_stab", guess: dict | None = None,
                   tol: float = 1e-10):
    """Symmetric equilibrium at a given alpha: solve for the free longitudinal states and one control.

    p = r = beta = phi = 0 (and the SAS states at rest); delta_a and delta_r are taken from u and should
    be 0 for a true symmetric solution. Unknowns: q, and V, theta where the order has them, plus `unknown`
    (a control name). Equations: q-dot, alpha-dot and V-dot, theta-dot where present. Returns (x, u).
    """
    u = np.asarray(u, dtype=float).copy()
    if unknown not in CONTROL_NAMES:
        raise ValueError(f"unknown control {unknown!r}; have {list(CONTROL_NAMES)}")
    j = CONTROL_NAMES.index(unknown)
    names = ac.state_names
    lon = [s for s in LONGITUDINAL if s in names and s != "alpha"]
    rows = [names.index(s) for s in LONGITUDINAL if s in names]
    x0 = ac.default_state(alpha=alpha, u=u)
    if "V" in names:  # lift = weight and thrust - drag = W sin(gamma) give the starting V and theta
        P = ac.params
        c = P.aero.coefficients(np.asarray(alpha, dtype=float))
        w = P.mass * P.g
        V0 = float(np.clip(np.sqrt(2.0 * w / (P.rho * P.S * max(float(c["CL_0"]), 0.1))), 30.0, 400.0))
        drag = 0.5 * P.rho * V0 ** 2 * P.S * float(c["CD_0"])
        x0[names.index("V")] = V0
        x0[names.index("theta")] = alpha + float(np.arcsin(np.clip((u[3] - drag) / w, -0.9, 0.9)))
    elif "theta" in names:  # V held: the flight-path angle from the normal-force balance at that V
        P = ac.params
        c = P.aero.coefficients(np.asarray(alpha, dtype=float))
        w = P.mass * P.g
        qs = 0.5 * P.rho * ac.fixed_states["V"] ** 2 * P.S
        cos_g = (qs * float(c["CL_0"]) + u[3] * np.sin(alpha - u[4])) / w
        sign = 1.0 if u[3] >= qs * float(c["CD_0"]) else -1.0
        x0[names.index("theta")] = alpha + sign * float(np.arccos(np.clip(cos_g, -0.999, 0.999)))
    g = dict(guess or {})
    z0 = np.array([g.get(s, x0[names.index(s)]) for s in lon] + [g.get(unknown, u[j])], dtype=float)
    cols = [names.index(s) for s in lon]

    def residual(z):
        z = np.asarray(z)
        x = np.broadcast_to(x0.astype(z.dtype), z.shape[:-1] + x0.shape).copy()
        x[..., cols] = z[..., :-1]
        if "delta_r_act" in names:
            x[..., names.index("delta_r_act")] = u[2]
        uu = np.broadcast_to(u.astype(z.dtype), z.shape[:-1] + u.shape).copy()
        uu[..., j] = z[..., -1]
        return ac.f(x, uu)[..., rows]

    z = newton(residual, z0, names=lon + [unknown], tol=tol, what=f"symmetric trim at alpha = "
               f"{np.degrees(alpha):.4g} deg")
    x = x0.copy()
    x[cols] = z[:-1]
    u[j] = z[-1]
    if "theta" in names:  # theta enters through sin, cos, tan only: report it in (-180, 180] deg
        k = names.index("theta")
        x[k] = -((-x[k] + np.pi) % (2.0 * np.pi) - np.pi)
    if "V" in names and not x[names.index("V")] > 0:
        raise TrimError(f"symmetric trim at alpha = {np.degrees(alpha):.4g} deg converged to V = "
                        f"{x[names.index('V')]:.4g} m/s (not positive); give a guess for V")
    if "delta_r_act" in names:
        x[names.index("delta_r_act")] = u[2]
    return x, u


def trim_level(ac, V: float, u, *, alpha_guess: float = np.radians(5.0), tol: float = 1e-10):
    """Steady, wings-level, level flight (theta = alpha) at speed V: solve for alpha, delta_stab, thrust.

    Needs an order with V as a state (8 or 10). Returns (x, u).
    """
    names = ac.state_names
    if "V" not in names:
        raise ValueError(f"level trim needs V as a state; order {ac.order} holds V fixed")
    u = np.asarray(u, dtype=float).copy()
    ia, iv, it = names.index("alpha"), names.index("V"), names.index("theta")
    rows = [names.index(s) for s in ("q", "alpha", "V")]
    js = [CONTROL_NAMES.index("delta_stab"), CONTROL_NAMES.index("thrust")]
    x0 = ac.default_state(alpha=alpha_guess, u=u)
    x0[iv] = V
    thrust_scale = ac.params.mass * ac.params.g

    def residual(z):
        z = np.asarray(z)
        x = np.broadcast_to(x0.astype(z.dtype), z.shape[:-1] + x0.shape).copy()
        x[..., ia] = z[..., 0]
        x[..., it] = z[..., 0]
        uu = np.broadcast_to(u.astype(z.dtype), z.shape[:-1] + u.shape).copy()
        uu[..., js[0]] = z[..., 1]
        uu[..., js[1]] = z[..., 2] * thrust_scale
        return ac.f(x, uu)[..., rows]

    z0 = np.array([alpha_guess, u[js[0]], max(u[js[1]], 0.1 * thrust_scale) / thrust_scale])
    z = newton(residual, z0, names=["alpha", "delta_stab", "thrust/W"], tol=tol,
               what=f"level trim at V = {V:.4g} m/s")
    x = x0.copy()
    x[ia] = x[it] = z[0]
    u[js[0]] = z[1]
    u[js[1]] = z[2] * thrust_scale
    return x, u
