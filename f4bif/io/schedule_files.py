"""Schedule files: CSV (`alpha,delta_tv` in display units, `# key: value` header) and a group of an HDF5 file.

`read_schedule` returns a `f4bif.tailoring.Schedule`; `write_schedule` writes one atomically
(`f4bif.files.atomic_path`). Bad file content raises `DataError` naming the file.
"""

from __future__ import annotations

import io
import os
import shutil
from pathlib import Path

import numpy as np

from f4bif import units
from f4bif.errors import DataError
from f4bif.files import atomic_path, read_text, write_text
from f4bif.tailoring.schedule import Schedule

DEFAULT_GROUP = "schedule"
_META_KEYS = ("kind", "start", "beyond", "blend")
_HDF5_SUFFIXES = (".h5", ".hdf5")


def read_schedule(path: str | os.PathLike, kind: str | None = None, group: str | None = None,
                  columns: tuple[str, str] | None = None,
                  layout: tuple[tuple[str, ...], tuple[str, ...]] | None = None) -> Schedule:
    """The schedule of a file written by `write_schedule`, or of any CSV with two columns
    `<state>,<control>` in display units (`alpha_deg`-style names are read as `alpha`).

    `kind` overrides the interpolation the file names; `group` is the HDF5 group (default `schedule`).
    `columns=(state, control)` picks those two columns of a CSV with any number of columns (rows in
    either monotonic order) and checks that an HDF5 schedule is of that pair. `layout=(state_names,
    control_names)` addresses the schedule to another model's names (default the F-4's).
    A missing file raises FileNotFoundError, bad content DataError (naming the file) and values that
    make no schedule the ValueError of `Schedule`.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"schedule file {str(path)!r} does not exist")
    if path.suffix.lower() == ".csv":
        fields = _read_csv(path) if columns is None else _read_csv_columns(path, *columns)
    else:
        fields = _read_hdf5(path, group or DEFAULT_GROUP)
        if columns is not None and (fields["state"], fields["control"]) != tuple(columns):
            raise DataError(f"schedules {fields['control']}({fields['state']}), not {columns[1]}({columns[0]})",
                            file=str(path))
    if kind is not None:
        fields["kind"] = kind
    if layout is not None:
        fields["state_names"], fields["control_names"] = (tuple(n) for n in layout)
    return Schedule(**fields)


def write_schedule(schedule: Schedule, path: str | os.PathLike, group: str | None = None) -> Path:
    """Write `schedule` atomically as CSV (`.csv`, display units) or into `group` (default `schedule`)
    of an HDF5 file (`.h5`/`.hdf5`; the rest of an existing file is kept). Returns the path."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        write_text(path, _csv_text(schedule))
    elif suffix in _HDF5_SUFFIXES:
        _write_hdf5(schedule, path, group or DEFAULT_GROUP)
    else:
        raise ValueError(f"schedule file {str(path)!r}: use a .csv, .h5 or .hdf5 name")
    return path


# ---------------------------------------------------------------- CSV
def _csv_text(schedule: Schedule) -> str:
    s, c = schedule.state, schedule.control
    buf = io.StringIO()
    buf.write(f"# schedule: {c} as a function of {s}\n")
    buf.write(f"# units: {s} {units.display_unit(s) or '-'}, {c} {units.display_unit(c) or '-'}\n")
    buf.write(f"# kind: {schedule.kind}\n")
    buf.write(f"# start: {float(units.to_display(s, schedule.start))!r}\n")
    buf.write(f"# beyond: {schedule.beyond}\n")
    buf.write(f"# blend: {float(units.to_display(s, schedule.blend))!r}\n")
    for key, val in schedule.meta.items():
        if isinstance(val, (str, int, float)):
            buf.write(f"# {key}: {val}\n")
    buf.write(f"{s},{c}\n")
    for xv, uv in zip(units.to_display(s, schedule.breakpoints), units.to_display(c, schedule.values)):
        buf.write(f"{float(xv)!r},{float(uv)!r}\n")
    return buf.getvalue()


def _read_csv(path: Path) -> dict:
    """A two-column CSV `<state>,<control>` (as `write_schedule` writes it)."""
    header = next((line.strip() for line in _text(path).splitlines()
                   if line.strip() and not line.strip().startswith("#")), None)
    cells = [c.strip() for c in header.split(",")] if header is not None else []
    if len(cells) != 2:
        raise DataError(f"expected a header of two columns '<state>,<control>', got {header!r}", file=str(path))
    # 'alpha_deg' and the like name the unit: the variable is 'alpha' (values in display units anyway)
    s, c = (h[:-4] if h.endswith("_deg") and h[:-4] in units.UNITS else h for h in cells)
    return _read_csv_columns(path, s, c)


def _text(path: Path) -> str:
    """The file's text, bounded and UTF-8 (`f4bif.files.read_text`; a bad file is one `DataError` line)."""
    return read_text(path, what="schedule file")


