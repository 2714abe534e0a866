"""Write and read f4bif results in HDF5 (display units, a `units` attribute on every dataset, atomic writes)."""

from __future__ import annotations

import datetime as _dt
import io
import json
import os
import subprocess
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

import h5py
import numpy as np

from f4bif import __version__, units
from f4bif.files import atomic_path, deferred_signals
from f4bif.results import CURVE_KINDS, Branch, CycleCurve, PeriodicBranch, PointStatus, PointType, SpecialPoint
from f4bif.errors import CaseError, DataError
from f4bif.io.jsonable import _from_jsonable, _to_jsonable, dumps

FORMAT = "f4bif-results"
FORMAT_VERSION = 1
_STR = h5py.string_dtype("utf-8")
_COMPRESS_FROM = 4096          # arrays with at least this many values are stored gzip-compressed (lossless)


@dataclass
class Results:
    """Everything a result file holds, with branches converted back to internal units."""

    branches: list[Branch] = field(default_factory=list)
    periodic: list[PeriodicBranch] = field(default_factory=list)
    cycle_curves: list[CycleCurve] = field(default_factory=list)
    case_text: str = ""
    settings: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)
    path: str = ""

    def branch(self, key: str) -> Branch:
        for b in self.branches:
            if b.id == key or b.label == key:
                return b
        raise CaseError(f"no branch {key!r}; branches: {', '.join(b.id for b in self.branches)}",
                        file=self.path)

    @property
    def complete(self) -> bool:
        """False for a run that stopped early (Ctrl-C, SIGTERM, a numerical stop) or a checkpoint written
        while it ran; `incomplete_reason` says why. Files without the attribute are complete."""
        return bool(self.meta.get("complete", True))

    @property
    def incomplete_reason(self) -> str:
        return "" if self.complete else str(self.meta.get("incomplete_reason", ""))


