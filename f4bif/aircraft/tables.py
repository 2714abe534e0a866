"""Tables of one to three (or more) dimensions from long-format CSV, and their complex-step-safe
tensor-product piecewise-polynomial interpolants.

A CSV holds `#` comment lines, one header line, then one row per grid node: the breakpoint columns
(first column slowest) followed by one or more value columns. The interpolant is built once from the
real data: along each axis a piecewise polynomial of that axis' kind (linear, natural cubic spline,
PCHIP, Akima) of the previous axes' coefficients, so that a lookup is a polynomial in every argument and
complex arguments give exact complex-step derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from f4bif.errors import DataError, OutOfTableRange
from f4bif.model.interp import pp_coefficients

KINDS = ("linear", "cubic", "pchip", "akima")
EXTRAPOLATION = ("none", "linear", "above", "below")


@dataclass(frozen=True)
class CsvData:
    """A CSV file read: header names and the numeric rows."""

    path: str
    header: tuple[str, ...]
    rows: np.ndarray            # (nrows, ncols)


def read_csv(path: Path) -> CsvData:
    """Read a table CSV; `DataError` naming the file (and the line) when it is missing or unreadable."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataError("table file not found", file=str(path)) from None
    except (OSError, UnicodeDecodeError) as err:
        raise DataError(f"table file cannot be read ({err.__class__.__name__})", file=str(path)) from None
    header = None
    rows = []
    for lineno, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        cells = [c.strip() for c in s.split(",")]
        if header is None:
            header = tuple(cells)
            continue
        if len(cells) != len(header):
            raise DataError(f"{len(cells)} cells where the header has {len(header)}", file=str(path),
                            key=f"line {lineno}", value=s)
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            bad = next(c for c in cells if not _is_float(c))
            raise DataError("not a number", file=str(path), key=f"line {lineno}", value=bad) from None
        if not all(np.isfinite(vals)):
            raise DataError("values must be finite", file=str(path), key=f"line {lineno}", value=s)
        rows.append(vals)
    if header is None or not rows:
        raise DataError("no header line and data rows", file=str(path))
    return CsvData(str(path), header, np.asarray(rows, dtype=float))


def _is_float(c: str) -> bool:
    try:
        float(c)
        return True
    except ValueError:
        return False


def grid_from_rows(data: CsvData, naxes: int, column: str | None) -> tuple[list[np.ndarray], np.ndarray, str]:
    """Breakpoints of the first `naxes` columns and the value array (C order) of `column` (default: the
    last). Breakpoints must increase strictly in the order they appear, and the rows must form the full grid."""
    ncol = len(data.header)
    if naxes >= ncol:
        raise DataError(f"{ncol} columns cannot hold {naxes} breakpoint columns and a value column",
                        file=data.path, key="header", value=",".join(data.header))
    col = data.header[-1] if column is None else column
    if col not in data.header[naxes:]:
        raise DataError(f"no value column {col!r} (value columns: {', '.join(data.header[naxes:])})",
                        file=data.path, key="column", value=col)
    j = data.header.index(col)
    axes = []
    for k in range(naxes):
        seen = []
        for v in data.rows[:, k]:
            if v not in seen:
                seen.append(v)
        bp = np.asarray(seen)
        bad = np.nonzero(np.diff(bp) <= 0)[0]
        if bp.size < 2:
            raise DataError("a breakpoint column needs at least two values", file=data.path,
                            key=data.header[k], value=float(bp[0]))
        if bad.size:
            i = bad[0]
            raise DataError(f"breakpoints must increase ({bp[i]:g} is followed by {bp[i + 1]:g})",
                            file=data.path, key=data.header[k], value=float(bp[i + 1]))
        axes.append(bp)
    shape = tuple(a.size for a in axes)
    if data.rows.shape[0] != int(np.prod(shape)):
        raise DataError(f"{data.rows.shape[0]} rows do not fill the grid {shape}", file=data.path,
                        key=col, value=data.rows.shape[0])
    mesh = np.meshgrid(*axes, indexing="ij")
    for k in range(naxes):
        if not np.array_equal(mesh[k].ravel(), data.rows[:, k]):
            bad = int(np.nonzero(mesh[k].ravel() != data.rows[:, k])[0][0])
            raise DataError(f"rows are not in grid order (first column slowest) at data row {bad + 1}",
                            file=data.path, key=data.header[k], value=float(data.rows[bad, k]))
    return axes, data.rows[:, j].reshape(shape), col


