"""Load and validate a directory of aerodynamic coefficient tables (one CSV per coefficient), degrees to radians once."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from f4bif.errors import DataError
from f4bif.units import DEG

# The 24 coefficients of the build-up (docs/model.md §3); Cl_beta is the one 2-D table (alpha, beta).
COEFFICIENTS: tuple[str, ...] = (
    "CL_0", "CL_de", "CL_q",
    "CD_0", "CD_de",
    "CY_beta", "CY_da", "CY_dr", "CY_p", "CY_r",
    "Cl_beta", "Cl_da", "Cl_dr", "Cl_p", "Cl_r",
    "Cm_0", "Cm_de", "Cm_q", "Cm_adot",
    "Cn_beta", "Cn_da", "Cn_dr", "Cn_p", "Cn_r",
)
TABLE_2D = "Cl_beta"
STATIC = frozenset({"CL_0", "CD_0", "Cm_0"})
REQUIRED_KEYS = ("coefficient", "units", "provenance")
ALPHA_COVER_DEG = (-90.0, 110.0)
BETA_COVER_DEG = (-30.0, 30.0)

_DIMENSIONLESS = {"1", "-", "", "dimensionless", "none", "nd"}
_PER_RAD = {"1/rad", "/rad", "per rad", "rad^-1", "per radian", "1/radian"}
_PER_DEG = {"1/deg", "/deg", "per deg", "deg^-1", "per degree", "1/degree"}


@dataclass(frozen=True)
class Table1D:
    name: str
    alpha: np.ndarray          # rad
    values: np.ndarray         # per rad (angle terms), per rad of non-dimensional rate, or dimensionless
    meta: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Table2D:
    name: str
    alpha: np.ndarray          # rad
    beta: np.ndarray           # rad
    values: np.ndarray         # (n_alpha, n_beta)
    meta: dict = field(default_factory=dict)


@dataclass(frozen=True)
class AeroTables:
    """All 24 tables of one data set, in internal units (radians)."""

    source: str
    tables: dict
    files: dict = field(default_factory=dict)      # coefficient -> the CSV file it was read from
    fallbacks: tuple = ()                          # coefficients taken from the fallback directory
    scale: dict = field(default_factory=dict)      # coefficient -> factor its values were multiplied by

    def sha256(self) -> dict[str, str]:
        """coefficient -> SHA-256 (hex) of the table file used."""
        return {n: hashlib.sha256(Path(p).read_bytes()).hexdigest() for n, p in self.files.items()}

    def __getitem__(self, name: str):
        return self.tables[name]

    @property
    def alpha_range(self) -> tuple[float, float]:
        """The alpha interval (rad) every table covers."""
        lo = max(t.alpha[0] for t in self.tables.values())
        hi = min(t.alpha[-1] for t in self.tables.values())
        return float(lo), float(hi)

    @property
    def beta_range(self) -> tuple[float, float]:
        t = self.tables[TABLE_2D]
        return float(t.beta[0]), float(t.beta[-1])


def _float(text: str, path: Path, row: int, col: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise DataError(f"row {row}, column {col!r}: not a number", file=str(path), value=text) from None
    if not math.isfinite(v):
        raise DataError(f"row {row}, column {col!r}: value must be finite (no NaN or inf)",
                        file=str(path), value=text)
    return v


def _increasing(values: list[float], path: Path, what: str, where) -> None:
    for i in range(len(values) - 1):
        if not values[i + 1] > values[i]:
            raise DataError(f"the {what} grid must increase strictly ({values[i]!r} is followed by "
                            f"{values[i + 1]!r}, {where(i + 1)})", file=str(path))


def _covers(values: list[float], cover: tuple[float, float], path: Path, what: str) -> None:
    if values[0] > cover[0] or values[-1] < cover[1]:
        raise DataError(f"the {what} grid must cover {cover[0]:g} ... {cover[1]:g} deg "
                        f"(it runs {values[0]:g} ... {values[-1]:g})", file=str(path))


def _unit_factor(units: str, name: str, path: Path) -> float:
    u = units.split("(", 1)[0].strip().lower()   # a parenthesised note may follow the unit
    if u in _DIMENSIONLESS or u in _PER_RAD:
        return 1.0
    if u in _PER_DEG and name not in STATIC:
        return 1.0 / DEG
    raise DataError(f"header `units` not understood for {name} (use 1/rad, 1/deg or 1)",
                    file=str(path), key="units", value=units)


def read_csv(path: Path) -> tuple[dict, list[str], list[tuple[int, list[str]]]]:
    """Header `# key: value` lines, column names, and (line number, fields) rows of one table file."""
    meta: dict[str, str] = {}
    columns: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []
    with open(path, encoding="utf-8") as fh:
        for lineno, raw in enumerate(fh, start=1):
            line = raw.strip()
            if not line:
                continue
            if line.startswith("#"):
                body = line[1:].strip()
                if ":" in body and columns is None:
                    k, v = body.split(":", 1)
                    meta[k.strip()] = v.strip()
                continue
            fields = [s.strip() for s in line.split(",")]
            if columns is None:
                columns = fields
            else:
                rows.append((lineno, fields))
    if columns is None:
        raise DataError("no header row (expected e.g. `alpha_deg,CL_0`)", file=str(path))
    return meta, columns, rows


def _load_one(path: Path, name: str):
    meta, columns, rows = read_csv(path)
    for key in REQUIRED_KEYS:
        if key not in meta:
            raise DataError(f"missing header line `# {key}: ...`", file=str(path), key=key)
    if meta["coefficient"] != name:
        raise DataError(f"header `coefficient` must name the file's coefficient {name!r}",
                        file=str(path), key="coefficient", value=meta["coefficient"])
    factor = _unit_factor(meta["units"], name, path)
    if columns[0] != "alpha_deg":
        raise DataError("the first column must be `alpha_deg`", file=str(path), value=columns[0])
    if name == TABLE_2D:
        betas = []
        for col in columns[1:]:
            if not col.startswith("beta_deg="):
                raise DataError("2-D table columns after `alpha_deg` must be `beta_deg=<value>`",
                                file=str(path), value=col)
            betas.append(_float(col[len("beta_deg="):], path, 0, col))
        if len(betas) < 2:
            raise DataError("a 2-D table needs at least two `beta_deg=` columns", file=str(path))
        _increasing(betas, path, "beta", lambda i: f"column {i + 2}")
        _covers(betas, BETA_COVER_DEG, path, "beta")
    elif columns[1:] != [name]:
        raise DataError(f"columns must be `alpha_deg,{name}`", file=str(path), value=",".join(columns))
    if len(rows) < 2:
        raise DataError("a table needs at least two rows", file=str(path))
    alpha, vals = [], []
    for lineno, fields in rows:
        if len(fields) != len(columns):
            raise DataError(f"row at line {lineno} has {len(fields)} fields, the header has {len(columns)}",
                            file=str(path))
        alpha.append(_float(fields[0], path, lineno, "alpha_deg"))
        vals.append([_float(v, path, lineno, c) for v, c in zip(fields[1:], columns[1:])])
    _increasing(alpha, path, "alpha", lambda i: f"line {rows[i][0]}")
    _covers(alpha, ALPHA_COVER_DEG, path, "alpha")
    a = np.asarray(alpha) * DEG
    v = np.asarray(vals) * factor
    if name == TABLE_2D:
        return Table2D(name, a, np.asarray(betas) * DEG, v, meta)
    return Table1D(name, a, v[:, 0], meta)


def load_tables(path, fallback=None, scale: dict | None = None) -> AeroTables:
    """Read and check the 24 `<NAME>.csv` tables in directory `path`; raises `DataError` naming what is wrong.

    `fallback`: a directory the coefficients missing from `path` are read from (listed in `fallbacks`);
    without it every table must be present. `scale`: coefficient -> factor its table is multiplied by."""
    root = Path(path)
    if not root.is_dir():
        raise DataError("aerodynamic table directory not found", key="aero_tables", value=str(path))
    missing = [n for n in COEFFICIENTS if not (root / f"{n}.csv").is_file()]
    if missing and fallback is None:
        raise DataError(f"missing coefficient table(s): {', '.join(m + '.csv' for m in missing)}",
                        file=str(root), key="aero_tables")
    files = {n: (Path(fallback) if n in missing else root) / f"{n}.csv" for n in COEFFICIENTS}
    tables = {n: _load_one(files[n], n) for n in COEFFICIENTS}
    scale = dict(scale or {})
    for n, k in scale.items():
        if n not in tables:
            raise DataError(f"unknown coefficient (known: {', '.join(COEFFICIENTS)})", key=f"table_scale.{n}",
                            value=k)
        if not (isinstance(k, (int, float)) and math.isfinite(k)):
            raise DataError("must be a finite number", key=f"table_scale.{n}", value=k)
        tables[n] = replace(tables[n], values=tables[n].values * float(k))
    return AeroTables(str(root), tables, files={n: str(p) for n, p in files.items()}, fallbacks=tuple(missing),
                      scale=scale)


def write_table(path, name: str, alpha_deg, values, *, units: str = "1/rad", provenance: str = "",
                beta_deg=None, extra: dict | None = None) -> None:
    """Write one table in the documented format (for user tools, tests and the synthetic set)."""
    lines = [f"# coefficient: {name}", f"# units: {units}", f"# provenance: {provenance}"]
    for k, v in (extra or {}).items():
        lines.append(f"# {k}: {v}")
    values = np.asarray(values, dtype=float)
    if beta_deg is None:
        lines.append(f"alpha_deg,{name}")
        lines += [f"{a:.10g},{v:.17g}" for a, v in zip(alpha_deg, values)]
    else:
        lines.append("alpha_deg," + ",".join(f"beta_deg={b:g}" for b in beta_deg))
        lines += [f"{a:.10g}," + ",".join(f"{v:.17g}" for v in row) for a, row in zip(alpha_deg, values)]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
