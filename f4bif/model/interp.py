"""Complex-step-safe piecewise-polynomial interpolants (natural cubic, linear, PCHIP, Akima) in one and two variables."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from f4bif.errors import OutOfTableRange  # noqa: F401  (re-exported)

KINDS = ("cubic", "linear", "pchip", "akima")


def _check_breakpoints(x: np.ndarray, name: str) -> None:
    if x.ndim != 1 or x.size < 2:
        raise ValueError(f"{name}: breakpoints must be a 1-D array of at least 2 values")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name}: breakpoints must be finite")
    bad = np.nonzero(np.diff(x) <= 0)[0]
    if bad.size:
        i = bad[0]
        raise ValueError(f"{name}: breakpoints must increase strictly ({x[i]!r} is followed by {x[i + 1]!r})")


def _trailing(h: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Interval widths h (m,) shaped to broadcast against y's trailing dimensions."""
    return h.reshape((-1,) + (1,) * (y.ndim - 1))


def _natural_cubic(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Coefficients (4, m, ...) of the natural cubic spline through (x, y) (second derivative 0 at both ends).

    The second derivatives M at the interior breakpoints solve the spline's tridiagonal system
    h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (s_i - s_{i-1}), s_i the chord slopes; the
    system has at most a few dozen unknowns, so a dense solve is exact to rounding and cheap."""
    h = np.diff(x)
    hy = _trailing(h, y)
    s = np.diff(y, axis=0) / hy
    n = x.size
    M = np.zeros_like(y)
    if n > 2:
        A = np.zeros((n - 2, n - 2))
        i = np.arange(n - 2)
        A[i, i] = 2.0 * (h[:-1] + h[1:])
        A[i[1:], i[:-1]] = h[1:-1]
        A[i[:-1], i[1:]] = h[1:-1]
        rhs = 6.0 * (s[1:] - s[:-1])
        M[1:-1] = np.linalg.solve(A, rhs.reshape(n - 2, -1)).reshape(rhs.shape)
    return np.stack([(M[1:] - M[:-1]) / (6.0 * hy), 0.5 * M[:-1],
                     s - hy * (2.0 * M[:-1] + M[1:]) / 6.0, y[:-1]])


def _pchip_end_slope(h0, h1, m0, m1):
    """The end slope of the monotone cubic: the three-point formula, zero when its sign differs from the end
    chord's, limited to 3 m0 when the first two chords differ in sign (Fritsch-Carlson / Moler)."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    d = np.where(np.sign(d) != np.sign(m0), 0.0, d)
    return np.where((np.sign(d) == np.sign(m0)) & (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0)),
                    3.0 * m0, d)


