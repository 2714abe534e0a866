"""Generate the 24 F-4J-class coefficient tables (CSV) from the knot curves, with the fitted knot values applied.

A coefficient with an entry in `knots.INCREMENTS_2D` becomes a table in alpha and that entry's variable:
X(alpha, s) = X0(alpha) + D(alpha) g(s)."""

from __future__ import annotations

import argparse
import copy
import io
import json
import pathlib

import numpy as np
from scipy.interpolate import PchipInterpolator

from f4bif.calibration import knots as K
from f4bif.model.tables import VARIABLES_2D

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


def increment_curves(increments: dict | None = None) -> dict[str, list[tuple[float, float]]]:
    """The knot curves of the increments: "<coefficient>.D" (in alpha) and "<coefficient>.g" (in s)."""
    incs = K.INCREMENTS_2D if increments is None else increments
    out = {}
    for name, inc in incs.items():
        out[f"{name}.D"] = [(float(a), float(v)) for a, v in inc["D"]]
        out[f"{name}.g"] = [(float(a), float(v)) for a, v in inc["g"]]
    return out


def check_increments(increments: dict | None = None) -> None:
    """Raise ValueError naming the entry and key when an increment is not usable (see knots.INCREMENTS_2D)."""
    incs = K.INCREMENTS_2D if increments is None else increments
    for name, inc in incs.items():
        where = f"INCREMENTS_2D[{name!r}]"
        if name not in K.NAMES:
            raise ValueError(f"{where}: not one of the 24 coefficients")
        missing = [k for k in ("variable", "grid", "D", "g") if k not in inc]
        if missing:
            raise ValueError(f"{where}: missing {', '.join(missing)}")
        var = inc["variable"]
        if var not in VARIABLES_2D or (name == "Cl_beta" and var != "beta"):
            raise ValueError(f"{where}['variable'] = {var!r}: use one of {', '.join(VARIABLES_2D)}"
                             + (" (Cl_beta: beta)" if name == "Cl_beta" else ""))
        grid = np.asarray(inc["grid"], dtype=float)
        lo, hi = VARIABLES_2D[var].cover
        if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0) or grid[0] > lo or grid[-1] < hi:
            raise ValueError(f"{where}['grid']: must increase strictly and cover {lo:g} ... {hi:g}")
        for key, (a0, a1) in (("D", (ALPHA_GRID_DEG[0], ALPHA_GRID_DEG[-1])), ("g", (grid[0], grid[-1]))):
            x = np.array([a for a, _ in inc[key]], dtype=float)
            if x.size < 2 or np.any(np.diff(x) <= 0) or x[0] > a0 or x[-1] < a1:
                raise ValueError(f"{where}[{key!r}]: knots must increase strictly and cover {a0:g} ... {a1:g}")


def knot_set(overrides: dict | None = None, use_fit: bool = True,
             increments: dict | None = None) -> dict[str, list[tuple[float, float]]]:
    """Draft knots with the stored fit applied, then `overrides` {curve: {alpha_deg: value}}; with the
    curves "<coefficient>.D" and "<coefficient>.g" of the increments (default knots.INCREMENTS_2D)."""
    ks = copy.deepcopy(K.KNOTS)
    ks["Cl_beta_growth"] = list(K.CL_BETA_GROWTH)
    ks.update(increment_curves(increments))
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


def grids(increments: dict | None = None) -> dict[str, tuple[str, np.ndarray]]:
    """coefficient -> (second variable, its grid in CSV units) of every 2-D table: Cl_beta on BETA_GRID_DEG
    and each coefficient of the increments on its grid."""
    incs = K.INCREMENTS_2D if increments is None else increments
    out = {"Cl_beta": ("beta", BETA_GRID_DEG)}
    for name, inc in incs.items():
        out[name] = (inc["variable"], np.asarray(inc["grid"], dtype=float))
    return out