# ---------------------------------------------------------------- provenance
def git_commit() -> str | None:
    """The commit of the f4bif source tree ('+dirty' when modified), or None outside a git checkout."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=5).stdout.strip()
        if not sha:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return sha + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


# ---------------------------------------------------------------- low-level writers
def _dset(g: h5py.Group, name: str, data: Any, unit: str | Iterable[str], **attrs) -> h5py.Dataset:
    if isinstance(data, str):
        d = g.create_dataset(name, data=data, dtype=_STR)
    else:
        arr = np.asarray(data)
        if arr.dtype.kind in "US" or arr.dtype == object:
            d = g.create_dataset(name, data=np.asarray(arr, dtype=object).astype(str).tolist(), dtype=_STR)
        elif arr.size >= _COMPRESS_FROM:
            d = g.create_dataset(name, data=arr, compression="gzip", compression_opts=4, shuffle=True)
        else:
            d = g.create_dataset(name, data=arr)
    d.attrs["units"] = unit if isinstance(unit, str) else np.array(list(unit), dtype=_STR)
    for k, v in attrs.items():
        d.attrs[k] = v
    return d


def _disp_cols(names: Iterable[str], a: np.ndarray) -> np.ndarray:
    """Columns of `a` (last axis) converted name by name to display units."""
    a = np.array(a, dtype=float, copy=True)
    for j, n in enumerate(names):
        a[..., j] = units.to_display(n, a[..., j])
    return a


def _int_cols(names: Iterable[str], a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    for j, n in enumerate(names):
        a[..., j] = units.from_display(n, a[..., j])
    return a


def _names_attr(names: Iterable[str]) -> np.ndarray:
    return np.array(list(names), dtype=_STR)


def _write_points(g: h5py.Group, pts: list[SpecialPoint], state_names: tuple[str, ...]) -> None:
    sp = g.create_group("special_points")
    sp.attrs["count"] = len(pts)
    pnames: list[str] = []
    for p in pts:
        for k in p.parameter:
            if k not in pnames:
                pnames.append(k)
    n = len(state_names)
    par = np.full((len(pts), len(pnames)), np.nan)
    st = np.full((len(pts), n), np.nan)
    for i, p in enumerate(pts):
        for j, k in enumerate(pnames):
            if k in p.parameter:
                par[i, j] = units.to_display(k, float(p.parameter[k]))
        s = np.asarray(p.state, float).ravel()
        st[i, :min(n, s.size)] = _disp_cols(state_names[:s.size], s[None, :n])[0]
    _dset(sp, "type", [p.type.value if isinstance(p.type, PointType) else str(p.type) for p in pts], "")
    _dset(sp, "index", np.array([p.index for p in pts], dtype=np.int64), "")
    _dset(sp, "status", [getattr(p.status, "value", str(p.status)) for p in pts], "")
    _dset(sp, "parameter", par, [units.display_unit(k) for k in pnames], columns=_names_attr(pnames))
    _dset(sp, "state", st, [units.display_unit(k) for k in state_names], columns=_names_attr(state_names))
    br = np.array([p.bracket if p.bracket is not None else (np.nan, np.nan) for p in pts], float).reshape(-1, 2)
    _dset(sp, "bracket", br, "arclength (internal units)")
    _dset(sp, "tolerance", np.array([np.nan if p.tolerance is None else p.tolerance for p in pts], float), "")
    _dset(sp, "data", [dumps(p.data) for p in pts], "internal (JSON: frequency rad/s, period s, ...)")


def _read_points(g: h5py.Group, state_names: tuple[str, ...]) -> list[SpecialPoint]:
    if "special_points" not in g:
        return []
    sp = g["special_points"]
    k = int(_attr(sp, "count"))
    if k == 0:
        return []
    if k < 0:
        raise _Bad(f"{sp.name}", "attribute `count` is negative")
    pnames = [str(x) for x in _attr(_ds(sp, "parameter"), "columns")]
    par = _array(sp, "parameter", (k, len(pnames)))
    st = _int_cols(state_names, _array(sp, "state", (k, len(state_names))))
    for name in ("type", "index", "status", "tolerance", "data"):
        _array(sp, name, (k,))
    _array(sp, "bracket", (k, 2))
    out = []
    for i in range(k):
        br = sp["bracket"][i]
        tol = float(sp["tolerance"][i])
        out.append(SpecialPoint(
            type=_point_type(_s(sp["type"][i]), f"{sp.name}/type[{i}]"), index=int(sp["index"][i]),
            parameter={n: float(units.from_display(n, par[i, j])) for j, n in enumerate(pnames)
                       if not np.isnan(par[i, j])},
            state=st[i], status=_point_status(_s(sp["status"][i]), f"{sp.name}/status[{i}]"),
            bracket=None if np.isnan(br).all() else (float(br[0]), float(br[1])),
            tolerance=None if np.isnan(tol) else tol,
            data=_json(sp["data"][i], f"{sp.name}/data[{i}]")))
    return out


class _Bad(Exception):
    """A bad item of a result file: (HDF5 path of the item, what is wrong)."""


def _ds(g: h5py.Group, name: str) -> h5py.Dataset:
    if name not in g:
        raise _Bad(f"{g.name.rstrip('/')}/{name}", "missing dataset")
    d = g[name]
    if not isinstance(d, h5py.Dataset):
        raise _Bad(d.name, "is a group, not a dataset")
    return d


def _group(g: h5py.Group, name: str) -> h5py.Group:
    if name not in g:
        raise _Bad(f"{g.name.rstrip('/')}/{name}", "missing group")
    sub = g[name]
    if not isinstance(sub, h5py.Group):
        raise _Bad(sub.name, "is a dataset, not a group")
    return sub


def _attr(obj, name: str):
    if name not in obj.attrs:
        raise _Bad(f"{obj.name}@{name}", "missing attribute")
    return obj.attrs[name]


def _array(g: h5py.Group, name: str, shape: tuple) -> np.ndarray:
    """Dataset `name` of `g`, checked against `shape` (None: any length on that axis)."""
    a = _ds(g, name)[()]
    got = np.shape(a)
    if len(got) != len(shape) or any(w is not None and w != n for w, n in zip(shape, got)):
        want = "(" + ", ".join("*" if w is None else str(w) for w in shape) + ")"
        raise _Bad(f"{g.name.rstrip('/')}/{name}", f"has shape {got}, expected {want}")
    return a


def _json(raw, where: str):
    try:
        return _from_jsonable(json.loads(_s(raw)))
    except (ValueError, TypeError) as err:
        raise _Bad(where, f"bad JSON ({err})") from None


def _s(x: Any) -> str:
    return x.decode() if isinstance(x, bytes) else str(x)


# ---------------------------------------------------------------- branches
def _write_branch(root: h5py.Group, b: Branch) -> None:
    g = root.create_group(b.id)
    names = tuple(b.state_names)
    g.attrs.update({"id": b.id, "label": b.label or "", "kind": b.kind, "parameter_name": b.parameter_name,
                    "state_names": _names_attr(names), "stop_reason": b.stop_reason,
                    "options": dumps(b.options), "n_points": b.n_points})
    _dset(g, "parameter", units.to_display(b.parameter_name, np.asarray(b.parameter, float)),
          units.display_unit(b.parameter_name), parameter_name=b.parameter_name)
    _dset(g, "states", _disp_cols(names, b.states), [units.display_unit(n) for n in names],
          columns=_names_attr(names))
    _dset(g, "arclength", np.asarray(b.arclength, float), "arclength (internal units)")
    if b.eigenvalues is not None:
        _dset(g, "eigenvalues", np.asarray(b.eigenvalues, complex), "1/s")
    if b.stable is not None:
        _dset(g, "stable", np.asarray(b.stable, bool), "")
    if b.n_unstable is not None:
        _dset(g, "n_unstable", np.asarray(b.n_unstable, np.int64), "")
    if b.eigenvectors is not None:
        _dset(g, "eigenvectors", np.asarray(b.eigenvectors, complex), "internal (rad, rad/s, m/s)",
              rows=_names_attr(names))
    if b.sensitivities is not None:
        _dset(g, "sensitivities", np.asarray(b.sensitivities, complex), "1/s per internal parameter unit",
              parameters=_names_attr(b.sensitivity_names))
    if b.extra:
        eg = g.create_group("extra")
        for k, v in b.extra.items():
            _dset(eg, k, units.to_display(k, np.asarray(v)), units.display_unit(k))
    _write_points(g, b.special_points, names)


def _read_branch(g: h5py.Group) -> Branch:
    names = tuple(_s(x) for x in _attr(g, "state_names"))
    pname = _s(_attr(g, "parameter_name"))
    for a in ("id", "kind", "label", "stop_reason", "options"):
        _attr(g, a)
    n = _array(g, "parameter", (None,)).shape[0]
    opt = lambda k, *shape: _array(g, k, (n,) + shape) if k in g else None  # noqa: E731
    extra = {k: units.from_display(k, _ds(g["extra"], k)[()]) for k in g["extra"]} if "extra" in g else {}
    sens = g["sensitivities"] if "sensitivities" in g else None
    m = len(names)
    return Branch(
        id=_s(g.attrs["id"]), parameter_name=pname, state_names=names,
        parameter=np.asarray(units.from_display(pname, g["parameter"][()]), float),
        states=_int_cols(names, _array(g, "states", (n, m))), arclength=_array(g, "arclength", (n,)),
        eigenvalues=opt("eigenvalues", None), stable=opt("stable"), n_unstable=opt("n_unstable"),
        eigenvectors=opt("eigenvectors", None, None), sensitivities=None if sens is None else sens[()],
        sensitivity_names=() if sens is None else tuple(_s(x) for x in _attr(sens, "parameters")),
        extra=extra, special_points=_read_points(g, names), kind=_s(g.attrs["kind"]),
        label=_s(g.attrs["label"]) or None, stop_reason=_s(g.attrs["stop_reason"]),
        options=_json(g.attrs["options"], f"{g.name}@options"))


def _write_periodic(root: h5py.Group, b: PeriodicBranch) -> None:
    g = root.create_group(b.id)
    names = tuple(b.state_names)
    g.attrs.update({"id": b.id, "label": b.label or "", "parameter_name": b.parameter_name,
                    "state_names": _names_attr(names), "stop_reason": b.stop_reason, "source": b.source,
                    "options": dumps(b.options), "n_points": b.n_points})
    su = [units.display_unit(n) for n in names]
    cols = _names_attr(names)
    _dset(g, "parameter", units.to_display(b.parameter_name, np.asarray(b.parameter, float)),
          units.display_unit(b.parameter_name), parameter_name=b.parameter_name)
    _dset(g, "period", np.asarray(b.period, float), "s")
    _dset(g, "arclength", np.asarray(b.arclength, float), "arclength (internal units)")
    _dset(g, "mesh", np.asarray(b.mesh, float), "1 (time / period)")
    _dset(g, "profiles", _disp_cols(names, b.profiles), su, columns=cols)
    _dset(g, "state_max", _disp_cols(names, b.state_max), su, columns=cols)
    _dset(g, "state_min", _disp_cols(names, b.state_min), su, columns=cols)
    _dset(g, "multipliers", np.asarray(b.multipliers, complex), "")
    _dset(g, "stable", np.asarray(b.stable, bool), "")
    _dset(g, "trivial_multiplier_error", np.asarray(b.trivial_multiplier_error, float), "")
    _write_points(g, b.special_points, names)


def _read_periodic(g: h5py.Group) -> PeriodicBranch:
    names = tuple(_s(x) for x in _attr(g, "state_names"))
    pname = _s(_attr(g, "parameter_name"))
    for a in ("id", "label", "stop_reason", "options", "source"):
        _attr(g, a)
    n, m = _array(g, "parameter", (None,)).shape[0], len(names)
    mesh = _array(g, "mesh", (n, None))
    k = mesh.shape[1]
    return PeriodicBranch(
        id=_s(g.attrs["id"]), parameter_name=pname, state_names=names,
        parameter=np.asarray(units.from_display(pname, g["parameter"][()]), float),
        period=_array(g, "period", (n,)), arclength=_array(g, "arclength", (n,)), mesh=mesh,
        profiles=_int_cols(names, _array(g, "profiles", (n, k, m))),
        state_max=_int_cols(names, _array(g, "state_max", (n, m))),
        state_min=_int_cols(names, _array(g, "state_min", (n, m))), multipliers=_array(g, "multipliers", (n, None)),
        stable=_array(g, "stable", (n,)), trivial_multiplier_error=_array(g, "trivial_multiplier_error", (n,)),
        special_points=_read_points(g, names), source=_s(g.attrs["source"]),
        label=_s(g.attrs["label"]) or None, stop_reason=_s(g.attrs["stop_reason"]),
        options=_json(g.attrs["options"], f"{g.name}@options"))


def _write_cycle_curve(root: h5py.Group, c: CycleCurve) -> None:
    g = root.create_group(c.id)
    names, pn = tuple(c.state_names), tuple(c.parameter_names)
    g.attrs.update({"id": c.id, "label": c.label or "", "kind": c.kind, "parameter_names": _names_attr(pn),
                    "state_names": _names_attr(names), "stop_reason": c.stop_reason, "source": c.source,
                    "options": dumps(c.options), "n_points": c.n_points,
                    "start_index": int(c.options.get("start_index", 0))})
    su = [units.display_unit(n) for n in names]
    cols = _names_attr(names)
    par = np.column_stack([units.to_display(pn[0], np.asarray(c.pa, float)),
                           units.to_display(pn[1], np.asarray(c.pb, float))]).reshape(-1, 2)
    _dset(g, "parameter", par, [units.display_unit(n) for n in pn], columns=_names_attr(pn))
    _dset(g, "period", np.asarray(c.period, float), "s")
    _dset(g, "theta", np.asarray(c.theta, float), "rad (NS angle: multipliers exp(+-i theta); NaN off NS curves)")
    _dset(g, "arclength", np.asarray(c.arclength, float), "arclength (internal units)")
    _dset(g, "multipliers", np.asarray(c.multipliers, complex), "")
    if c.n_unstable is not None:
        _dset(g, "n_unstable", np.asarray(c.n_unstable, np.int64), "")
    _dset(g, "state_max", _disp_cols(names, c.state_max), su, columns=cols)
    _dset(g, "state_min", _disp_cols(names, c.state_min), su, columns=cols)
    _dset(g, "l2_norm", c.l2_norm(), "internal (rad, rad/s, m/s)")
    _dset(g, "mesh", np.asarray(c.mesh, float), "1 (time / period; NaN-padded)")
    _dset(g, "profiles", _disp_cols(names, c.profiles), su, columns=cols)
    _write_points(g, c.special_points, names)


def _read_cycle_curve(g: h5py.Group) -> CycleCurve:
    names = tuple(_s(x) for x in _attr(g, "state_names"))
    pn = tuple(_s(x) for x in np.atleast_1d(_attr(g, "parameter_names")))
    if len(pn) != 2:
        raise _Bad(f"{g.name}@parameter_names", f"names {len(pn)} parameters, expected 2")
    kind = _s(_attr(g, "kind"))
    if kind not in CURVE_KINDS:
        raise _Bad(f"{g.name}@kind", f"unknown curve kind {kind!r} (one of {', '.join(CURVE_KINDS)})")
    for a in ("id", "label", "stop_reason", "options", "source"):
        _attr(g, a)
    par = _array(g, "parameter", (None, 2))
    n, m = par.shape[0], len(names)
    mesh = _array(g, "mesh", (n, None))
    k = mesh.shape[1]
    _array(g, "l2_norm", (n,))
    options = _json(g.attrs["options"], f"{g.name}@options")
    if not isinstance(options, dict):
        raise _Bad(f"{g.name}@options", "is not a JSON object")
    return CycleCurve(
        id=_s(g.attrs["id"]), kind=kind, parameter_names=pn, state_names=names,
        pa=np.asarray(units.from_display(pn[0], par[:, 0]), float),
        pb=np.asarray(units.from_display(pn[1], par[:, 1]), float),
        period=_array(g, "period", (n,)), theta=_array(g, "theta", (n,)), arclength=_array(g, "arclength", (n,)),
        multipliers=_array(g, "multipliers", (n, None)),
        state_max=_int_cols(names, _array(g, "state_max", (n, m))),
        state_min=_int_cols(names, _array(g, "state_min", (n, m))), mesh=mesh,
        profiles=_int_cols(names, _array(g, "profiles", (n, k, m))),
        special_points=_read_points(g, names), stop_reason=_s(g.attrs["stop_reason"]), options=options,
        label=_s(g.attrs["label"]) or None, source=_s(g.attrs["source"]),
        n_unstable=_array(g, "n_unstable", (n,)) if "n_unstable" in g else None)


# ---------------------------------------------------------------- extra groups
def _write_extra(g: h5py.Group, content: Mapping[str, Any]) -> None:
    """Nested dict -> groups. Values: arrays/scalars/strings (units ''), (value, units) pairs, dicts
    (subgroups); the key '@attrs' holds a dict of group attributes."""
    for k, v in content.items():
        if k == "@attrs":
            for ak, av in v.items():
                g.attrs[ak] = av if not isinstance(av, (dict, list)) else json.dumps(_to_jsonable(av))
        elif isinstance(v, Mapping):
            _write_extra(g.create_group(k), v)
        elif isinstance(v, tuple) and len(v) == 2 and isinstance(v[1], str):
            _dset(g, k, v[0], v[1])
        else:
            _dset(g, k, v, "")


def _read_extra(g: h5py.Group) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if g.attrs:
        out["@attrs"] = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in g.attrs.items()}
    for k, v in g.items():
        if isinstance(v, h5py.Group):
            out[k] = _read_extra(v)
        else:
            val = v[()]
            if isinstance(val, bytes):
                val = val.decode()
            elif isinstance(val, np.ndarray) and val.dtype == object:
                val = np.array([_s(x) for x in val.ravel()], dtype=object).reshape(val.shape)
            out[k] = val
    return out


# ---------------------------------------------------------------- public API
def atomic_write(path: str | os.PathLike, write: Any) -> None:
    """Call `write(h5py.File)` on a temporary file beside `path`, then fsync it and rename it over `path`
    (`f4bif.files.atomic_path`).

    If `write` raises (or the process dies), `path` keeps its old content and no temporary file remains
    (a hard kill can leave a hidden `.<name>.*.h5.tmp`, never a truncated `path`).

    The file is built in memory and written to disk by Python in one go: a full disk or a file-size
    limit is then a plain OSError (ENOSPC, EFBIG) with every HDF5 object already closed, never an HDF5
    write failure that leaves objects open until interpreter shutdown (where h5py can crash).
    """
    buf = io.BytesIO()
    # h5py writes to the buffer through Python callbacks from its C code, where a KeyboardInterrupt would be
    # swallowed ("Exception ignored"); held back, a Ctrl-C or SIGTERM acts after the build, before any file
    with deferred_signals():
        with h5py.File(buf, "w") as f:
            write(f)
    try:
        with atomic_path(path, suffix=".h5.tmp") as tmp, open(tmp, "wb") as fh:
            fh.write(buf.getbuffer())
    except OSError as err:
        if err.filename is not None or err.errno is None:
            raise
        raise type(err)(err.errno, err.strerror, os.fspath(path)) from None    # say which file


def write_results(path: str | os.PathLike, branches: Iterable[Branch] = (),
                  periodic: Iterable[PeriodicBranch] = (), extra_groups: Mapping[str, Mapping] | None = None,
                  case_text: str = "", settings: Mapping[str, Any] | None = None,
                  meta: Mapping[str, Any] | None = None, cycle_curves: Iterable[CycleCurve] = ()) -> str:
    """Write one result file atomically; returns its path. See docs/results-format.md for the layout.

    The root attribute `complete` is True unless `meta` says otherwise (a checkpoint or an interrupted
    run: `meta={"complete": False, "incomplete_reason": "..."}`)."""
    branches, periodic, curves = list(branches), list(periodic), list(cycle_curves)
    for kind, items in (("branch", branches), ("periodic branch", periodic), ("cycle curve", curves)):
        ids = [b.id for b in items]
        bad = [i for i in ids if not i or "/" in i or i.startswith(".")]
        if bad:
            raise ValueError(f"{kind} id {bad[0]!r} cannot name an HDF5 group (no '/', not empty)")
        dup = {i for i in ids if ids.count(i) > 1}
        if dup:
            raise ValueError(f"duplicate {kind} id(s) {sorted(dup)}")
    extra_groups = dict(extra_groups or {})
    clash = set(extra_groups) & {"branches", "periodic", "cycle_curves", "case", "meta"}
    if clash:
        raise ValueError(f"extra group name(s) {sorted(clash)} are reserved")

    def write(f: h5py.File) -> None:
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["f4bif_version"] = __version__
        f.attrs["git_commit"] = git_commit() or ""
        f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
        f.attrs["units"] = "display: deg, deg/s, m/s, N, s (see the units attribute of each dataset)"
        f.attrs["complete"] = True
        for k, v in (meta or {}).items():
            f.attrs[k] = v if isinstance(v, (str, int, float, bool, np.number)) else json.dumps(_to_jsonable(v))
        c = f.create_group("case")
        _dset(c, "text", case_text, "")
        _dset(c, "settings", dumps(dict(settings or {})), "display (JSON)")
        bg = f.create_group("branches")
        bg.attrs["order"] = _names_attr([b.id for b in branches])
        for b in branches:
            _write_branch(bg, b)
        pg = f.create_group("periodic")
        pg.attrs["order"] = _names_attr([b.id for b in periodic])
        for b in periodic:
            _write_periodic(pg, b)
        if curves:                              # only in files of two-parameter cycle runs
            cg = f.create_group("cycle_curves")
            cg.attrs["order"] = _names_attr([c.id for c in curves])
            for c in curves:
                _write_cycle_curve(cg, c)
        for name, content in extra_groups.items():
            _write_extra(f.create_group(name), content)

    atomic_write(path, write)
    return os.fspath(path)


def read_results(path: str | os.PathLike) -> Results:
    """Read a file written by `write_results`; a missing or foreign file raises CaseError."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise CaseError("result file not found", file=path)
    try:
        f = h5py.File(path, "r")
    except OSError as err:
        raise CaseError(f"not an HDF5 file ({err})", file=path) from None
    try:
        with f:
            if _s(f.attrs.get("format", "")) != FORMAT:
                raise CaseError("not an f4bif result file (no format attribute 'f4bif-results')", file=path)
            return _read_file(f, path)
    except _Bad as err:
        where, what = err.args
        raise DataError(what, file=path, key=where.lstrip("/")) from None
    except (KeyError, ValueError, TypeError, IndexError, AttributeError, OSError, RuntimeError) as err:
        if isinstance(err, DataError):
            raise
        raise DataError(f"damaged result file ({type(err).__name__}: {' '.join(str(err).split())})",
                        file=path) from None


