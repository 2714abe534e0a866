"""Reading and writing `Schedule` files: CSV (`alpha,delta_tv` in degrees, `# key: value` header) and HDF5."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from f4bif import units

_META_KEYS = ("kind", "start", "beyond", "blend")


def write_csv(schedule, path: Path) -> None:
    from .schedule import _atomic_target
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
    tmp = _atomic_target(path)
    tmp.write_text(buf.getvalue())
    os.replace(tmp, path)


def read_csv(path: Path) -> dict:
    meta: dict[str, str] = {}
    rows: list[list[str]] = []
    header = None
    for lineno, line in enumerate(path.read_text().splitlines(), start=1):
        line = line.strip()
        if not line:
            continue
        if line.startswith("#"):
            if ":" in line:
                key, val = line[1:].split(":", 1)
                meta[key.strip()] = val.strip()
            continue
        cells = [c.strip() for c in line.split(",")]
        if header is None:
            header = cells
            if len(header) != 2:
                raise ValueError(f"{path}: line {lineno}: expected a header of two columns "
                                 f"'<state>,<control>', got {line!r}")
            continue
        if len(cells) != 2:
            raise ValueError(f"{path}: line {lineno}: expected 2 values, got {line!r}")
        rows.append(cells)
    if header is None or not rows:
        raise ValueError(f"{path}: no schedule data (need a header '<state>,<control>' and rows)")
    # 'alpha_deg' and the like name the unit: the variable is 'alpha' (values in display units anyway)
    s, c = (h[:-4] if h.endswith("_deg") and h[:-4] in units.UNITS else h for h in header)
    try:
        data = np.array([[float(a), float(b)] for a, b in rows])
    except ValueError as err:
        raise ValueError(f"{path}: non-numeric schedule value ({err})") from None
    out = {"state": s, "control": c, "breakpoints": units.from_display(s, data[:, 0]),
           "values": units.from_display(c, data[:, 1])}
    if "kind" in meta:
        out["kind"] = meta["kind"]
    if "start" in meta:
        out["start"] = float(units.from_display(s, float(meta["start"])))
    if "beyond" in meta:
        out["beyond"] = meta["beyond"]
    if "blend" in meta:
        out["blend"] = float(units.from_display(s, float(meta["blend"])))
    out["meta"] = {k: v for k, v in meta.items() if k not in _META_KEYS + ("units", "schedule")}
    return out


def write_hdf5(schedule, path: Path, group: str) -> None:
    """Write into `group` of `path` (replacing that group only; the file is rewritten atomically)."""
    import shutil

    import h5py

    from .schedule import _atomic_target
    tmp = _atomic_target(path)
    if path.exists():
        shutil.copyfile(path, tmp)
    else:
        tmp.unlink()
    s, c = schedule.state, schedule.control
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
    os.replace(tmp, path)


def read_hdf5(path: Path, group: str) -> dict:
    import h5py
    with h5py.File(path, "r") as h5:
        if group not in h5:
            raise ValueError(f"{path}: no group {group!r} holding a schedule")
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
