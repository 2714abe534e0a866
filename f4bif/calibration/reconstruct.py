"""Generate the 24 F-4J-class coefficient tables (CSV) from the knot curves, with the fitted knot values applied."""

from __future__ import annotations

import argparse
import copy
import io
import json
import pathlib

import numpy as np
from scipy.interpolate import PchipInterpolator

from f4bif.calibration import knots as K

DATA_DIR = pathlib.Path(__file__).resolve().parents[1] / "data" / "f4j"
FIT_FILE = pathlib.Path(__file__).with_name("fitted_knots.json")
ALPHA_GRID_DEG = np.arange(-90.0, 110.0 + 1e-9, 2.0)
BETA_GRID_DEG = np.arange(-30.0, 30.0 + 1e-9, 5.0)
PROVENANCE = "f4bif reconstruction, not the Mitchell et al. 1980 data"


def load_fit(path: pathlib.Path = FIT_FILE) -> dict:
    """Fitted knot values: {"knots": {curve: {alpha_deg: value}}, ...}; empty when no fit was stored."""
    if not path.exists():
        return {"knots": {}}
    with open(path) as fh:
        return json.load(fh)


def knot_set(overrides: dict | None = None, use_fit: bool = True) -> dict[str, list[tuple[float, float]]]:
    """Draft knots with the stored fit applied, then `overrides` {curve: {alpha_deg: value}}."""
    ks = copy.deepcopy(K.KNOTS)
    ks["Cl_beta_growth"] = list(K.CL_BETA_GROWTH)
    layers = ([load_fit()["knots"]] if use_fit else []) + ([overrides] if overrides else [])
    for layer in layers:
        for name, moved in layer.items():
            if name not in ks:
                raise KeyError(f"fitted knot curve {name!r} is not one of the reconstruction's curves")
            pts = dict(ks[name])
            for a, v in moved.items():
                a = float(a)
                if a not in pts:
                    raise KeyError(f"{name}: no knot at alpha = {a} deg (knots: {sorted(pts)})")
                pts[a] = float(v)
            ks[name] = sorted(pts.items())
    return ks


def curve(points: list[tuple[float, float]]) -> PchipInterpolator:
    """Shape-preserving C1 curve through the knots (no overshoot between knots)."""
    a, v = np.array(points, dtype=float).T
    return PchipInterpolator(a, v, extrapolate=False)


def beta_shape(beta_deg: np.ndarray) -> np.ndarray:
    """Even, saturating sideslip shape s(beta) in [0, 1) of the dihedral growth."""
    z = (np.asarray(beta_deg, dtype=float) / K.BETA_REF_DEG) ** 2
    return z / (1.0 + z)


def tables(ks: dict | None = None) -> dict[str, np.ndarray]:
    """Sampled tables: 1-D arrays on ALPHA_GRID_DEG; 'Cl_beta' is (n_alpha, n_beta) on BETA_GRID_DEG."""
    ks = knot_set() if ks is None else ks
    out = {}
    for name in K.NAMES:
        out[name] = curve(ks[name])(ALPHA_GRID_DEG)
    growth = curve(ks["Cl_beta_growth"])(ALPHA_GRID_DEG)
    out["Cl_beta"] = out["Cl_beta"][:, None] * (1.0 + growth[:, None] * beta_shape(BETA_GRID_DEG)[None, :])
    return out


def _fmt(v: float) -> str:
    return f"{v:.8g}"


def csv_text(name: str, values: np.ndarray, ks: dict, version: str) -> str:
    """One table in the pinned CSV format (comment header, header row, rows)."""
    buf = io.StringIO()
    knots_txt = " ".join(f"{a:g}:{v:.6g}" for a, v in ks[name])
    buf.write(f"# coefficient: {name}\n# units: {K.UNITS[name]}\n# multiplies: {K.MULTIPLIES[name]}\n"
              f"# provenance: {PROVENANCE}\n")
    buf.write(f"# version: {version}\n# generator: f4bif/calibration/reconstruct.py (PCHIP through knots, "
              f"sampled every 2 deg)\n# knots (alpha_deg:value): {knots_txt}\n")
    if name == "Cl_beta":
        g = " ".join(f"{a:g}:{v:.6g}" for a, v in ks["Cl_beta_growth"])
        buf.write(f"# beta dependence: Cl_beta(alpha,0) * (1 + K(alpha) s(beta)), "
                  f"s = b^2/(1+b^2), b = beta/{K.BETA_REF_DEG:g} deg; K knots: {g}\n")
        buf.write("alpha_deg," + ",".join(f"beta_deg={b:g}" for b in BETA_GRID_DEG) + "\n")
        for a, row in zip(ALPHA_GRID_DEG, values):
            buf.write(f"{a:g}," + ",".join(_fmt(v) for v in row) + "\n")
    else:
        buf.write(f"alpha_deg,{name}\n")
        for a, v in zip(ALPHA_GRID_DEG, values):
            buf.write(f"{a:g},{_fmt(v)}\n")
    return buf.getvalue()


def render(ks: dict | None = None, version: str | None = None) -> dict[str, str]:
    """File name -> CSV text for all 24 tables."""
    ks = knot_set() if ks is None else ks
    version = version or load_fit().get("version", K.VERSION)
    tab = tables(ks)
    return {f"{name}.csv": csv_text(name, tab[name], ks, version) for name in K.NAMES}


def write(out_dir: pathlib.Path = DATA_DIR, ks: dict | None = None) -> list[pathlib.Path]:
    """Write the 24 CSVs into out_dir; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for fname, text in render(ks).items():
        p = out_dir / fname
        p.write_text(text)
        paths.append(p)
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=pathlib.Path, default=DATA_DIR)
    ap.add_argument("--check", action="store_true", help="compare with the files in --out, write nothing")
    args = ap.parse_args(argv)
    if args.check:
        bad = [f for f, t in render().items() if not (args.out / f).exists() or (args.out / f).read_text() != t]
        if bad:
            print("differ from the generator:", ", ".join(bad))
            return 1
        print("all 24 tables match the generator")
        return 0
    for p in write(args.out):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
