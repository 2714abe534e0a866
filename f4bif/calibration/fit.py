"""Least-squares fit of a few reconstruction knots to measured dynamics (T1, T1b, T4), with f4bif's own trim/eigen tools."""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, least_squares

from f4bif.calibration import reconstruct as R
from f4bif.calibration import trimline as TL
from f4bif.calibration import wingrock
from f4bif.calibration.model import aircraft
from f4bif.continuation.lyapunov import first_lyapunov
from f4bif.units import DEG

THRUST = 60000.0


@dataclass
class Goal:
    """A measured quantity pulled toward `value` with weight 1/scale (display units)."""
    name: str
    value: float
    scale: float


@dataclass
class Knob:
    """One knot value the fit may move, within [lo, hi] (bounds keep the curve physically reasoned)."""
    curve: str
    alpha_deg: float
    lo: float
    hi: float


@dataclass
class FitSpec:
    knobs: list[Knob]
    goals: list[Goal]
    regularisation: float = 0.05       # weight of (move / knot span) in the residual
    extra: dict = field(default_factory=dict)


def measure(ac) -> dict[str, float]:
    """Quantities of the symmetric branch, display units: Hopf (alpha, delta_stab, frequency), alpha at
    delta_stab = -8 deg, and the ends of the stable high-alpha segment of the trim line."""
    u0 = np.array([0.0, 0.0, 0.0, THRUST, 0.0])
    out: dict[str, float] = {}
    h = TL.hopf_on_line(ac, 10 * DEG, 28 * DEG, u0)
    out["hopf_alpha"] = h.alpha / DEG
    out["hopf_delta_stab"] = h.control / DEG
    out["hopf_frequency"] = h.frequency
    out["hopf_lateral_share"] = h.lateral_share
    sysm = ac.as_system(free="delta_stab", controls={"thrust": THRUST})
    out["hopf_l1_x1e4"] = 1e4 * first_lyapunov(sysm, h.x, h.u, h.frequency)

    def ds_minus(a, target):
        return TL.symmetric_trim(ac, a, u0, guess=(100.0, 0.2, -0.1)).u[0] - target

    out["alpha_at_m8"] = brentq(ds_minus, 10 * DEG, 28 * DEG, args=(-8 * DEG,), xtol=1e-12) / DEG
    out["alpha_at_m11.8"] = brentq(ds_minus, 10 * DEG, 35 * DEG, args=(-11.8 * DEG,), xtol=1e-12) / DEG

    u8 = np.array([-8.0 * DEG, 0.0, 0.0, THRUST, 0.0])
    out["tv_at_40"] = TL.symmetric_trim(ac, 40 * DEG, u8, free=4, guess=(80.0, 0.2, 0.3)).u[4] / DEG

    cache = {"g": (80.0, 0.1, -0.7)}

    def growth(a):
        tp = TL.symmetric_trim(ac, a, u0, guess=cache["g"])
        cache["g"] = (tp.x[TL.V], tp.x[TL.THETA], tp.u[0])
        return float(np.max(tp.eig.real))

    grid = np.arange(30.0, 70.01, 1.0) * DEG
    g = np.array([growth(a) for a in grid])
    st = g < 0
    # the stable segment containing (or nearest to) 45 deg
    idx = np.nonzero(st)[0]
    if idx.size == 0:
        out["t4_lo"], out["t4_hi"] = np.nan, np.nan
        return out
    k0 = idx[np.argmin(np.abs(grid[idx] - 45 * DEG))]
    lo = k0
    while lo > 0 and st[lo - 1]:
        lo -= 1
    hi = k0
    while hi < grid.size - 1 and st[hi + 1]:
        hi += 1
    out["t4_lo"] = brentq(growth, grid[lo - 1], grid[lo], xtol=1e-10) / DEG if lo > 0 else grid[0] / DEG
    out["t4_hi"] = brentq(growth, grid[hi], grid[hi + 1], xtol=1e-10) / DEG if hi < grid.size - 1 else grid[-1] / DEG
    return out


def _overrides(spec: FitSpec, z) -> dict:
    """The knob values z as knot overrides, on top of the spec's fixed `extra['base']` knots (if any)."""
    ov: dict = {c: dict(p) for c, p in spec.extra.get("base", {}).items()}
    for k, v in zip(spec.knobs, z):
        ov.setdefault(k.curve, {})[k.alpha_deg] = float(v)
    return ov


