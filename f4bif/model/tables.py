"""Load and validate a directory of aerodynamic coefficient tables (one CSV per coefficient, plus optional
increment tables `<coefficient>.<variable>.csv`), degrees to radians once."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from f4bif.errors import DataError
from f4bif.facts import CONTROL_TRAVEL
from f4bif.units import DEG

# The 24 coefficients of the build-up (docs/model.md §3). Each is a table in alpha, or in alpha and one second
# variable of VARIABLES_2D (Cl_beta always in alpha and beta).
COEFFICIENTS: tuple[str, ...] = (
    "CL_0", "CL_de", "CL_q",
    "CD_0", "CD_de",
    "CY_beta", "CY_da", "CY_dr", "CY_p", "CY_r",
    "Cl_beta", "Cl_da", "Cl_dr", "Cl_p", "Cl_r",
    "Cm_0", "Cm_de", "Cm_q", "Cm_adot",
    "Cn_beta", "Cn_da", "Cn_dr", "Cn_p", "Cn_r",
)
TABLE_2D = "Cl_beta"                       # the coefficient that is always a table in (alpha, beta)
STATIC = frozenset({"CL_0", "CD_0", "Cm_0"})
REQUIRED_KEYS = ("coefficient", "units", "provenance")
ALPHA_COVER_DEG = (-90.0, 110.0)
BETA_COVER_DEG = (-30.0, 30.0)


@dataclass(frozen=True)
class Variable2D:
    """A second variable of a 2-D table: its CSV column prefix, the factor to internal units, the interval
    its grid must cover (CSV units) and the unit that interval is written in."""

    column: str
    factor: float
    cover: tuple[float, float]
    unit: str


# The second variables a table may have (internal units: radians, non-dimensional rates p b/2V, r b/2V),
# in the order of their index in the compiled kernels (`VARIABLE_INDEX`).
VARIABLES_2D: dict[str, Variable2D] = {
    "beta": Variable2D("beta_deg", DEG, BETA_COVER_DEG, "deg"),
    "delta_stab": Variable2D("delta_stab_deg", DEG, CONTROL_TRAVEL["delta_stab"], "deg"),
    "phat": Variable2D("phat", 1.0, (-0.5, 0.5), ""),
    "rhat": Variable2D("rhat", 1.0, (-0.5, 0.5), ""),
}
VARIABLE_INDEX = {v: k for k, v in enumerate(VARIABLES_2D)}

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
    grid: np.ndarray           # the second variable's grid, internal units (rad, or the rate itself)
    values: np.ndarray         # (n_alpha, n_grid)
    meta: dict = field(default_factory=dict)
    var: str = "beta"          # the second variable (a key of VARIABLES_2D)

    @property
    def beta(self) -> np.ndarray:
        """The beta grid (rad) of a table in (alpha, beta)."""
        if self.var != "beta":
            raise AttributeError(f"{self.name} is a table in alpha and {self.var}, not beta")
        return self.grid


def increment_name(coefficient: str, var: str) -> str:
    """The name (and file stem) of the increment table of `coefficient` in second variable `var`."""
    return f"{coefficient}.{var}"


@dataclass(frozen=True)
class AeroTables:
    """All 24 tables of one data set, in internal units (radians), and its increment tables.

    An increment table (a `Table2D` named `<coefficient>.<variable>`, `increment_name`) is added to its
    coefficient: X(alpha, s1, s2) = base(alpha, s1) + inc(alpha, s2), s1 the base table's second variable
    (none for a 1-D base table), s2 the increment's, never the same."""

    source: str
    tables: dict
    files: dict = field(default_factory=dict)      # coefficient (or increment name) -> the CSV file read
    fallbacks: tuple = ()                          # coefficients taken from the fallback directory
    scale: dict = field(default_factory=dict)      # coefficient -> factor its values were multiplied by
    increments: dict = field(default_factory=dict)  # increment name -> Table2D, COEFFICIENTS then VARIABLES_2D order

    def sha256(self) -> dict[str, str]:
        """coefficient (or increment name) -> SHA-256 (hex) of the table file used."""
        return {n: hashlib.sha256(Path(p).read_bytes()).hexdigest() for n, p in self.files.items()}

    def __getitem__(self, name: str):
        return self.tables[name]

    def _all(self) -> list:
        return list(self.tables.values()) + list(self.increments.values())

    @property
    def alpha_range(self) -> tuple[float, float]:
        """The alpha interval (rad) every table (increments included) covers."""
        lo = max(t.alpha[0] for t in self._all())
        hi = min(t.alpha[-1] for t in self._all())
        return float(lo), float(hi)

    @property
    def beta_range(self) -> tuple[float, float]:
        """The beta interval (rad) every table in beta covers."""
        return self.variable_range("beta")

    @property
    def tables_2d(self) -> tuple[str, ...]:
        """The coefficients given as 2-D tables, in COEFFICIENTS order."""
        return tuple(n for n in COEFFICIENTS if isinstance(self.tables[n], Table2D))

    def increments_of(self, name: str) -> tuple:
        """The increment tables (Table2D) added to coefficient `name`, in VARIABLES_2D order."""
        return tuple(self.increments[k] for v in VARIABLES_2D if (k := increment_name(name, v)) in self.increments)

    def variable_range(self, var: str) -> tuple[float, float]:
        """The interval (internal units) of second variable `var` every 2-D table (increments included) in it
        covers; (-inf, inf) when no table depends on it."""
        grids = [t.grid for t in self._all() if isinstance(t, Table2D) and t.var == var]
        if not grids:
            return -math.inf, math.inf
        return float(max(g[0] for g in grids)), float(min(g[-1] for g in grids))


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


