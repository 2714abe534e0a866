"""Order-10 stability augmentation: yaw-rate washout feedback to the rudder through a first-order actuator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from f4bif.errors import DataError
from f4bif.facts import SAS_KEYS, SAS_STATE_NAMES  # noqa: F401  (re-exported)


@dataclass(frozen=True)
class SASParams:
    """Gains of the yaw damper (SI: gain in rad of rudder per rad/s of washed-out yaw rate; times in s).

    States: w, the washout filter state (rad/s), and delta_r_act, the rudder position (rad).
        w-dot           = (r - w) / washout_tau
        delta_r_cmd     = delta_r + yaw_rate_gain * (r - w)
        delta_r_act-dot = (delta_r_cmd - delta_r_act) / actuator_tau
    The rudder seen by the aerodynamics is delta_r_act. At an equilibrium w = r and delta_r_act = delta_r,
    so the SAS moves no equilibrium; it changes only their stability.
    """

    yaw_rate_gain: float = 0.5
    washout_tau: float = 1.0
    actuator_tau: float = 0.05

    def __post_init__(self) -> None:
        for key in ("washout_tau", "actuator_tau"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v > 0):
                raise DataError("must be a positive time constant in seconds", key=f"sas.{key}", value=v)
        if not np.isfinite(self.yaw_rate_gain):
            raise DataError("must be finite", key="sas.yaw_rate_gain", value=self.yaw_rate_gain)

    @classmethod
    def from_config(cls, cfg: dict | None, defaults: dict | None = None) -> "SASParams":
        merged = dict(defaults or {})
        for k, v in (cfg or {}).items():
            if k not in SAS_KEYS:
                raise DataError(f"unknown SAS key (known: {', '.join(SAS_KEYS)})", key=f"sas.{k}", value=v)
            merged[k] = v
        unknown = [k for k in merged if k not in SAS_KEYS]
        if unknown:
            raise DataError(f"unknown SAS key (known: {', '.join(SAS_KEYS)})", key=f"sas.{unknown[0]}")
        return cls(**{k: float(v) for k, v in merged.items()})


def sas_rhs(f8, x, u, sas: SASParams):
    """x-dot of the 10th-order system, x (..., 10) = [8 states, w, delta_r_act], given the 8th-order f8(x8, u)."""
    x = np.asarray(x)
    u = np.asarray(u)
    w, dr_act = x[..., 8], x[..., 9]
    r = x[..., 2]
    shape = np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
    ue = np.array(np.broadcast_to(u, shape + (5,)), dtype=np.result_type(u, x, float))
    ue[..., 2] = dr_act
    xd8 = f8(x[..., :8], ue)
    rw = r - w
    w_dot = rw / sas.washout_tau
    dr_cmd = u[..., 2] + sas.yaw_rate_gain * rw
    dr_dot = (dr_cmd - dr_act) / sas.actuator_tau
    extra = np.stack(np.broadcast_arrays(w_dot, dr_dot), axis=-1)
    return np.concatenate([xd8, np.broadcast_to(extra, xd8.shape[:-1] + (2,))], axis=-1)
