"""The eight rigid-body equations (3.1a-h) of Lowenberg (1998), docs/model.md §6, as a pure, vectorised, complex-safe
f(x, u, params)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from f4bif.facts import CONTROL_NAMES, STATE_NAMES  # noqa: F401  (re-exported)

from .aero import AeroModel, build_up


@dataclass(frozen=True)
class ModelParams:
    """Everything f needs besides x and u (SI, radians)."""

    mass: float
    Ixx: float
    Iyy: float
    Izz: float
    Ixz: float
    S: float
    b: float
    c: float
    rho: float
    g: float
    nozzle_x: float          # m, body x of the nozzle from the c.g. (negative: aft)
    nozzle_z: float          # m, body z of the nozzle from the c.g. (positive: below)
    aero: AeroModel


def loads(x, u, params: ModelParams) -> dict:
    """Wind-axis forces X_w, Y_w, Z_w (N), body moments L, M, N (N m) and alpha-dot, at x (..., 8), u (..., 5).

    The returned M includes the alpha-dot term of Cm, with alpha-dot from (3.1d).
    """
    x = np.asarray(x)
    u = np.asarray(u)
    p, q, r, alpha, beta, V, phi, theta = (x[..., i] for i in range(8))
    delta_stab, delta_a, delta_r, thrust, delta_tv = (u[..., j] for j in range(5))
    P = params
    qbar_s = 0.5 * P.rho * V * V * P.S
    two_v = 2.0 * V
    co = build_up(P.aero, alpha, beta, p * P.b / two_v, q * P.c / two_v, r * P.b / two_v, delta_stab, delta_a,
                  delta_r)

    sa, ca = np.sin(alpha), np.cos(alpha)
    sb, cb = np.sin(beta), np.cos(beta)
    # gravity and thrust in body axes; the thrust line is body x turned by delta_tv in the x-z plane
    # (positive delta_tv: a +z component at the tail nozzle, i.e. a nose-up moment)
    m = P.mass
    fx = -m * P.g * np.sin(theta) + thrust * np.cos(delta_tv)
    fy = m * P.g * np.sin(phi) * np.cos(theta)
    fz = m * P.g * np.cos(phi) * np.cos(theta) + thrust * np.sin(delta_tv)
    # aerodynamic: drag along -x_w, lift along -z_w, side force along body y (= sin b x_w + cos b y_w)
    xw = qbar_s * (-co["CD"] + co["CY"] * sb) + fx * ca * cb + fy * sb + fz * sa * cb
    yw = qbar_s * co["CY"] * cb - fx * ca * sb + fy * cb - fz * sa * sb
    zw = -qbar_s * co["CL"] - fx * sa + fz * ca

    alpha_dot = q - np.tan(beta) * (p * ca + r * sa) + zw / (m * V * cb)
    cm = co["Cm_static"] + co["Cm_adot"] * alpha_dot * P.c / two_v
    thrust_moment = P.nozzle_z * thrust * np.cos(delta_tv) - P.nozzle_x * thrust * np.sin(delta_tv)
    return {
        "X_w": xw, "Y_w": yw, "Z_w": zw,
        "L": qbar_s * P.b * co["Cl"],
        "M": qbar_s * P.c * cm + thrust_moment,
        "N": qbar_s * P.b * co["Cn"],
        "alpha_dot": alpha_dot,
        "coefficients": {**co, "Cm": cm},
    }


def f(x, u, params: ModelParams):
    """x-dot of the 8th-order equations (3.1a-h) at x (..., 8) = [p, q, r, alpha, beta, V, phi, theta].

    u (..., 5) = [delta_stab, delta_a, delta_r, thrust, delta_tv]; both broadcast; complex-safe.
    (3.1a) and (3.1c) are solved together for p-dot and r-dot (the I_xz coupling).
    """
    x = np.asarray(x)
    P = params
    ld = loads(x, u, params)
    p, q, r = x[..., 0], x[..., 1], x[..., 2]
    V, phi, theta = x[..., 5], x[..., 6], x[..., 7]
    alpha = x[..., 3]
    a_rhs = q * r * (P.Iyy - P.Izz) + P.Ixz * p * q + ld["L"]
    n_rhs = p * q * (P.Ixx - P.Iyy) - P.Ixz * q * r + ld["N"]
    det = P.Ixx * P.Izz - P.Ixz ** 2
    p_dot = (P.Izz * a_rhs + P.Ixz * n_rhs) / det
    r_dot = (P.Ixz * a_rhs + P.Ixx * n_rhs) / det
    q_dot = (r * p * (P.Izz - P.Ixx) + P.Ixz * (r * r - p * p) + ld["M"]) / P.Iyy
    beta_dot = p * np.sin(alpha) - r * np.cos(alpha) + ld["Y_w"] / (P.mass * V)
    v_dot = ld["X_w"] / P.mass
    sphi, cphi = np.sin(phi), np.cos(phi)
    phi_dot = p + np.tan(theta) * (q * sphi + r * cphi)
    theta_dot = q * cphi - r * sphi
    out = [p_dot, q_dot, r_dot, ld["alpha_dot"], beta_dot, v_dot, phi_dot, theta_dot]
    return np.stack(np.broadcast_arrays(*out), axis=-1)