def _covers(values: list[float], cover: tuple[float, float], path: Path, what: str, unit: str = "deg") -> None:
    if values[0] > cover[0] or values[-1] < cover[1]:
        u = f" {unit}" if unit else ""
        raise DataError(f"the {what} grid must cover {cover[0]:g} ... {cover[1]:g}{u} "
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


_COLUMN_LIST = ", ".join(f"`{v.column}`" for v in VARIABLES_2D.values())


def _second_variable(columns: list[str], name: str, path: Path) -> tuple[str | None, list[float] | None]:
    """(variable, grid in CSV units) from the `<var>=<value>` columns after alpha_deg; (None, None) for a
    1-D table. Checks one variable per table, at least two columns, a strictly increasing grid that covers
    the variable's interval, and that Cl_beta is a table in beta."""
    rest = columns[1:]
    if not any("=" in c for c in rest):
        if name == TABLE_2D:
            raise DataError(f"{name} is a table in alpha and beta: the columns after `alpha_deg` must be "
                            f"`beta_deg=<value>`", file=str(path), value=",".join(columns))
        return None, None
    by_column = {v.column: k for k, v in VARIABLES_2D.items()}
    var = None
    grid: list[float] = []
    for col in rest:
        head, sep, val = col.partition("=")
        head = head.strip()
        if name == TABLE_2D and (not sep or head != VARIABLES_2D["beta"].column):
            raise DataError(f"{name} is a table in alpha and beta: the columns after `alpha_deg` must be "
                            f"`beta_deg=<value>`", file=str(path), value=col)
        if not sep or head not in by_column:
            raise DataError(f"2-D table columns after `alpha_deg` must be `<var>=<value>` with <var> one of "
                            f"{_COLUMN_LIST}", file=str(path), value=col)
        if var is None:
            var = by_column[head]
        elif by_column[head] != var:
            raise DataError(f"a 2-D table has one second variable: column {col!r} is not a "
                            f"`{VARIABLES_2D[var].column}=` column", file=str(path), value=col)
        grid.append(_float(val, path, 0, col))
    spec = VARIABLES_2D[var]
    if len(grid) < 2:
        raise DataError(f"a 2-D table needs at least two `{spec.column}=` columns", file=str(path))
    _increasing(grid, path, var, lambda i: f"column {i + 2}")
    _covers(grid, spec.cover, path, var, spec.unit)
    return var, grid


def _load_one(path: Path, name: str, increment_var: str | None = None):
    """One table; `increment_var` set: the increment table `<name>.<increment_var>` of coefficient `name`,
    a 2-D table in alpha and that variable."""
    meta, columns, rows = read_csv(path)
    for key in REQUIRED_KEYS:
        if key not in meta:
            raise DataError(f"missing header line `# {key}: ...`", file=str(path), key=key)
    title = name if increment_var is None else increment_name(name, increment_var)
    if meta["coefficient"] != title:
        what = "coefficient" if increment_var is None else "increment table"
        raise DataError(f"header `coefficient` must name the file's {what} {title!r}",
                        file=str(path), key="coefficient", value=meta["coefficient"])
    factor = _unit_factor(meta["units"], name, path)
    if columns[0] != "alpha_deg":
        raise DataError("the first column must be `alpha_deg`", file=str(path), value=columns[0])
    var, grid = _second_variable(columns, name if increment_var is None else title, path)
    if increment_var is not None and var != increment_var:
        col = VARIABLES_2D[increment_var].column
        raise DataError(f"an increment table in {increment_var} is a 2-D table in alpha and {increment_var}: "
                        f"the columns after `alpha_deg` must be `{col}=<value>`", file=str(path),
                        value=",".join(columns))
    if var is None and columns[1:] != [name]:
        raise DataError(f"columns must be `alpha_deg,{name}` (a 1-D table) or `alpha_deg` followed by "
                        f"`<var>=<value>` columns (a 2-D table, <var> one of {_COLUMN_LIST})",
                        file=str(path), value=",".join(columns))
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
    if var is not None:
        return Table2D(title, a, np.asarray(grid) * VARIABLES_2D[var].factor, v, meta, var)
    return Table1D(name, a, v[:, 0], meta)


def _load_increments(root: Path, tables: dict, from_root: set, strict: bool) -> tuple[dict, dict]:
    """(increment name -> Table2D, increment name -> file) of the files `<coefficient>.<variable>.csv` in
    root, for the coefficients read from root (`from_root`); every other file is ignored. `strict`: an
    increment of a coefficient not read from root is an error (else ignored: the fallback directory)."""
    incs, files = {}, {}
    for name in COEFFICIENTS:
        for var in VARIABLES_2D:
            p = root / f"{increment_name(name, var)}.csv"
            if not p.is_file() or (name not in from_root and not strict):
                continue
            if name not in from_root:
                raise DataError(f"increment table {p.name} without its base table {name}.csv in the same "
                                f"directory (an increment is added to the base table it is shipped with)",
                                file=str(p))
            base = tables[name]
            if isinstance(base, Table2D) and base.var == var:
                raise DataError(f"{name}.csv is already a table in alpha and {var}: an increment must be in "
                                f"another variable (merge it into {name}.csv)", file=str(p))
            k = increment_name(name, var)
            incs[k] = _load_one(p, name, var)
            files[k] = p
    return incs, files


def load_tables(path, fallback=None, scale: dict | None = None) -> AeroTables:
    """Read and check the 24 `<NAME>.csv` tables in directory `path` and the increment tables
    `<NAME>.<variable>.csv` there; raises `DataError` naming what is wrong. Other files are ignored.

    `fallback`: a directory the coefficients missing from `path` are read from (listed in `fallbacks`), each
    with its increment tables there; without it every table must be present. `scale`: coefficient -> factor
    its table (base and increments) is multiplied by."""
    root = Path(path)
    if not root.is_dir():
        raise DataError("aerodynamic table directory not found", key="aero_tables", value=str(path))
    missing = [n for n in COEFFICIENTS if not (root / f"{n}.csv").is_file()]
    if missing and fallback is None:
        raise DataError(f"missing coefficient table(s): {', '.join(m + '.csv' for m in missing)}",
                        file=str(root), key="aero_tables")
    files = {n: (Path(fallback) if n in missing else root) / f"{n}.csv" for n in COEFFICIENTS}
    tables = {n: _load_one(files[n], n) for n in COEFFICIENTS}
    increments, inc_files = _load_increments(root, tables, set(COEFFICIENTS) - set(missing), True)
    if missing:
        inc_fb, files_fb = _load_increments(Path(fallback), tables, set(missing), False)
        increments.update(inc_fb)
        inc_files.update(files_fb)
    # COEFFICIENTS then VARIABLES_2D order, wherever each was read from
    order = [increment_name(n, v) for n in COEFFICIENTS for v in VARIABLES_2D]
    increments = {k: increments[k] for k in order if k in increments}
    scale = dict(scale or {})
    for n, k in scale.items():
        if n not in tables:
            raise DataError(f"unknown coefficient (known: {', '.join(COEFFICIENTS)})", key=f"table_scale.{n}",
                            value=k)
        if not (isinstance(k, (int, float)) and math.isfinite(k)):
            raise DataError("must be a finite number", key=f"table_scale.{n}", value=k)
        tables[n] = replace(tables[n], values=tables[n].values * float(k))
        for t in AeroTables("", {}, increments=increments).increments_of(n):
            increments[t.name] = replace(t, values=t.values * float(k))
    files = {n: str(p) for n, p in files.items()} | {k: str(inc_files[k]) for k in increments}
    return AeroTables(str(root), tables, files=files, fallbacks=tuple(missing), scale=scale,
                      increments=increments)


def write_table(path, name: str, alpha_deg, values, *, units: str = "1/rad", provenance: str = "",
                beta_deg=None, extra: dict | None = None, var: str = "beta", grid=None) -> None:
    """Write one table in the documented format (for user tools, tests and the synthetic set).

    A 2-D table: `grid` (CSV units: deg for beta and delta_stab) of second variable `var`, or `beta_deg`
    (the same as grid with var "beta"); `values` (n_alpha, n_grid)."""
    if beta_deg is not None:
        grid, var = beta_deg, "beta"
    lines = [f"# coefficient: {name}", f"# units: {units}", f"# provenance: {provenance}"]
    for k, v in (extra or {}).items():
        lines.append(f"# {k}: {v}")
    values = np.asarray(values, dtype=float)
    if grid is None:
        lines.append(f"alpha_deg,{name}")
        lines += [f"{a:.10g},{v:.17g}" for a, v in zip(alpha_deg, values)]
    else:
        col = VARIABLES_2D[var].column
        lines.append("alpha_deg," + ",".join(f"{col}={b:g}" for b in grid))
        lines += [f"{a:.10g}," + ",".join(f"{v:.17g}" for v in row) for a, row in zip(alpha_deg, values)]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")