def run_fit(spec: FitSpec, verbose: bool = True):
    """Fit the knobs; returns (overrides, measured quantities, scipy result)."""
    base = R.knot_set(spec.extra.get("base"))
    z0 = np.array([dict(base[k.curve])[float(k.alpha_deg)] for k in spec.knobs])
    span = np.array([k.hi - k.lo for k in spec.knobs])
    lo = np.array([k.lo for k in spec.knobs])
    hi = np.array([k.hi for k in spec.knobs])
    z0 = np.clip(z0, lo + 1e-9, hi - 1e-9)

    def resid(z):
        try:
            ac = aircraft(R.knot_set(_overrides(spec, z)))
            m = measure(ac)
            if spec.extra.get("wingrock"):
                m.update(wingrock.flat(wingrock.measure(ac=ac, to_deg=spec.extra.get("to_deg", -14.0))))
            r = [(m[g.name] - g.value) / g.scale for g in spec.goals]
            r = [x if np.isfinite(x) else 100.0 for x in r]
        except Exception as exc:   # a knot set with no Hopf or no trim: push back hard
            if verbose:
                print("  measure failed:", exc)
            r = [100.0] * len(spec.goals)
        if verbose:
            print("  ", np.round(z, 4), np.round(r, 3))
        return np.concatenate([r, spec.regularisation * (z - z0) / span])

    res = least_squares(resid, z0, bounds=(lo, hi), diff_step=1e-3, xtol=1e-6, ftol=1e-6, max_nfev=60)
    ov = _overrides(spec, res.x)
    ac = aircraft(R.knot_set(ov))
    m = measure(ac)
    if spec.extra.get("wingrock"):
        m.update(wingrock.flat(wingrock.measure(ac=ac, to_deg=spec.extra.get("to_deg", -14.0))))
    return ov, m, res