def _order(g: h5py.Group) -> list[str]:
    """The `order` attribute of a group: names of its members, each present as a group."""
    order = [_s(x) for x in np.atleast_1d(_attr(g, "order"))]
    for k in order:
        if k not in g or not isinstance(g[k], h5py.Group):
            raise _Bad(f"{g.name}@order", f"names {k!r}, which is not a group of {g.name}")
    return order


def _point_status(raw: str, where: str) -> PointStatus:
    try:
        return PointStatus(raw)
    except ValueError:
        raise _Bad(where, f"unknown point status {raw!r}") from None


def _point_type(raw: str, where: str) -> PointType:
    try:
        return PointType(raw)
    except ValueError:
        raise _Bad(where, f"unknown point type {raw!r}") from None


def _read_file(f: h5py.File, path: str) -> Results:
    meta = {k: (_s(v) if isinstance(v, (bytes, str)) else v) for k, v in f.attrs.items()}
    bg, pg, cg = _group(f, "branches"), _group(f, "periodic"), _group(f, "case")
    branches = []
    for k in _order(bg):
        branches.append(_read_branch(bg[k]))
    periodic = [_read_periodic(pg[k]) for k in _order(pg)]
    curves = []
    if "cycle_curves" in f:
        cc = _group(f, "cycle_curves")
        curves = [_read_cycle_curve(cc[k]) for k in _order(cc)]
    extra = {k: _read_extra(f[k]) for k in f if k not in ("branches", "periodic", "cycle_curves", "case")}
    text = _s(_ds(cg, "text")[()])
    settings = _json(_ds(cg, "settings")[()], "/case/settings")
    if not isinstance(settings, dict):
        raise _Bad("/case/settings", "is not a JSON object")
    return Results(branches, periodic, curves, text, settings, meta, extra, path)
