"""The pitchfork of cycles of tests/test_periodic_bp.py (closed form in that docstring), as an `ODESystem`."""

from __future__ import annotations

import numpy as np

from f4bif.continuation.system import ODESystem
from f4bif.periodic import HopfStart

MU0 = 0.5


def _f(x, p):
    mu = p[0]
    z2 = x[2] * x[2]
    r2 = x[0] * x[0] + x[1] * x[1]
    a, w = mu + 0.5 * z2, 1.0 + z2
    return np.array([a * x[0] - w * x[1] - x[0] * r2, w * x[0] + a * x[1] - x[1] * r2,
                     (mu - MU0) * x[2] - x[2] ** 3])


SYSTEM = ODESystem(_f, 3, 1, state_names=("x", "y", "z"), par_names=("mu",))
HOPF = HopfStart(np.zeros(3), np.array([0.0]))