def store(ov: dict, note: str, version: str) -> None:
    """Merge fitted knots into fitted_knots.json (with the draft value each knot moved from)."""
    fit = R.load_fit()
    fit.setdefault("knots", {})
    fit.setdefault("moved_from", {})
    for curve, pts in ov.items():
        draft = dict(R.knot_set(use_fit=False)[curve])
        for a, v in pts.items():
            fit["knots"].setdefault(curve, {})[f"{float(a):g}"] = round(float(v), 6)
            fit["moved_from"].setdefault(curve, {})[f"{float(a):g}"] = draft[float(a)]
    fit["version"] = version
    fit.setdefault("notes", []).append(note)
    R.FIT_FILE.write_text(json.dumps(fit, indent=1, sort_keys=True) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--measure", action="store_true", help="print the measured quantities of the shipped knots")
    ap.add_argument("--run", choices=sorted(SPECS), help="run one fit of record and store its knots "
                    "(then regenerate the tables with `python -m f4bif.calibration.reconstruct`)")
    ap.add_argument("--explore", choices=sorted(EXPLORED), help="run an explored fit and print its knots and "
                    "measures (nothing is stored)")
    ap.add_argument("--version", default=None, help="version to write with --run")
    args = ap.parse_args(argv)
    if args.explore:
        ov, m, res = run_fit(EXPLORED[args.explore], verbose=False)
        print(json.dumps({c: {f"{a:g}": round(v, 6) for a, v in pts.items()} for c, pts in ov.items()}))
        for k, v in m.items():
            print(f"{k:20s} {v:10.4f}")
    if args.run:
        ov, m, res = run_fit(SPECS[args.run], verbose=True)
        store(ov, f"{args.run}: {res.nfev} evaluations, cost {res.cost:.3g}", args.version or R.load_fit().get("version", "dev"))
        for k, v in m.items():
            print(f"{k:20s} {v:10.4f}")
    if args.measure:
        for k, v in measure(aircraft()).items():
            print(f"{k:20s} {v:10.4f}")
    return 0



# The fit of record (docs/reconstruction.md, "Calibration"): the knots that govern each measured quantity.
SPEC_T1_T4 = FitSpec(
    knobs=[
        Knob("Cm_0", 15, -0.10, -0.02), Knob("Cm_0", 20, -0.14, -0.05),      # trim line near 19 deg
        Knob("Cl_p", 15, -0.35, 0.0), Knob("Cl_p", 20, -0.30, 0.10),         # roll damping loss: Hopf alpha
        Knob("Cl_beta", 15, -1.60, -0.30), Knob("Cl_beta", 20, -1.60, -0.30),  # dihedral: Hopf frequency
        Knob("Cl_p", 40, -0.25, 0.10),                                       # roll damping regained: T4 low end
        Knob("Cl_p", 50, -0.22, 0.05),                                       # roll damping lost: T4 high end
        Knob("Cm_de", 25, -0.55, -0.33), Knob("Cm_0", 25, -0.24, -0.12),    # tail in the wing wake
        Knob("Cn_beta", 20, -0.03, 0.04),                                    # fin in the wake: Hopf l1
        Knob("Cm_0", 40, -0.32, -0.20),                                      # high-alpha pitch break (T5)
    ],
    goals=[
        Goal("hopf_alpha", 19.4, 0.1), Goal("hopf_delta_stab", -8.5, 0.06), Goal("hopf_frequency", 5.5, 0.3),
        Goal("alpha_at_m8", 18.6, 0.1), Goal("t4_lo", 40.0, 0.4), Goal("t4_hi", 53.0, 0.4),
        Goal("alpha_at_m11.8", 21.5, 0.3), Goal("hopf_l1_x1e4", -1.5, 0.3),
        Goal("tv_at_40", 17.84, 0.1),          # design target T5: nozzle angle trimming 40 deg at -8 deg     # trim alpha where the paper's wing-rock cycle tori (T2)
    ],
)

# The smaller fits of record (fitted_knots.json notes, fits 4-6), run after SPEC_T1_T4.
SPEC_T5 = FitSpec(knobs=[Knob("Cm_0", 40, -0.32, -0.20)],
                  goals=[Goal("tv_at_40", 17.84, 0.1), Goal("t4_lo", 40.0, 0.4)])
SPEC_T1B_REFIT = FitSpec(knobs=[Knob("Cm_0", 15, -0.10, 0.0), Knob("Cm_0", 20, -0.14, -0.05)],
                         goals=[Goal("hopf_delta_stab", -8.5, 0.06), Goal("alpha_at_m8", 18.6, 0.1)])
SPEC_T4_ENDS = FitSpec(knobs=[Knob("Cl_p", 40, -0.25, 0.10), Knob("Cl_p", 50, -0.22, 0.05)],
                       goals=[Goal("t4_lo", 40.0, 0.4), Goal("t4_hi", 53.0, 0.4)])
# Explored, not of record (docs/reconstruction.md, "Wing-rock amplitude and torus"): the wing-rock cycle's
# size at delta_stab = -11.8 deg (continued from the Hopf point, f4bif.calibration.wingrock) with roll
# damping and dihedral just above the Hopf alpha, the Hopf point (T1) and the trim at -8 deg (T1b) held by
# the knots of fit 5 and the roll-damping knot at 20 deg. Run on top of Cl_beta 30 deg = -0.70 (by hand).
# It reaches the paper's amplitudes but leaves the trim line past the Hopf point only weakly unstable.
SPEC_T2_WINGROCK = FitSpec(
    knobs=[Knob("Cm_0", 15, -0.10, 0.0), Knob("Cm_0", 20, -0.14, -0.05),
           Knob("Cl_p", 20, -0.30, 0.10),                                    # roll damping at wing-rock onset
           Knob("Cl_p", 25, -0.10, 0.08),                                    # roll damping regained above it
           Knob("Cl_beta", 25, -1.25, -0.80)],                               # effective dihedral past 20 deg
    goals=[Goal("hopf_alpha", 19.4, 0.1), Goal("hopf_delta_stab", -8.5, 0.06), Goal("alpha_at_m8", 18.6, 0.1),
           Goal("wr_phi_amp", 30.0, 2.0), Goal("wr_beta_amp", 10.0, 1.0), Goal("wr_alpha_max", 22.0, 1.0)],
    extra={"wingrock": True, "to_deg": -21.0, "base": {"Cl_beta": {30.0: -0.70}}},
)
EXPLORED = {"t2_wingrock": SPEC_T2_WINGROCK}
# Fit 8 (reconstruction 2.0, docs/reconstruction.md "Reconstruction 2.0"): the trim line through the wing-rock
# region. With the cycle's alpha swinging about 2 deg either side of a mean below the trim, the paper's "alpha
# oscillations reach ca. 21-22 deg" at the torus point (-11.8 deg) put the trim there near 20.3-20.7 deg
# (fit 2 had aimed at 21.5 deg), while the Hopf point (-8.5 deg) and the trim at -8 deg (18.6 deg) stay:
# a stiffer nose-down break over 20-25 deg and a stabilator losing power in the wing wake from 20 deg. Run
# on top of the raised dihedral effect (Cl_beta 15/20 deg = -1.55, Hopf frequency) and Cm_0 30 deg = -0.24
# (by hand, so that Cm_0 keeps falling from 25 to 35 deg).
SPEC_T2_TRIM = FitSpec(
    knobs=[Knob("Cm_0", 15, -0.10, 0.0), Knob("Cm_0", 20, -0.16, -0.05), Knob("Cm_0", 25, -0.238, -0.12),
           Knob("Cm_de", 25, -0.62, -0.33), Knob("Cm_de", 20, -0.66, -0.42)],
    goals=[Goal("hopf_delta_stab", -8.5, 0.03), Goal("alpha_at_m8", 18.6, 0.05), Goal("alpha_at_m11.8", 20.3, 0.05)],
    extra={"base": {"Cl_beta": {15.0: -1.55, 20.0: -1.55}, "Cm_0": {30.0: -0.24}}},
)
SPECS = {"t1_t4": SPEC_T1_T4, "t5": SPEC_T5, "t1b_refit": SPEC_T1B_REFIT, "t4_ends": SPEC_T4_ENDS,
         "t2_trim": SPEC_T2_TRIM}


if __name__ == "__main__":
    raise SystemExit(main())
