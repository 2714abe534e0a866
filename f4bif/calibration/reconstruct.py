"""Generate the 24 F-4J-class coefficient tables (CSV) from the knot curves, with the fitted knot values applied.

A coefficient with an entry in `knots.INCREMENTS_2D` becomes a table in alpha and that entry's variable:
X(alpha, s) = X0(alpha) + D(alpha) g(s). An entry keyed "<coefficient>.<variable>" is written as the
increment table `<coefficient>.<variable>.csv` instead, D(alpha) g(s), which the model adds to the
coefficient's table (f4bif.model.tables)."""

from __future__ import annotations

import argparse
import copy
import io
import json
import pathlib

import numpy as np
from scipy.interpolate import PchipInterpolator

from f4bif.calibration import knots as K
from f4bif.model.tables import COEFFICIENTS, VARIABLES_2D, increment_name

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


def split_key(key: str) -> tuple[str, str | None]:
    """(coefficient, variable) of an INCREMENTS_2D key "<coefficient>.<variable>" (an increment table);
    (coefficient, None) of a key "<coefficient>" (merged into the coefficient's table)."""
    coef, _, var = key.partition(".")
    return coef, (var if var else None)


def variable_of(key: str, inc: dict) -> str:
    """The second variable of INCREMENTS_2D entry `key`: its "variable", or the one its key names."""
    return inc.get("variable", split_key(key)[1])


def increment_tables(increments: dict | None = None) -> tuple[str, ...]:
    """The increment-table names ("<coefficient>.<variable>") of `increments`, in the loader's order
    (COEFFICIENTS, then VARIABLES_2D)."""
    incs = K.INCREMENTS_2D if increments is None else increments
    order = [increment_name(c, v) for c in COEFFICIENTS for v in VARIABLES_2D]
    return tuple(k for k in order if k in incs)