def _pchip(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Coefficients (4, m, ...) of the shape-preserving piecewise cubic Hermite interpolant (PCHIP).

    Interior slopes: the weighted harmonic mean of the neighbouring chord slopes, zero where they differ in
    sign or either is zero (Fritsch and Butland); end slopes by `_pchip_end_slope`. The same construction as
    scipy's `PchipInterpolator`, against which the tests check it to rounding."""
    h = np.diff(x)
    hy = _trailing(h, y)
    m = np.diff(y, axis=0) / hy
    d = np.zeros_like(y)
    w1 = 2.0 * hy[1:] + hy[:-1]
    w2 = hy[1:] + 2.0 * hy[:-1]
    flat = (np.sign(m[1:]) != np.sign(m[:-1])) | (m[1:] == 0.0) | (m[:-1] == 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        hm = (w1 + w2) / (w1 / m[:-1] + w2 / m[1:])
    d[1:-1] = np.where(flat, 0.0, hm)
    d[0] = _pchip_end_slope(hy[0], hy[1], m[0], m[1])
    d[-1] = _pchip_end_slope(hy[-1], hy[-2], m[-1], m[-2])
    return np.stack([(d[:-1] + d[1:] - 2.0 * m) / hy ** 2, (3.0 * m - 2.0 * d[:-1] - d[1:]) / hy, d[:-1], y[:-1]])


def pp_coefficients(x: np.ndarray, y: np.ndarray, kind: str) -> np.ndarray:
    """Piecewise-polynomial coefficients c[k, i, ...] (highest power first) on [x_i, x_{i+1}].

    On interval i the value is sum_k c[k, i] (t - x_i)^(K-1-k), as scipy's `PPoly`. `y` may carry
    trailing dimensions (several tables on one grid). The natural cubic and PCHIP pieces are built here with
    numpy (scipy.interpolate, with the scipy.optimize it imports, costs about 0.5 s at every start-up); Akima
    comes from scipy.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if kind in ("cubic", "pchip", "akima") and x.size < 3:   # through two points: the straight line
        kind = "linear"
    if kind == "akima" and x.size < 5:      # Akima's slopes need five points: the natural spline instead
        kind = "cubic"
    if kind == "cubic":
        return _natural_cubic(x, y)
    if kind == "linear":
        slope = np.diff(y, axis=0) / _trailing(np.diff(x), y)
        return np.stack([slope, y[:-1]])
    if kind == "pchip":
        return _pchip(x, y)
    if kind == "akima":
        from scipy.interpolate import Akima1DInterpolator  # deferred: 0.5 s import

        return np.asarray(Akima1DInterpolator(x, y, axis=0).c)
    raise ValueError(f"interpolation kind {kind!r} is not one of {list(KINDS)}")


def locate(x: np.ndarray, t, name: str):
    """Interval index (from the real part) and offset t - x_i (complex kept); raises outside [x_0, x_m]."""
    t = np.asarray(t)
    tr = np.real(t)
    lo, hi = x[0], x[-1]
    last = x.size - 2
    if tr.ndim == 0:                                   # one point: skip the array machinery
        v = float(tr)
        if not (lo <= v <= hi):
            raise OutOfTableRange(name, v, lo, hi)
        i = min(int(np.searchsorted(x, v, side="right")) - 1, last)
        return i, t - x[i]
    inside = (tr >= lo) & (tr <= hi)
    if not inside.all():
        raise OutOfTableRange(name, tr[~inside].ravel()[0], lo, hi)
    idx = np.minimum(np.searchsorted(x, tr, side="right") - 1, last)
    return idx, t - x[idx]


def horner(c: np.ndarray, idx, dt):
    """Evaluate coefficients c[k, i, ...] at intervals idx with offsets dt (complex-safe)."""
    blk = c[:, idx]                      # (K, *shape(idx), ...)
    extra = blk.ndim - 1 - np.ndim(idx)
    d = dt.reshape(np.shape(dt) + (1,) * extra) if extra else dt
    out = blk[0] * np.ones_like(d)
    for k in range(1, blk.shape[0]):
        out = out * d + blk[k]
    return out


class Interpolant1D:
    """y(t) on breakpoints x, evaluated by Horner in complex arithmetic: exact complex-step derivatives."""

    def __init__(self, x, c, kind: str, name: str = "x"):
        self.x = np.asarray(x, dtype=float)
        self.c = np.asarray(c, dtype=float)
        self.kind = kind
        self.name = name

    @property
    def domain(self) -> tuple[float, float]:
        return float(self.x[0]), float(self.x[-1])

    def __call__(self, t):
        idx, dt = locate(self.x, t, self.name)
        return horner(self.c, idx, dt)

    def derivative(self, nu: int = 1) -> "Interpolant1D":
        c = self.c
        for _ in range(nu):
            k = c.shape[0]
            if k == 1:
                c = np.zeros_like(c)
                break
            powers = np.arange(k - 1, 0, -1).reshape((-1,) + (1,) * (c.ndim - 1))
            c = c[:-1] * powers
        return Interpolant1D(self.x, c, self.kind, self.name)


def make_interpolant(x, y, kind: str = "cubic", name: str = "x") -> Interpolant1D:
    """Interpolant of kind 'cubic' (natural spline, default) | 'linear' | 'pchip' | 'akima'.

    The piecewise polynomial is built once here; calls locate the interval from the real part of the
    argument and evaluate in complex arithmetic, so f(t + ih) gives f'(t) h exactly. Outside
    [x[0], x[-1]] a call raises `OutOfTableRange(name, value, lo, hi)`.
    """
    if kind not in KINDS:
        raise ValueError(f"interpolation kind {kind!r} is not one of {list(KINDS)}")
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    _check_breakpoints(x, name)
    if y.shape[0] != x.size:
        raise ValueError(f"{name}: {x.size} breakpoints but {y.shape[0]} values")
    if not np.all(np.isfinite(y)):
        raise ValueError(f"{name}: table values must be finite")
    return Interpolant1D(x, pp_coefficients(x, y, kind), kind, name)


class Interpolant2D:
    """z(s, t) as a piecewise polynomial in both variables, complex-safe in both arguments.

    Built as: in t, one spline of the chosen kind per s-row; then, in s, a spline of the same kind of
    every t-coefficient. For the linear kinds ('cubic', 'linear') this is exactly the tensor-product
    spline: the spline in t through the values of the per-t-column splines in s.
    """

    def __init__(self, xs, xt, z, kind: str = "cubic", names: tuple[str, str] = ("x", "y")):
        if kind not in KINDS:
            raise ValueError(f"interpolation kind {kind!r} is not one of {list(KINDS)}")
        self.xs = np.asarray(xs, dtype=float)
        self.xt = np.asarray(xt, dtype=float)
        z = np.asarray(z, dtype=float)
        _check_breakpoints(self.xs, names[0])
        _check_breakpoints(self.xt, names[1])
        if z.shape != (self.xs.size, self.xt.size):
            raise ValueError(f"table shape {z.shape} does not match grid ({self.xs.size}, {self.xt.size})")
        if not np.all(np.isfinite(z)):
            raise ValueError("table values must be finite")
        self.kind = kind
        self.names = names
        self._z = z

    @cached_property
    def c(self) -> np.ndarray:
        """The coefficients (Ks, ms, Kt, mt), computed on first use (loading a model to check it needs none)."""
        ct = pp_coefficients(self.xt, self._z.T, self.kind)  # (Kt, mt, ns)
        kt, mt = ct.shape[:2]
        flat = np.moveaxis(ct, -1, 0).reshape(self.xs.size, kt * mt)
        cs = pp_coefficients(self.xs, flat, self.kind)       # (Ks, ms, Kt*mt)
        return cs.reshape(cs.shape[0], cs.shape[1], kt, mt)  # (Ks, ms, Kt, mt)

    def __call__(self, s, t):
        s, t = np.broadcast_arrays(np.asarray(s), np.asarray(t))
        i, s_off = locate(self.xs, s, self.names[0])       # interval and offset s - xs[i]
        j, t_off = locate(self.xt, t, self.names[1])
        blk = self.c[:, i, :, j]                           # (*shape, Ks, Kt)
        acc = blk[..., 0, :] * np.ones_like(s_off)[..., None]
        for k in range(1, blk.shape[-2]):
            acc = acc * s_off[..., None] + blk[..., k, :]
        out = acc[..., 0] * np.ones_like(t_off)
        for k in range(1, acc.shape[-1]):
            out = out * t_off + acc[..., k]
        return out


def make_interpolant_2d(xs, xt, z, kind: str = "cubic", names: tuple[str, str] = ("x", "y")) -> Interpolant2D:
    """Two-variable interpolant (see `Interpolant2D`); raises `OutOfTableRange` outside either grid."""
    return Interpolant2D(xs, xt, z, kind, names)
