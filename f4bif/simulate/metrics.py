"""Measures of a time history: capture of a high-alpha trim (final alpha, overshoot, speed drop) and departure."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEG = np.pi / 180.0


@dataclass(frozen=True)
class Transition:
    """Internal units. `overshoot` = max alpha after the first crossing of `alpha_min` - final alpha."""

    reached: bool            # alpha >= alpha_min over the final window, run finished
    alpha_final: float       # mean over the final window
    alpha_max: float         # after the first crossing of alpha_min
    overshoot: float
    t_cross: float           # first time alpha >= alpha_min (nan if never)
    V0: float
    V_final: float
    symmetric: bool          # |beta|, |phi|, |p|, |r| small over the final window
    beta_max_final: float
    p_max_final: float
    alpha_spread_final: float   # max - min of alpha over the final window

    @property
    def V_drop(self) -> float:
        return self.V0 - self.V_final


def transition(res, alpha_min: float = 40 * DEG, window: float = 10.0, beta_tol: float = 1.0 * DEG,
               rate_tol: float = 2.0 * DEG) -> Transition:
    """How a run reaches symmetric flight at alpha >= alpha_min: final values over the last `window` s."""
    t, a, V = res.t, res.state("alpha"), res.state("V")
    fin = t >= t[-1] - window
    cross = np.nonzero(a >= alpha_min)[0]
    t_cross = float(t[cross[0]]) if cross.size else float("nan")
    a_final = float(np.mean(a[fin]))
    a_max = float(np.max(a[cross[0]:])) if cross.size else float(np.max(a))
    bmax = float(np.max(np.abs(res.state("beta")[fin])))
    pmax = float(np.max(np.abs(res.state("p")[fin])))
    rmax = float(np.max(np.abs(res.state("r")[fin])))
    sym = bmax <= beta_tol and pmax <= rate_tol and rmax <= rate_tol
    return Transition(reached=bool(res.status == 0 and np.all(a[fin] >= alpha_min)), alpha_final=a_final,
                      alpha_max=a_max, overshoot=a_max - a_final, t_cross=t_cross, V0=float(V[0]),
                      V_final=float(np.mean(V[fin])), symmetric=bool(sym), beta_max_final=bmax,
                      p_max_final=pmax, alpha_spread_final=float(np.ptp(a[fin])))


@dataclass(frozen=True)
class Departure:
    """Internal units. Wing rock: a roll oscillation (|p| above `p_rock`, p changing sign); departure:
    |beta| above `beta_dep`, or |r| above `r_spin`, or the run leaving the aerodynamic tables."""

    departed: bool
    t_wing_rock: float       # nan if none
    t_departure: float       # nan if none
    reason: str
    p_max: float
    beta_max: float
    r_max: float
    alpha_max: float
    spin: bool               # over the final `window`: mean |r| >= r_spin at alpha >= 30 deg, or tables left
    r_mean_final: float


def departure(res, p_rock: float = 20 * DEG, beta_dep: float = 15 * DEG, r_spin: float = 20 * DEG,
              window: float = 10.0) -> Departure:
    t = res.t
    p, b, r, a = (res.state(k) for k in ("p", "beta", "r", "alpha"))
    t_rock = float("nan")
    big = np.nonzero(np.abs(p) >= p_rock)[0]
    if big.size:
        signs = np.sign(p[big])
        flips = np.nonzero(np.diff(signs) != 0)[0]
        if flips.size:
            t_rock = float(t[big[0]])
    reasons = []
    cand = []
    ib = np.nonzero(np.abs(b) >= beta_dep)[0]
    if ib.size:
        cand.append((float(t[ib[0]]), f"|beta| reached {np.degrees(beta_dep):g} deg"))
    ir = np.nonzero(np.abs(r) >= r_spin)[0]
    if ir.size:
        cand.append((float(t[ir[0]]), f"|r| reached {np.degrees(r_spin):g} deg/s"))
    if res.status == 1:
        cand.append((float(t[-1]), res.message))
    t_dep = min(c[0] for c in cand) if cand else float("nan")
    reasons = [c[1] for c in sorted(cand)]
    fin = t >= t[-1] - window
    r_mean = float(np.mean(np.abs(r[fin])))
    spin = bool(res.status == 1 or (r_mean >= r_spin and np.mean(a[fin]) >= 30 * DEG))
    return Departure(departed=bool(cand), t_wing_rock=t_rock, t_departure=t_dep, reason="; ".join(reasons),
                     p_max=float(np.max(np.abs(p))), beta_max=float(np.max(np.abs(b))),
                     r_max=float(np.max(np.abs(r))), alpha_max=float(np.max(a)), spin=spin, r_mean_final=r_mean)