def tables(ks: dict | None = None, increments: dict | None = None) -> dict[str, np.ndarray]:
    """Sampled tables: 1-D arrays on ALPHA_GRID_DEG; a 2-D table (n_alpha, n_s) on its grid (`grids`):
    Cl_beta on BETA_GRID_DEG, a coefficient with an increment X0(alpha) + D(alpha) g(s) on the grid of
    that increment (Cl_beta's X0 its beta-dependent form there)."""
    incs = K.INCREMENTS_2D if increments is None else increments
    check_increments(incs)
    ks = knot_set(increments=incs) if ks is None else ks
    out = {}
    for name in K.NAMES:
        out[name] = curve(ks[name])(ALPHA_GRID_DEG)
    growth = curve(ks["Cl_beta_growth"])(ALPHA_GRID_DEG)
    beta = grids(incs)["Cl_beta"][1]
    out["Cl_beta"] = out["Cl_beta"][:, None] * (1.0 + growth[:, None] * beta_shape(beta)[None, :])
    for name, inc in incs.items():
        for c in (f"{name}.D", f"{name}.g"):
            if c not in ks:
                raise KeyError(f"knot set has no curve {c!r} (knot_set(increments=...) adds it)")
        s = np.asarray(inc["grid"], dtype=float)
        d = curve(ks[f"{name}.D"])(ALPHA_GRID_DEG)
        g = curve(ks[f"{name}.g"])(s)
        base = out[name] if out[name].ndim == 2 else out[name][:, None]
        out[name] = base + d[:, None] * g[None, :]
    return out


def _fmt(v: float) -> str:
    return f"{v:.8g}"


def csv_text(name: str, values: np.ndarray, ks: dict, version: str, increments: dict | None = None) -> str:
    """One table in the pinned CSV format (comment header, header row, rows)."""
    incs = K.INCREMENTS_2D if increments is None else increments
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
    if name in incs:
        var = incs[name]["variable"]
        spec = VARIABLES_2D[var]
        unit = f" ({spec.unit})" if spec.unit else ""
        base = "the beta-dependent form above" if name == "Cl_beta" else "the knot curve above"
        d = " ".join(f"{a:g}:{v:.6g}" for a, v in ks[f"{name}.D"])
        g = " ".join(f"{a:g}:{v:.6g}" for a, v in ks[f"{name}.g"])
        buf.write(f"# {var} increment: {name}(alpha,s) = X0(alpha) + D(alpha) g(s), s = {var}{unit}, X0 {base}, "
                  f"D and g PCHIP through knots; D knots (alpha_deg:value): {d}; g knots ({spec.column}:value): "
                  f"{g}\n")
    if values.ndim == 2:
        var, grid = grids(incs)[name]
        col = VARIABLES_2D[var].column
        buf.write("alpha_deg," + ",".join(f"{col}={b:g}" for b in grid) + "\n")
        for a, row in zip(ALPHA_GRID_DEG, values):
            buf.write(f"{a:g}," + ",".join(_fmt(v) for v in row) + "\n")
    else:
        buf.write(f"alpha_deg,{name}\n")
        for a, v in zip(ALPHA_GRID_DEG, values):
            buf.write(f"{a:g},{_fmt(v)}\n")
    return buf.getvalue()


def render(ks: dict | None = None, version: str | None = None, increments: dict | None = None) -> dict[str, str]:
    """File name -> CSV text for all 24 tables."""
    incs = K.INCREMENTS_2D if increments is None else increments
    ks = knot_set(increments=incs) if ks is None else ks
    version = version or load_fit().get("version", K.VERSION)
    tab = tables(ks, incs)
    return {f"{name}.csv": csv_text(name, tab[name], ks, version, incs) for name in K.NAMES}


def write(out_dir: pathlib.Path = DATA_DIR, ks: dict | None = None,
          increments: dict | None = None) -> list[pathlib.Path]:
    """Write the 24 CSVs into out_dir; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for fname, text in render(ks, increments=increments).items():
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
