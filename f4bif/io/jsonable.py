"""JSON for settings, options and special-point data: numpy values made plain, complex and arrays tagged."""

from __future__ import annotations

import json
from typing import Any, Mapping

import numpy as np


def _to_jsonable(v: Any) -> Any:
    if isinstance(v, np.ndarray) or isinstance(v, (list, tuple)) and v and isinstance(v[0], complex):
        a = np.asarray(v)
        if np.iscomplexobj(a):
            return {"__complex__": [a.real.tolist(), a.imag.tolist()]}
        return {"__array__": a.tolist()}
    if isinstance(v, (complex, np.complexfloating)):
        return {"__complex__": [float(v.real), float(v.imag)]}
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, Mapping):
        return {str(k): _to_jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_to_jsonable(x) for x in v]
    if isinstance(v, (frozenset, set)):
        return sorted(_to_jsonable(x) for x in v)
    if hasattr(v, "value") and isinstance(getattr(v, "value"), (str, int)):   # enums
        return v.value
    return v


def _from_jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        if set(v) == {"__complex__"}:
            re_, im = v["__complex__"]
            a = np.asarray(re_, float) + 1j * np.asarray(im, float)
            return complex(a) if a.ndim == 0 else a
        if set(v) == {"__array__"}:
            return np.asarray(v["__array__"])
        return {k: _from_jsonable(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_from_jsonable(x) for x in v]
    return v


def dumps(v: Any) -> str:
    """JSON text of settings/options/point data (complex and array values tagged)."""
    return json.dumps(_to_jsonable(v), allow_nan=True, default=repr)


def loads(text: str) -> Any:
    """Inverse of `dumps` (tagged complex values and arrays come back as numpy)."""
    return _from_jsonable(json.loads(text))


to_jsonable = _to_jsonable
from_jsonable = _from_jsonable
