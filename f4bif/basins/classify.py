"""Trajectories measured against known attractors, chunk by chunk, then labelled over the whole sample.

`measure_chunk` integrates one chunk of initial conditions (`simulate_batch`) and keeps, per trajectory,
only numbers that depend on that trajectory alone (final state, distances to each attractor over the
tail, settle times, the tail's amplitude and period), so that the result is the same bit for bit however
the sample is cut into chunks. `assign_labels` then names each trajectory's attractor, clustering the
final states that match no known attractor into new ones, in sample order (deterministic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Sequence

import numpy as np

from f4bif.basins.attractors import Attractor
from f4bif.simulate.integrate_batch import BatchOptions, simulate_batch

DEPARTED = "left the tables"
UNSETTLED = "not settled"


@dataclass(frozen=True)
class BasinSettings:
    """How trajectories are run and judged (internal units).

    `scale` (n,): what one unit of distance is in each state (e.g. 2 deg in angles, 5 deg/s in rates);
    distances are max_i |dx_i| / scale_i. A trajectory is on an attractor when it stays within `tol`
    of it over the last `tail` seconds (and, for a cycle, its amplitude is within `tol` and its period
    within `period_tol`, relative). `wrap` names angle states compared modulo 360 deg.
    """

    t_span: tuple[float, float]
    scale: tuple[float, ...]
    tail: float = 10.0
    sample_rate: float = 10.0
    tol: float = 1.0
    period_tol: float = 0.1
    wrap: tuple[int, ...] = ()
    batch: dict[str, Any] = field(default_factory=dict)     # BatchOptions keywords (method, rtol, atol, ...)

    def __post_init__(self):
        t0, t1 = self.t_span
        if not t1 > t0:
            raise ValueError(f"t_span {self.t_span}: need t_end > t_start")
        if not 0 < self.tail <= t1 - t0:
            raise ValueError(f"tail ({self.tail:g} s) must be > 0 and at most the run length ({t1 - t0:g} s)")
        if not all(s > 0 for s in self.scale):
            raise ValueError("scale must be > 0 in every state")

    def options(self) -> BatchOptions:
        return BatchOptions(**{**self.batch, "sample_rate": self.sample_rate})


@dataclass
class ChunkMeasures:
    """Per-trajectory measures of one chunk (rows in sample order); K = number of known attractors."""

    x_final: np.ndarray          # (N, n)
    t_final: np.ndarray          # (N,)
    status: np.ndarray           # (N,) 0 ran to the end, 1 left the tables
    stop_variable: np.ndarray    # (N,) object
    dist_final: np.ndarray       # (N, K) distance of the final state to each attractor
    dist_tail: np.ndarray        # (N, K) largest distance to each attractor over the tail
    settle: np.ndarray           # (N, K) time from which the trajectory stays within tol of it (nan: never)
    tail_lo: np.ndarray          # (N, n) state range over the tail
    tail_hi: np.ndarray
    half_amp: np.ndarray         # (N, n) amplitude over the first half of the tail
    last_amp: np.ndarray         # (N, n) amplitude over the second half of the tail
    period: np.ndarray           # (N,) period of the tail's oscillation (nan: none found)
    settle_self: np.ndarray      # (N,) time from which it stays within tol of its own tail's range

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    @classmethod
    def concat(cls, parts: Sequence["ChunkMeasures"]) -> "ChunkMeasures":
        return cls(**{k: np.concatenate([getattr(p, k) for p in parts]) for k in cls.names()})

    def as_dict(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in self.names()}


def _diff(X, P, wrap):
    d = X - P
    if wrap:
        w = list(wrap)
        d[..., w] = (d[..., w] + math.pi) % (2 * math.pi) - math.pi
    return d


def distance(X, att: Attractor, scale, wrap=()) -> np.ndarray:
    """Scaled distance of rows X (..., n) to the attractor's point set: min over points of max_i |dx_i|/s_i."""
    X = np.asarray(X, float)
    best = np.full(X.shape[:-1], np.inf)
    for p in att.points:
        best = np.minimum(best, np.max(np.abs(_diff(X, p, wrap)) / scale, axis=-1))
    return best


