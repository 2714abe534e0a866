"""ODESystem's fused Jacobian [f_x f_p] agrees with the separate exact Jacobians, batched or not."""

import dataclasses

import numpy as np

from f4bif.continuation.system import ODESystem


def test_fused_jacobian_matches_separate_jacobians():
    def f(x, p):
        x = np.asarray(x)
        p = np.asarray(p)
        return np.stack([p[..., 0] * np.sin(x[..., 0]) * x[..., 1], x[..., 0] ** 2 - p[..., 1] * np.exp(x[..., 1]),
                         x[..., 2] * p[..., 0] * p[..., 1]], axis=-1)

    s = ODESystem(f, 3, 2)
    sb = dataclasses.replace(s, batched=True)
    x, p = np.array([0.3, -0.2, 1.1]), np.array([1.7, 0.4])
    exact_x = np.array([[p[0] * np.cos(x[0]) * x[1], p[0] * np.sin(x[0]), 0.0],
                        [2 * x[0], -p[1] * np.exp(x[1]), 0.0],
                        [0.0, 0.0, p[0] * p[1]]])
    exact_p = np.array([[np.sin(x[0]) * x[1], 0.0], [0.0, -np.exp(x[1])], [x[2] * p[1], x[2] * p[0]]])
    for sys_ in (s, sb):
        A = sys_.dfdxp(x, p, [1])
        assert A.shape == (3, 4)
        assert np.allclose(A[:, :3], exact_x, rtol=1e-14, atol=1e-15)
        assert np.allclose(A[:, 3], exact_p[:, 1], rtol=1e-14, atol=1e-15)
    assert np.allclose(sb.dfdxp(x, p, [0, 1])[:, 3:], exact_p, rtol=1e-14, atol=1e-15)
