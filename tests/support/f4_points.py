"""Random F-4 states over the tables' range, shared by the declarative-F-4 tests."""

from __future__ import annotations

import numpy as np

D = np.pi / 180.0


def random_state(rng: np.random.Generator) -> dict:
    """A state of the F-4 definition's largest order (SI): alpha -89 ... 109 deg, |beta| < 29.5 deg, rates,
    speed, attitude and the yaw damper's two states, drawn from `rng` in a fixed order."""
    return {"p": rng.uniform(-2, 2), "q": rng.uniform(-1, 1), "r": rng.uniform(-1, 1),
            "alpha": rng.uniform(-89, 109) * D, "beta": rng.uniform(-29.5, 29.5) * D, "V": rng.uniform(40, 300),
            "phi": rng.uniform(-3, 3), "theta": rng.uniform(-1.4, 1.4), "r_washout": rng.uniform(-1, 1),
            "delta_r_act": rng.uniform(-0.5, 0.5)}