def increment_curves(increments: dict | None = None) -> dict[str, list[tuple[float, float]]]:
    """The knot curves of the increments: "<key>.D" (in alpha) and "<key>.g" (in s), key the entry's
    ("<coefficient>" or "<coefficient>.<variable>")."""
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
        coef, key_var = split_key(name)
        if coef not in K.NAMES:
            raise ValueError(f"{where}: not one of the 24 coefficients"
                             + (" (an increment table is keyed '<coefficient>.<variable>')" if key_var else ""))
        if key_var is not None and key_var not in VARIABLES_2D:
            raise ValueError(f"{where}: an increment table's key is '<coefficient>.<variable>' with <variable> "
                             f"one of {', '.join(VARIABLES_2D)}")
        missing = [k for k in ("variable", "grid", "D", "g") if k not in inc and not (k == "variable" and key_var)]
        if missing:
            raise ValueError(f"{where}: missing {', '.join(missing)}")
        var = variable_of(name, inc)
        if key_var is None and (var not in VARIABLES_2D or (name == "Cl_beta" and var != "beta")):
            raise ValueError(f"{where}['variable'] = {var!r}: use one of {', '.join(VARIABLES_2D)}"
                             + (" (Cl_beta: beta)" if name == "Cl_beta" else ""))
        if key_var is not None:
            if var != key_var:
                raise ValueError(f"{where}['variable'] = {var!r}: the key names {key_var!r}")
            base = "beta" if coef == "Cl_beta" else (variable_of(coef, incs[coef]) if coef in incs else None)
            if base == var:
                raise ValueError(f"{where}: {coef}'s table is already in alpha and {var} "
                                 f"(an increment table must be in another variable)")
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
    curves "<key>.D" and "<key>.g" of the increments (default knots.INCREMENTS_2D; key "<coefficient>" or
    "<coefficient>.<variable>")."""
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
    """coefficient (or increment-table name) -> (second variable, its grid in CSV units) of every 2-D table:
    Cl_beta on BETA_GRID_DEG and each entry of the increments on its grid."""
    incs = K.INCREMENTS_2D if increments is None else increments
    out = {"Cl_beta": ("beta", BETA_GRID_DEG)}
    for name, inc in incs.items():
        out[name] = (variable_of(name, inc), np.asarray(inc["grid"], dtype=float))
    return out


def tables(ks: dict | None = None, increments: dict | None = None) -> dict[str, np.ndarray]:
    """Sampled tables: 1-D arrays on ALPHA_GRID_DEG; a 2-D table (n_alpha, n_s) on its grid (`grids`):
    Cl_beta on BETA_GRID_DEG, a coefficient with an increment X0(alpha) + D(alpha) g(s) on the grid of
    that increment (Cl_beta's X0 its beta-dependent form there), an increment table "<coefficient>.<variable>"
    D(alpha) g(s) on its grid."""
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
        if split_key(name)[1] is not None:
            out[name] = d[:, None] * g[None, :]
            continue
        base = out[name] if out[name].ndim == 2 else out[name][:, None]
        out[name] = base + d[:, None] * g[None, :]
    return out


def _fmt(v: float) -> str:
    return f"{v:.8g}"


def csv_text(name: str, values: np.ndarray, ks: dict, version: str, increments: dict | None = None) -> str:
    """One table (a coefficient's or an increment table "<coefficient>.<variable>") in the pinned CSV format
    (comment header, header row, rows)."""
    incs = K.INCREMENTS_2D if increments is None else increments
    coef, inc_var = split_key(name)
    buf = io.StringIO()
    buf.write(f"# coefficient: {name}\n# units: {K.UNITS[coef]}\n# multiplies: {K.MULTIPLIES[coef]}\n"
              f"# provenance: {PROVENANCE}\n")
    buf.write(f"# version: {version}\n# generator: f4bif/calibration/reconstruct.py (PCHIP through knots, "
              f"sampled every 2 deg)\n")
    if inc_var is None:
        knots_txt = " ".join(f"{a:g}:{v:.6g}" for a, v in ks[name])
        buf.write(f"# knots (alpha_deg:value): {knots_txt}\n")
    if name == "Cl_beta":
        g = " ".join(f"{a:g}:{v:.6g}" for a, v in ks["Cl_beta_growth"])
        buf.write(f"# beta dependence: Cl_beta(alpha,0) * (1 + K(alpha) s(beta)), "
                  f"s = b^2/(1+b^2), b = beta/{K.BETA_REF_DEG:g} deg; K knots: {g}\n")
    if name in incs:
        var = variable_of(name, incs[name])
        spec = VARIABLES_2D[var]
        unit = f" ({spec.unit})" if spec.unit else ""
        d = " ".join(f"{a:g}:{v:.6g}" for a, v in ks[f"{name}.D"])
        g = " ".join(f"{a:g}:{v:.6g}" for a, v in ks[f"{name}.g"])
        if inc_var is None:
            base = "the beta-dependent form above" if name == "Cl_beta" else "the knot curve above"
            form = f"{name}(alpha,s) = X0(alpha) + D(alpha) g(s), s = {var}{unit}, X0 {base}"
        else:
            form = f"{name}(alpha,s) = D(alpha) g(s), added to {coef}, s = {var}{unit}"
        buf.write(f"# {var} increment: {form}, D and g PCHIP through knots; D knots (alpha_deg:value): {d}; "
                  f"g knots ({spec.column}:value): {g}\n")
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
    """File name -> CSV text for all 24 tables and the increment tables."""
    incs = K.INCREMENTS_2D if increments is None else increments
    ks = knot_set(increments=incs) if ks is None else ks
    version = version or load_fit().get("version", K.VERSION)
    tab = tables(ks, incs)
    names = K.NAMES + increment_tables(incs)
    return {f"{name}.csv": csv_text(name, tab[name], ks, version, incs) for name in names}


def stale_increment_files(out_dir: pathlib.Path, increments: dict | None = None) -> list[pathlib.Path]:
    """Increment-table files `<coefficient>.<variable>.csv` in out_dir that `increments` does not make
    (the model would add them to their coefficients)."""
    made = set(increment_tables(increments))
    return [out_dir / f"{k}.csv" for k in (increment_name(c, v) for c in COEFFICIENTS for v in VARIABLES_2D)
            if k not in made and (out_dir / f"{k}.csv").is_file()]


def write(out_dir: pathlib.Path = DATA_DIR, ks: dict | None = None,
          increments: dict | None = None) -> list[pathlib.Path]:
    """Write the 24 CSVs and the increment tables into out_dir and remove its stale increment-table files
    (`stale_increment_files`); returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for p in stale_increment_files(out_dir, increments):
        p.unlink()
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
        files = render()
        bad = [f for f, t in files.items() if not (args.out / f).exists() or (args.out / f).read_text() != t]
        stale = [p.name for p in stale_increment_files(args.out)]
        if bad:
            print("differ from the generator:", ", ".join(bad))
        if stale:
            print("increment tables the generator no longer makes (remove them or write again):", ", ".join(stale))
        if bad or stale:
            return 1
        n = len(files) - len(K.NAMES)
        print(f"all 24 tables and {n} increment table{'s' if n != 1 else ''} match the generator")
        return 0
    for p in write(args.out):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
