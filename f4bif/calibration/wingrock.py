"""Wing-rock measures of a knot set (T2): the cycle family continued from the located Hopf point of the
symmetric trim line, its torus (NS) point and the cycle's excursions there and at given delta_stab.

    python -m f4bif.calibration.wingrock [--to -14] [--ntst 30] [--at -11.8]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from f4bif.calibration import trimline as TL
from f4bif.calibration.model import aircraft
from f4bif.results import PointType
from f4bif.periodic import HopfStart, PeriodicOptions, continue_periodic
from f4bif.units import DEG

THRUST = 60000.0


def _excursions(names, smin, smax) -> dict[str, float]:
    i = {k: names.index(k) for k in ("alpha", "beta", "phi")}
    return {"alpha_max": smax[i["alpha"]] / DEG, "alpha_min": smin[i["alpha"]] / DEG,
            "phi_amp": 0.5 * (smax[i["phi"]] - smin[i["phi"]]) / DEG,
            "beta_amp": 0.5 * (smax[i["beta"]] - smin[i["beta"]]) / DEG}


def measure(ks: dict | None = None, to_deg: float = -14.0, ntst: int = 30, at_deg=(-11.8,),
            max_steps: int = 200, ac=None) -> dict:
    """Hopf point, torus point (first NS) and the cycle's alpha range, phi and beta half-amplitudes
    at the torus and at the delta_stab values `at_deg` (display units)."""
    ac = aircraft(ks) if ac is None else ac
    u0 = np.array([0.0, 0.0, 0.0, THRUST, 0.0])
    h = TL.hopf_on_line(ac, 10 * DEG, 28 * DEG, u0)
    sysm = ac.as_system(free="delta_stab", controls={"delta_stab": h.control, "thrust": THRUST})
    par = np.array(sysm.meta["par0"], float)
    par[sysm.par_index("delta_stab")] = h.control
    out: dict = {"hopf_delta_stab": h.control / DEG, "hopf_alpha": h.alpha / DEG, "hopf_frequency": h.frequency}
    opts = PeriodicOptions(ntst=ntst, ncol=4, ds=0.01, ds_max=0.2, max_steps=max_steps, p_min=to_deg * DEG,
                           p_max=0.0, stop_on={"NS"}, detect={"LPC", "PD", "NS"},
                           user_points=tuple(a * DEG for a in at_deg))
    t0 = time.perf_counter()
    fam = continue_periodic(sysm, HopfStart(h.x, par, h.frequency), "delta_stab", opts)
    out["seconds"] = time.perf_counter() - t0
    names = list(fam.state_names)
    out["stop_reason"] = str(fam.stop_reason)
    out["last_delta_stab"] = fam.parameter[-1] / DEG
    out["last"] = _excursions(names, fam.state_min[-1], fam.state_max[-1])
    out["special"] = [(s.type.value, fam.parameter[s.index] / DEG) for s in fam.special_points]
    ns = [s for s in fam.special_points if s.type == PointType.NS]
    if ns:
        k = ns[0].index
        out["torus_delta_stab"] = fam.parameter[k] / DEG
        out["torus"] = _excursions(names, fam.state_min[k], fam.state_max[k])
        out["torus_period"] = float(fam.period[k])
    for a in at_deg:
        k = int(np.argmin(np.abs(fam.parameter - a * DEG)))
        if abs(fam.parameter[k] - a * DEG) < 0.05 * DEG:
            out[f"at_{a:g}"] = _excursions(names, fam.state_min[k], fam.state_max[k])
            out[f"at_{a:g}"]["stable"] = bool(fam.stable[k])
    out["stable_fraction"] = float(np.mean(fam.stable[1:])) if fam.n_points > 1 else 0.0
    return out


def flat(m: dict, at: float = -11.8) -> dict[str, float]:
    """The measures of `measure` as flat keys for the fit: wr_phi_amp, wr_beta_amp, wr_alpha_max (at `at`),
    wr_torus (torus delta_stab, nan when none), wr_n_lpc (folds of the family)."""
    a = m.get(f"at_{at:g}", {})
    return {"wr_phi_amp": a.get("phi_amp", np.nan), "wr_beta_amp": a.get("beta_amp", np.nan),
            "wr_alpha_max": a.get("alpha_max", np.nan), "wr_torus": m.get("torus_delta_stab", np.nan),
            "wr_n_lpc": float(sum(1 for t, _ in m["special"] if t == "LPC"))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--to", type=float, default=-14.0)
    ap.add_argument("--ntst", type=int, default=30)
    ap.add_argument("--at", type=float, nargs="*", default=[-11.8])
    args = ap.parse_args(argv)
    print(json.dumps(measure(to_deg=args.to, ntst=args.ntst, at_deg=tuple(args.at)), indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
