"""The AUTO-07p demo problems of `support.auto_problems` as scalar right-hand sides `f(x, p, out)` for
`compiled_system` (with a hand-written Jacobian for 'ab') and as expressions for `system_from_expressions`
(shared by tests and benchmarks)."""

from __future__ import annotations

import math

from support.auto_problems import AB, LORENZ, ROSSLER


def ab(x, p, out):
    e = math.exp(x[1])                      # math: compiled for complex numbers with numpy's exp
    out[0] = -x[0] + p[0] * (1 - x[0]) * e
    out[1] = -x[1] + p[0] * p[1] * (1 - x[0]) * e - p[2] * x[1]


def ab_jac(x, p, Jx, Jp):
    """f_x and f_par of `ab` by hand (`compiled_system(..., jac=ab_jac)`; the entries left out are zero)."""
    e = math.exp(x[1])
    Jx[0, 0] = -1 - p[0] * e
    Jx[0, 1] = p[0] * (1 - x[0]) * e
    Jx[1, 0] = -p[0] * p[1] * e
    Jx[1, 1] = -1 + p[0] * p[1] * (1 - x[0]) * e - p[2]
    Jp[0, 0] = (1 - x[0]) * e
    Jp[1, 0] = p[1] * (1 - x[0]) * e
    Jp[1, 1] = p[0] * (1 - x[0]) * e
    Jp[1, 2] = -x[1]


def lorenz(x, p, out):
    out[0] = p[0] * (x[1] - x[0])
    out[1] = p[1] * x[0] - x[1] - x[0] * x[2]
    out[2] = x[0] * x[1] - p[2] * x[2]


def rossler(x, p, out):
    out[0] = -x[1] - x[2]
    out[1] = x[0] + p[0] * x[1]
    out[2] = p[1] + x[2] * (x[0] - p[2])


EXPRESSIONS = {
    "ab": (["-u1 + D*(1 - u1)*exp(u2)", "-u2 + D*B*(1 - u1)*exp(u2) - beta*u2"], AB),
    "lorenz": (["sigma*(y - x)", "rho*x - y - x*z", "x*y - beta*z"], LORENZ),
    "rossler": (["-y - z", "x + a*y", "b + z*(x - c)"], ROSSLER),
}
FUNCTIONS = {"ab": (ab, AB), "lorenz": (lorenz, LORENZ), "rossler": (rossler, ROSSLER)}
JACOBIANS = {"ab": ab_jac}
