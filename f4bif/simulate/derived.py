"""Derived flight quantities along a time history: load factors, flight-path angle, altitude rate."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from f4bif.facts import STATE_NAMES

G0 = 9.80665  # m/s^2, standard gravity (used when the model does not state its own)

_NEEDED = STATE_NAMES

# name -> (internal unit, description)
DERIVED_UNITS: dict[str, tuple[str, str]] = {
    "n_x": ("1", "load factor along body x (specific force / g)"),
    "n_y": ("1", "load factor along body y"),
    "n_z": ("1", "normal load factor, positive up through the canopy (1 in level flight)"),
    "gamma": ("rad", "flight-path angle"),
    "h_dot": ("m/s", "altitude rate (the model holds altitude fixed: this is kinematic only)"),
}


def full_states(state_names, x: np.ndarray, xdot: np.ndarray, fixed: Mapping[str, float]):
    """Columns of the 8 rigid-body states and their rates, filling held states from `fixed` (rate 0).

    Returns (values, rates) dicts, or None when a state is neither integrated nor held.
    """
    idx = {k: i for i, k in enumerate(state_names)}
    vals, rates = {}, {}
    for k in _NEEDED:
        if k in idx:
            vals[k] = x[..., idx[k]]
            rates[k] = xdot[..., idx[k]]
        elif k in fixed:
            vals[k] = np.full(x.shape[:-1], float(fixed[k]))
            rates[k] = np.zeros(x.shape[:-1])
        else:
            return None
    return vals, rates


def derived_quantities(state_names, x: np.ndarray, xdot: np.ndarray, fixed: Mapping[str, float] = None,
                       g: float = G0) -> dict[str, np.ndarray]:
    """Load factors (body axes), flight-path angle and altitude rate from states and their rates.

    The c.g. acceleration in body axes is a = d(u, v, w)/dt + omega x (u, v, w), with
    (u, v, w) = V (cos a cos b, sin b, sin a cos b); the specific force is a - g_body and the load
    factor n = -(specific force)/g with n_z reported positive up (n_z = 1 in level 1-g flight).
    sin(gamma) = cos a cos b sin th - (sin b sin ph + sin a cos b cos ph) cos th, h_dot = V sin(gamma).
    Returns an empty dict when the states needed are neither integrated nor held by the model.
    """
    got = full_states(state_names, np.asarray(x, float), np.asarray(xdot, float), fixed or {})
    if got is None:
        return {}
    s, d = got
    ca, sa = np.cos(s["alpha"]), np.sin(s["alpha"])
    cb, sb = np.cos(s["beta"]), np.sin(s["beta"])
    cph, sph = np.cos(s["phi"]), np.sin(s["phi"])
    cth, sth = np.cos(s["theta"]), np.sin(s["theta"])
    V, Vd, ad, bd = s["V"], d["V"], d["alpha"], d["beta"]
    p, q, r = s["p"], s["q"], s["r"]
    u, v, w = V * ca * cb, V * sb, V * sa * cb
    du = Vd * ca * cb - V * ad * sa * cb - V * bd * ca * sb
    dv = Vd * sb + V * bd * cb
    dw = Vd * sa * cb + V * ad * ca * cb - V * bd * sa * sb
    ax = du + q * w - r * v
    ay = dv + r * u - p * w
    az = dw + p * v - q * u
    gx, gy, gz = -g * sth, g * sph * cth, g * cph * cth
    n_x = (ax - gx) / g
    n_y = (ay - gy) / g
    n_z = -(az - gz) / g
    sg = ca * cb * sth - (sb * sph + sa * cb * cph) * cth
    gamma = np.arcsin(np.clip(sg, -1.0, 1.0))
    return {"n_x": n_x, "n_y": n_y, "n_z": n_z, "gamma": gamma, "h_dot": V * sg}