def _settle_time(t, inside) -> np.ndarray:
    """(N,) first sample time from which `inside` (M, N) holds to the end; nan where the last sample is out."""
    M = inside.shape[0]
    out_rev = np.argmax(~inside[::-1], axis=0)          # samples at the end that are inside
    all_in = inside.all(axis=0)
    k = np.where(all_in, 0, M - out_rev)
    res = np.where(k < M, t[np.minimum(k, M - 1)], np.nan)
    return res


def _period(t, y) -> float:
    """Mean spacing of the upward crossings of y's mean (linear interpolation); nan below one full period."""
    s = y - 0.5 * (y.max() + y.min())
    i = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    if i.size < 2:
        return float("nan")
    tc = t[i] + (t[i + 1] - t[i]) * (-s[i] / (s[i + 1] - s[i]))
    return float(np.mean(np.diff(tc)))


def measure_chunk(model, X0, controls, settings: BasinSettings,
                  attractors: Sequence[Attractor] = (), *, schedules=(), feedback=(), actuators=()) -> ChunkMeasures:
    """Run the chunk X0 (N, n) and measure each trajectory against `attractors` (see `ChunkMeasures`)."""
    s = settings
    scale = np.asarray(s.scale, float)
    b = simulate_batch(model, X0, controls, s.t_span, schedules=schedules, feedback=feedback,
                       actuators=actuators, options=s.options())
    t, x = b.t, b.x                          # (M,), (M, N, n)
    tail = t >= s.t_span[1] - s.tail - 1e-9
    half = tail & (t < s.t_span[1] - 0.5 * s.tail - 1e-9)
    xt = x[tail]
    N, K = b.n, len(attractors)
    dist_final = np.empty((N, K))
    dist_tail = np.empty((N, K))
    settle = np.empty((N, K))
    for k, a in enumerate(attractors):
        d = distance(x, a, scale, s.wrap)    # (M, N)
        dist_final[:, k] = distance(b.x_final, a, scale, s.wrap)
        dist_tail[:, k] = d[tail].max(axis=0)
        settle[:, k] = _settle_time(t, d <= s.tol)
    lo, hi = xt.min(axis=0), xt.max(axis=0)
    xh = x[half] if half.any() else xt
    xl = x[tail & ~half] if (tail & ~half).any() else xt
    half_amp = xh.max(axis=0) - xh.min(axis=0)
    last_amp = xl.max(axis=0) - xl.min(axis=0)
    amp = (hi - lo) / scale
    period = np.full(N, np.nan)
    for i in range(N):
        j = int(np.argmax(amp[i]))
        if amp[i, j] > s.tol:
            period[i] = _period(t[tail], xt[:, i, j])
    inside = np.all((x >= lo[None] - s.tol * scale) & (x <= hi[None] + s.tol * scale), axis=2)
    return ChunkMeasures(x_final=b.x_final, t_final=b.t_final, status=np.asarray(b.status, int),
                         stop_variable=np.asarray(b.stop_variable, dtype=object), dist_final=dist_final,
                         dist_tail=dist_tail, settle=settle, tail_lo=lo, tail_hi=hi, half_amp=half_amp, last_amp=last_amp,
                         period=period, settle_self=_settle_time(t, inside))


@dataclass
class Labels:
    """Each trajectory's attractor: `code` indexes `names`; `kinds[c]` is equilibrium, cycle, new point,
    new cycle, departed or unsettled; `centres[c]` a representative state (nan rows for the last two)."""

    code: np.ndarray
    names: list[str]
    kinds: list[str]
    centres: np.ndarray
    distance: np.ndarray
    settle_time: np.ndarray

    def fractions(self) -> dict[str, float]:
        n = max(self.code.size, 1)
        return {name: float(np.count_nonzero(self.code == c)) / n for c, name in enumerate(self.names)}

    def counts(self) -> dict[str, int]:
        return {name: int(np.count_nonzero(self.code == c)) for c, name in enumerate(self.names)}