def _read_csv_columns(path: Path, state: str, control: str) -> dict:
    """`state` and `control` columns (or `<name>_deg`) of a CSV with a `# key: value` header, sorted
    by the state when the rows run in decreasing order."""
    lines = _text(path).splitlines()
    meta = {}
    rows = []
    for line in lines:
        s = line.strip()
        if s.startswith("#"):
            if ":" in s:
                key, val = s[1:].split(":", 1)
                meta[key.strip()] = val.strip()
        elif s:
            rows.append([c.strip() for c in s.split(",")])
    if not rows:
        raise DataError(f"{path} is empty", file=str(path))
    header = rows[0]
    idx = {}
    for want in (state, control):
        for cand in (want, f"{want}_deg"):
            if cand in header:
                idx[want] = header.index(cand)
                break
        else:
            raise DataError(f"{path} has no column {want!r} (columns: {', '.join(header)})", file=str(path))
    try:
        data = np.array([[float(r[idx[state]]), float(r[idx[control]])] for r in rows[1:]], float).reshape(-1, 2)
    except (ValueError, IndexError) as err:
        raise DataError(f"{path}: not a numeric table ({err})", file=str(path)) from None
    x, y = data[:, 0], data[:, 1]
    if x.size < 2:
        raise DataError(f"a schedule needs at least 2 points, {path} has {x.size}", file=str(path))
    d = np.diff(x)
    if not (np.all(d > 0) or np.all(d < 0)):
        i = int(np.argmax(~((d > 0) if d[0] > 0 else (d < 0))))
        raise DataError(f"the {state} column must be strictly monotonic ({x[i]:g} is followed by {x[i + 1]:g})",
                        file=str(path))
    order = np.argsort(x)
    out = {"state": state, "control": control, "breakpoints": units.from_display(state, x[order]),
           "values": units.from_display(control, y[order])}
    if "kind" in meta:
        out["kind"] = meta["kind"]
    if "start" in meta:
        out["start"] = float(units.from_display(state, float(meta["start"])))
    if "beyond" in meta:
        out["beyond"] = meta["beyond"]
    if "blend" in meta:
        out["blend"] = float(units.from_display(state, float(meta["blend"])))
    out["meta"] = {k: v for k, v in meta.items() if k not in _META_KEYS + ("units", "schedule")}
    return out


# ---------------------------------------------------------------- HDF5
def _write_hdf5(schedule: Schedule, path: Path, group: str) -> None:
    """Write into `group` of `path` (replacing that group only; the file is rewritten atomically)."""
    s, c = schedule.state, schedule.control
    with atomic_path(path) as tmp:
        if path.exists():
            shutil.copyfile(path, tmp)
        else:
            os.unlink(tmp)                     # h5py creates the file
        import h5py  # deferred: h5py is a 0.05 s import that checking a case does not need

        with h5py.File(tmp, "a") as h5:
            if group in h5:
                del h5[group]
            g = h5.create_group(group)
            g.attrs.update({"state": s, "control": c, "kind": schedule.kind, "beyond": schedule.beyond,
                            "start": float(units.to_display(s, schedule.start)),
                            "blend": float(units.to_display(s, schedule.blend)),
                            "start_units": units.display_unit(s)})
            d = g.create_dataset(s, data=units.to_display(s, schedule.breakpoints))
            d.attrs["units"] = units.display_unit(s)
            d = g.create_dataset(c, data=units.to_display(c, schedule.values))
            d.attrs["units"] = units.display_unit(c)
            for key, val in schedule.meta.items():
                if isinstance(val, (str, int, float)):
                    g.attrs[f"meta_{key}"] = val


def _read_hdf5(path: Path, group: str) -> dict:
    try:
        return _read_hdf5_group(path, group)
    except DataError:
        raise
    except KeyError as err:
        raise DataError(f"damaged schedule group: missing {' '.join(str(err).split())}", file=str(path),
                        key=group) from None
    except (ValueError, TypeError, IndexError, OSError) as err:
        raise DataError(f"damaged schedule group ({type(err).__name__}: {' '.join(str(err).split())})",
                        file=str(path), key=group) from None


def _read_hdf5_group(path: Path, group: str) -> dict:
    import h5py  # deferred: h5py is a 0.05 s import that checking a case does not need

    with h5py.File(path, "r") as h5:
        if group not in h5:
            raise DataError(f"no group {group!r} holding a schedule", file=str(path))
        g = h5[group]
        s, c = str(g.attrs["state"]), str(g.attrs["control"])
        out = {"state": s, "control": c,
               "breakpoints": units.from_display(s, np.asarray(g[s][()], dtype=float)),
               "values": units.from_display(c, np.asarray(g[c][()], dtype=float)),
               "kind": str(g.attrs.get("kind", "cubic")), "beyond": str(g.attrs.get("beyond", "hold")),
               "start": float(units.from_display(s, float(g.attrs["start"]))),
               "blend": float(units.from_display(s, float(g.attrs.get("blend", 0.0)))),
               "meta": {k[5:]: (v.item() if hasattr(v, "item") else v)
                        for k, v in g.attrs.items() if k.startswith("meta_")}}
    return out
