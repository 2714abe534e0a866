"""A small declarative schema for YAML case files: typed values, ranges, enums, nested mappings and lists."""

from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

from f4bif.errors import CaseError

_MISSING = object()


@dataclass
class Context:
    """Where a value came from: the case file, its directory (for relative paths) and YAML line marks."""

    file: str | None = None
    base_dir: str = "."
    marks: Mapping[str, tuple[int, int]] = field(default_factory=dict)

    def error(self, key: str, message: str, value: object = _MISSING) -> CaseError:
        line = self.marks.get(key)
        where = self.file
        if line is not None:
            if where:
                where = f"{where}:{line[0]}"
            else:
                message = f"{message} (line {line[0]})"
        if value is _MISSING:
            return CaseError(message, file=where, key=key or None)
        return CaseError(message, file=where, key=key or None, value=value, has_value=True)


def _join(path: str, key: object) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


class Spec:
    """Base of every schema node. `validate(value, path, ctx)` returns the checked (and defaulted) value."""

    def __init__(self, *, required: bool = False, default: Any = _MISSING, doc: str = "",
                 check: Callable[[Any, str, Context], None] | None = None):
        self.required = required
        self.default = default
        self.doc = doc
        self.check = check

    def has_default(self) -> bool:
        """A default of None means: optional, and left out when absent."""
        return self.default is not _MISSING and self.default is not None

    def validate(self, value: Any, path: str, ctx: Context) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def _post(self, value: Any, path: str, ctx: Context) -> Any:
        if self.check is not None:
            self.check(value, path, ctx)
        return value


class Scalar(Spec):
    """A number, integer, bool or string, with optional inclusive range and allowed choices."""

    _NAMES = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}

    def __init__(self, type_: type, *, min: float | None = None, max: float | None = None,
                 choices: Sequence[Any] | None = None, nonzero: bool = False, positive: bool = False,
                 unit: str = "", **kw):
        super().__init__(**kw)
        if type_ not in self._NAMES:
            raise TypeError(f"unsupported scalar type {type_!r}")
        self.type = type_
        self.min = min
        self.max = max
        self.choices = tuple(choices) if choices is not None else None
        self.nonzero = nonzero
        self.positive = positive
        self.unit = unit

    def validate(self, value: Any, path: str, ctx: Context) -> Any:
        t = self.type
        if t is bool:
            ok = isinstance(value, bool)
        elif t is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif t is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        else:
            ok = isinstance(value, str)
        if not ok:
            raise ctx.error(path, f"must be {self._NAMES[t]}, not {type(value).__name__}", value)
        if t is float:
            value = float(value)
            if not math.isfinite(value):
                raise ctx.error(path, "must be a finite number", value)
        u = f" {self.unit}" if self.unit else ""
        if self.min is not None and value < self.min:
            raise ctx.error(path, f"must be >= {self.min:g}{u}", value)
        if self.max is not None and value > self.max:
            raise ctx.error(path, f"must be <= {self.max:g}{u}", value)
        if self.positive and not value > 0:
            raise ctx.error(path, "must be > 0", value)
        if self.nonzero and value == 0:
            raise ctx.error(path, "must not be zero", value)
        if self.choices is not None and value not in self.choices:
            hint = _suggest(str(value), [str(c) for c in self.choices])
            raise ctx.error(path, f"must be one of {', '.join(map(str, self.choices))}{hint}", value)
        return self._post(value, path, ctx)


class Path(Spec):
    """A file path, relative to the case file's directory; `must_exist` checks it at load time."""

    def __init__(self, *, must_exist: bool = True, kind: str = "file", suffixes: Sequence[str] = (), **kw):
        super().__init__(**kw)
        self.must_exist = must_exist
        self.kind = kind          # file | dir
        self.suffixes = tuple(suffixes)

    def validate(self, value: Any, path: str, ctx: Context) -> Any:
        if not isinstance(value, str) or not value.strip():
            raise ctx.error(path, "must be a path (a non-empty string)", value)
        full = value if os.path.isabs(value) else os.path.normpath(os.path.join(ctx.base_dir, value))
        if self.suffixes and not full.lower().endswith(self.suffixes):
            raise ctx.error(path, f"must end with {' or '.join(self.suffixes)}", value)
        if self.must_exist:
            exists = os.path.isdir(full) if self.kind == "dir" else os.path.isfile(full)
            if not exists:
                raise ctx.error(path, f"{self.kind} not found: {full}", value)
        return self._post(full, path, ctx)