def _cluster(features: np.ndarray, radius: float) -> np.ndarray:
    """Greedy clustering in row order: a row joins the nearest earlier centre within `radius` (max-norm)."""
    centres: list[np.ndarray] = []
    out = np.empty(len(features), int)
    for i, f in enumerate(features):
        if centres:
            d = np.max(np.abs(np.asarray(centres) - f), axis=1)
            j = int(np.argmin(d))
            if d[j] <= radius:
                out[i] = j
                continue
        centres.append(f)
        out[i] = len(centres) - 1
    return out


def assign_labels(m: ChunkMeasures, attractors: Sequence[Attractor], settings: "BasinSettings") -> Labels:
    """Name each trajectory's attractor (see the module docstring); new attractors are numbered in the
    order their first trajectory appears in the sample."""
    s = settings
    scale = np.asarray(s.scale, float)
    N, K = m.status.size, len(attractors)
    ok = m.status == 0
    amp = (m.tail_hi - m.tail_lo) / scale
    match = np.zeros((N, K), bool)
    for k, a in enumerate(attractors):
        good = ok & (m.dist_tail[:, k] <= s.tol)
        if a.kind == "cycle":
            good &= np.max(np.abs(amp - a.amplitude / scale), axis=1) <= s.tol
            if math.isfinite(a.period):
                rel = np.abs(m.period - a.period) / a.period
                good &= ~(rel > s.period_tol)          # an unmeasured period (nan) does not veto
        if a.kind == "equilibrium":      # settled by the end, still closing in slowly: the same point
            good |= ok & (m.dist_final[:, k] <= s.tol) & (amp.max(axis=1) <= s.tol)
        match[:, k] = good
    code = np.full(N, -1)
    dist = np.full(N, np.inf) if K == 0 else np.min(m.dist_final, axis=1)
    settle = np.full(N, np.nan)
    if K:
        dt = np.where(match, m.dist_tail, np.inf)
        k = np.argmin(dt, axis=1)
        hit = match.any(axis=1)
        code[hit] = k[hit]
        dist[hit] = m.dist_final[hit, k[hit]]
        settle[hit] = m.settle[hit, k[hit]]
    names = [a.label for a in attractors]
    kinds = [a.kind for a in attractors]
    centres = [a.state for a in attractors]
    rest = np.nonzero(ok & (code < 0))[0]
    point = amp[rest].max(axis=1, initial=0.0) <= s.tol if rest.size else np.zeros(0, bool)
    steady = np.max(np.abs(m.half_amp[rest] - m.last_amp[rest]) / scale, axis=1, initial=0.0) <= s.tol \
        if rest.size else np.zeros(0, bool)
    cyc = ~point & steady & np.isfinite(m.period[rest])
    for kind, sel, feats in (
            ("new point", point, lambda r: m.x_final[r] / scale),
            ("new cycle", cyc, lambda r: np.column_stack([0.5 * (m.tail_lo[r] + m.tail_hi[r]) / scale, amp[r],
                                                          m.period[r] / (s.period_tol * m.period[r].mean())]))):
        rows = rest[sel]
        if not rows.size:
            continue
        cl = _cluster(feats(rows), 2.0 * s.tol)
        for j in range(cl.max() + 1):
            members = rows[cl == j]
            c = len(names)
            names.append(f"{kind} {sum(1 for kd in kinds if kd == kind) + 1}")
            kinds.append(kind)
            centres.append(m.x_final[members[0]] if kind == "new point"
                           else 0.5 * (m.tail_lo[members[0]] + m.tail_hi[members[0]]))
            code[members] = c
            settle[members] = m.settle_self[members]
    n = m.x_final.shape[1]
    for special, sel in ((DEPARTED, ~ok), (UNSETTLED, ok & (code < 0))):
        names.append(special)
        kinds.append("departed" if special == DEPARTED else "unsettled")
        centres.append(np.full(n, np.nan))
        code[sel] = len(names) - 1
    return Labels(code=code, names=names, kinds=kinds, centres=np.asarray(centres, float).reshape(-1, n),
                  distance=dist, settle_time=settle)
