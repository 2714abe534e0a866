"""Batched evaluation of f, df/dx and df/dp over many states at once, with a per-point fallback loop."""

from __future__ import annotations

import numpy as np

from f4bif.continuation.system import ODESystem

_H = 1e-30   # complex step

# How a right-hand side written for one state refuses a batch of states (M, n): float() or a scalar
# conversion of an array (TypeError), broadcasting or the truth value of an array, or a model's own
# range check (ValueError), indexing past the second axis (IndexError), arithmetic on the wrong shapes
# (ArithmeticError). Such a model is then evaluated point by point.
BATCH_REFUSALS = (TypeError, ValueError, IndexError, ArithmeticError)


class BatchedRHS:
    """Evaluates an `ODESystem` at M states (M, n) in one call where the model accepts batches.

    Whether `f`, `jac_x` and `jac_p` accept (M, n) batches is probed once, on two states, against the
    per-point call; a model that fails the probe is evaluated point by point. Jacobians are the exact ones
    of the system: user-supplied, or the complex step on `f` (batched over all points).
    """

    def __init__(self, system: ODESystem):
        self.system = system
        self.n = system.n
        self._batch_f: bool | None = None
        self._batch_fc: bool | None = None
        self._batch_jx: bool | None = None
        self._batch_jp: bool | None = None
        self._fused_xp: bool | None = None  # the system's own batched dfdxp gives f_x and f_p in one call
        self._route: str | None = None      # 'complex' (complex step on f) or 'own' (system Jacobians)
        self.n_calls = 0

    # ---- probes -----------------------------------------------------------------------------------
    def _probe(self, fun, X, par, loop_fun, shape) -> bool:
        try:
            out = np.asarray(fun(X[:2], par))
        except BATCH_REFUSALS:
            return False
        if out.shape != shape:
            return False
        ref = np.stack([np.asarray(loop_fun(x, par)) for x in X[:2]])
        return bool(np.allclose(out, ref, rtol=1e-12, atol=1e-14))

    def _ensure(self, X: np.ndarray, par: np.ndarray) -> None:
        if self._batch_f is not None:
            return
        s, n = self.system, self.n
        # two distinct, generic probe states near the first one (identical or zero states would let a
        # model that mixes up rows and columns pass the comparison)
        rng = np.random.default_rng(12345)
        x0 = X[0]
        X = x0[None, :] + 1e-4 * (1.0 + np.abs(x0))[None, :] * rng.uniform(0.5, 1.5, (2, n)) * np.array([[1.0], [-1.0]])
        self._batch_f = self._probe(s.f, X, par, s.f, (2, n))
        Xc = X.astype(complex)
        Xc[:, 0] += 1e-3j
        self._batch_fc = self._batch_f and self._probe(s.f, Xc, par.astype(complex), s.f, (2, n))
        if s.jac_x is not None:
            self._batch_jx = self._probe(s.jac_x, X, par, s.jac_x, (2, n, n))
        if s.jac_p is not None:
            self._batch_jp = self._probe(s.jac_p, X, par, s.jac_p, (2, n, s.npar))

    # ---- evaluations ------------------------------------------------------------------------------
    def f(self, X: np.ndarray, par: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        par = np.asarray(par, dtype=float)
        self._ensure(X, par)
        self.n_calls += 1
        if self._batch_f:
            return np.asarray(self.system.f(X, par), dtype=float)
        return np.stack([np.asarray(self.system.f(x, par), dtype=float) for x in X])

    def f_jac(self, X: np.ndarray, par: np.ndarray, free: int):
        """f (M, n), df/dx (M, n, n) and df/dp_free (M, n) at the states X (M, n).

        Two exact routes: the system's own batched `jac_x` (with df/dp_free by one complex-step call on
        f, or `jac_p`) when it takes batches; else the complex step on f over all points at once (two
        batched calls: the M states with their n perturbations, then the free parameter perturbed);
        else a per-point loop. The route is fixed at the first call, so that runs are reproducible.
        """
        X = np.asarray(X, dtype=float)
        par = np.asarray(par, dtype=float)
        s = self.system
        fused = getattr(s, "f_jac_batch", None)     # a compiled system: all three in one compiled call
        if fused is not None:
            self.n_calls += 1
            return fused(X, par, free)
        self._ensure(X, par)
        if self._route is None:            # fixed once per run, so that runs are reproducible
            own = s.jac_x is not None and bool(self._batch_jx) and (s.jac_p is not None or self._batch_fc)
            if s.meta.get("analytic_jacobian", False) and s.jac_x is not None:
                self._route = "own"
            else:
                self._route = "own" if own or not self._batch_fc else "complex"
        return self._complex_step(X, par, free) if self._route == "complex" else self._own(X, par, free)

    def _probe_xp(self, X, par, free) -> bool:
        """Whether the system's `dfdxp` takes the batch X[:2] and agrees with its per-point call."""
        s = self.system
        try:
            out = np.asarray(s.dfdxp(X[:2], par, [free]))
        except BATCH_REFUSALS:
            return False
        if out.shape != (min(2, X.shape[0]), self.n, self.n + 1):
            return False
        ref = np.stack([np.asarray(s.dfdxp(x, par, [free])) for x in X[:2]])
        return bool(np.allclose(out, ref, rtol=1e-12, atol=1e-14))

    def _complex_step(self, X, par, free):
        s, n, M = self.system, self.n, X.shape[0]
        Xc = np.repeat(X[None, :, :], n + 1, axis=0).astype(complex)       # (n+1, M, n)
        Xc[1:, :, :] += 1j * _H * np.eye(n)[:, None, :]
        out = np.asarray(s.f(Xc.reshape(-1, n), par.astype(complex))).reshape(n + 1, M, n)
        self.n_calls += 2
        fx = out[0].real.copy()
        A = np.transpose(out[1:].imag / _H, (1, 2, 0))                      # (M, n_out, n_in)
        parc = par.astype(complex)
        parc[free] += 1j * _H
        B = np.imag(s.f(X.astype(complex), parc)) / _H
        return fx, np.ascontiguousarray(A), np.asarray(B, dtype=float)

    def _own(self, X, par, free):
        s, n, M = self.system, self.n, X.shape[0]
        fx = self.f(X, par)
        if self._fused_xp is None:          # a system's own [f_x f_p[:, cols]] (one compiled call), if it batches
            self._fused_xp = (type(s).dfdxp is not ODESystem.dfdxp and bool(self._batch_jx)
                              and self._probe_xp(X, par, free))
        if self._fused_xp:
            J = np.asarray(s.dfdxp(X, par, [free]))
            if J.shape == (M, n, n + 1):
                return fx, np.ascontiguousarray(J[:, :, :n]), np.ascontiguousarray(J[:, :, n])
        if s.jac_x is not None:
            A = np.asarray(s.jac_x(X, par)) if self._batch_jx else np.stack([s.dfdx(x, par) for x in X])
        else:
            A = np.stack([s.dfdx(x, par) for x in X])
        if self._batch_fc:                  # only the free column: one complex call beats the full jac_p
            parc = par.astype(complex)
            parc[free] += 1j * _H
            B = np.imag(s.f(X.astype(complex), parc)) / _H
        elif s.jac_p is not None:
            Bf = np.asarray(s.jac_p(X, par)) if self._batch_jp else np.stack([s.dfdp(x, par) for x in X])
            B = Bf[:, :, free]
        else:
            B = np.empty((M, n))
            for m, x in enumerate(X):
                parc = par.astype(complex)
                parc[free] += 1j * _H
                B[m] = np.imag(s.f(x.astype(complex), parc)) / _H
        return fx, np.asarray(A, dtype=float), np.asarray(B, dtype=float)

    def f_par(self, X: np.ndarray, par: np.ndarray, free: int) -> np.ndarray:
        """df/dp_free (M, n) at the states X (M, n) alone: one complex-step call on f where it takes complex
        batches, else the system's own `jac_p` (or the route of `f_jac`)."""
        X = np.asarray(X, dtype=float)
        par = np.asarray(par, dtype=float)
        self._ensure(X, par)
        if self._batch_fc:
            parc = par.astype(complex)
            parc[free] += 1j * _H
            self.n_calls += 1
            return np.asarray(np.imag(self.system.f(X.astype(complex), parc)) / _H, dtype=float)
        return self.f_jac(X, par, free)[2]

    def jac_x(self, X: np.ndarray, par: np.ndarray) -> np.ndarray:
        """df/dx only (M, n, n)."""
        return self.f_jac(X, par, 0)[1]