class List(Spec):
    """A YAML sequence whose items all follow `item`."""

    def __init__(self, item: Spec, *, min_len: int = 0, max_len: int | None = None, **kw):
        super().__init__(**kw)
        self.item = item
        self.min_len = min_len
        self.max_len = max_len

    def validate(self, value: Any, path: str, ctx: Context) -> Any:
        if not isinstance(value, list):
            raise ctx.error(path, f"must be a list, not {type(value).__name__}", value)
        if len(value) < self.min_len:
            raise ctx.error(path, f"needs at least {self.min_len} item(s), has {len(value)}")
        if self.max_len is not None and len(value) > self.max_len:
            raise ctx.error(path, f"takes at most {self.max_len} item(s), has {len(value)}")
        out = [self.item.validate(v, _join(path, i), ctx) for i, v in enumerate(value)]
        return self._post(out, path, ctx)


class Mapping_(Spec):
    """A YAML mapping with named fields; unknown keys are rejected with a "did you mean" suggestion.

    With `values=` instead of `fields=`, any key is accepted (optionally restricted to `keys`) and each
    value follows that one spec. `exclusive` names groups of keys of which at most one may appear
    (`one_of` groups need exactly one).
    """

    def __init__(self, fields: Mapping[str, Spec] | None = None, *, values: Spec | None = None,
                 keys: Sequence[str] | None = None, exclusive: Sequence[Sequence[str]] = (),
                 one_of: Sequence[Sequence[str]] = (), **kw):
        super().__init__(**kw)
        if (fields is None) == (values is None):
            raise TypeError("give exactly one of fields= or values=")
        self.fields = dict(fields) if fields is not None else None
        self.values = values
        self.keys = tuple(keys) if keys is not None else None
        self.exclusive = [tuple(g) for g in exclusive]
        self.one_of = [tuple(g) for g in one_of]

    def allowed(self) -> list[str]:
        return list(self.fields) if self.fields is not None else list(self.keys or ())

    def validate(self, value: Any, path: str, ctx: Context) -> Any:
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise ctx.error(path or "(top level)", f"must be a mapping (key: value), not {type(value).__name__}",
                            value)
        for k in value:
            if not isinstance(k, str):
                raise ctx.error(_join(path, k), "keys must be strings", k)
        allowed = self.allowed()
        if self.fields is not None or self.keys is not None:
            for k in value:
                if k not in allowed:
                    raise ctx.error(_join(path, k), f"unknown key{_suggest(k, allowed)}"
                                    f"; allowed: {', '.join(allowed)}")
        for group in self.exclusive + self.one_of:
            present = [k for k in group if k in value]
            if len(present) > 1:
                raise ctx.error(path or "(top level)",
                                f"give only one of {', '.join(group)} (found {', '.join(present)})")
        for group in self.one_of:
            if not any(k in value for k in group):
                raise ctx.error(path or "(top level)", f"needs one of {', '.join(group)}")
        out: dict[str, Any] = {}
        if self.fields is not None:
            for name, spec in self.fields.items():
                sub = _join(path, name)
                if name in value:
                    out[name] = spec.validate(value[name], sub, ctx)
                elif spec.required:
                    raise ctx.error(sub, "is required" + (f" ({spec.doc})" if spec.doc else ""))
                elif spec.has_default():
                    d = spec.default() if callable(spec.default) else spec.default
                    out[name] = spec.validate(d, sub, ctx) if isinstance(spec, Mapping_) else d
        else:
            for k, v in value.items():
                out[k] = self.values.validate(v, _join(path, k), ctx)
        return self._post(out, path, ctx)


Mapping = Mapping_  # public name; the trailing underscore only avoids shadowing typing.Mapping here


def _suggest(word: str, choices: Sequence[str]) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def suggest(word: str, choices: Sequence[str]) -> str:
    """' (did you mean 'x'?)' for the closest of `choices`, or '' when none is close."""
    return _suggest(word, choices)