def grid_from_wide(data: CsvData) -> tuple[list[np.ndarray], np.ndarray]:
    """A 2-D table in wide layout: the first column holds the first axis' breakpoints, every further column
    one breakpoint of the second axis, its header `NAME=VALUE` (e.g. `beta_deg=-5`)."""
    cols = data.header[1:]
    if len(cols) < 2:
        raise DataError("a wide table needs at least two columns after the first (NAME=VALUE headers)",
                        file=data.path, key="header", value=",".join(data.header))
    bp = []
    for c in cols:
        _, eq, val = c.partition("=")
        try:
            if not eq:
                raise ValueError
            bp.append(float(val))
        except ValueError:
            raise DataError("a wide table's column headers after the first are NAME=VALUE", file=data.path,
                            key="header", value=c) from None
    axes = [data.rows[:, 0].copy(), np.asarray(bp)]
    for k, a in enumerate(axes):
        if a.size < 2:
            raise DataError("an axis needs at least two breakpoints", file=data.path, key=data.header[0] if k == 0
                            else "header", value=float(a[0]))
        bad = np.nonzero(np.diff(a) <= 0)[0]
        if bad.size:
            i = bad[0]
            raise DataError(f"breakpoints must increase ({a[i]:g} is followed by {a[i + 1]:g})", file=data.path,
                            key=data.header[0] if k == 0 else "header", value=float(a[i + 1]))
    return axes, data.rows[:, 1:].copy()


class OutsideTable(DataError, OutOfTableRange):
    """A lookup left a table's breakpoints on an axis that does not extrapolate there.

    A `DataError` (file, key = "TABLE: variable", value in the axis' unit) and an `OutOfTableRange`
    (`variable`, `lo`, `hi` in SI; `value` stays the axis-unit value of the
    `DataError`, `si_value` is it in SI), so that a continuation ends a branch at the table edge and a
    simulation stops there as with the F-4's tables."""

    def __init__(self, message: str, *, file: str | None, key: str, value: float, variable: str,
                 si: tuple[float, float, float]):
        ValueError.__init__(self, self._locate(message, file, key, value, True))
        self.variable = variable
        self.si_value, self.lo, self.hi = (float(v) for v in si)


class Table:
    """y(t_0, ..., t_{d-1}) on a grid; `__call__` takes one point (real or complex scalars)."""

    def __init__(self, name: str, axes: list[np.ndarray], values: np.ndarray, kinds: list[str],
                 extrapolate: list[str], *, variables: list[str], file: str | None = None,
                 units: list[str] | None = None, to_display: list[float] | None = None):
        self.name = name
        self.axes = [np.asarray(a, dtype=float) for a in axes]
        self.values = np.asarray(values, dtype=float)
        self.kinds = list(kinds)
        self.extrapolate = list(extrapolate)
        self.variables = list(variables)
        self.file = file
        self.units = units or [""] * len(axes)
        self.to_display = to_display or [1.0] * len(axes)
        c = self.values
        # along axis 0, then 1, ...: the finished axes' (K, m) pairs move to the back
        for k, (x, kind) in enumerate(zip(self.axes, self.kinds)):
            cc = pp_coefficients(x, c, kind)               # (K, m, rest...) with rest = later axes + done
            c = np.moveaxis(np.moveaxis(cc, 0, -1), 0, -1)  # (rest..., K, m)
        # now (K0, m0, K1, m1, ...) in axis order
        self.c = c
        self.order = [c.shape[2 * k] for k in range(len(self.axes))]

    @property
    def ndim(self) -> int:
        return len(self.axes)

    def _locate(self, k: int, t):
        x = self.axes[k]
        tr = float(np.real(t))
        lo, hi = x[0], x[-1]
        ext = self.extrapolate[k]
        if (tr < lo and ext not in ("linear", "below")) or (tr > hi and ext not in ("linear", "above")):
            f = self.to_display[k]
            unit = f" {self.units[k]}" if self.units[k] else ""
            raise OutsideTable(f"{self.variables[k]} = {tr * f:.6g}{unit} is outside the table's breakpoints "
                               f"[{lo * f:.6g}, {hi * f:.6g}]{unit}", file=self.file,
                               key=f"{self.name}: {self.variables[k]}", value=round(tr * f, 6),
                               variable=self.variables[k], si=(tr, lo, hi))
        i = int(np.searchsorted(x, tr, side="right")) - 1
        i = min(max(i, 0), x.size - 2)
        return i, t - x[i]

    def __call__(self, *args):
        if len(args) != self.ndim:
            raise TypeError(f"table {self.name} takes {self.ndim} arguments")
        idx = []
        powers = []
        for k, t in enumerate(args):
            i, dt = self._locate(k, t)
            idx.append(i)
            K = self.order[k]
            powers.append([dt ** (K - 1 - j) for j in range(K)])
        sl = []
        for i in idx:
            sl.extend([slice(None), i])
        blk = self.c[tuple(sl)]                            # (K0, K1, ...)
        out = blk
        for pw in reversed(powers):
            out = np.tensordot(out, np.asarray(pw), axes=([out.ndim - 1], [0]))
        return out[()] if np.ndim(out) == 0 else out
