"""Validation and mapping helpers shared by the frozen options dataclasses of equilibria and periodic orbits."""

from __future__ import annotations

import math
from dataclasses import asdict, fields

from f4bif.results import PointType


def as_point_types(values, detectable: frozenset, branch_kind: str) -> frozenset:
    """The point types named in `values` (labels or `PointType`), all of them among `detectable`."""
    out = set()
    for v in values:
        try:
            out.add(PointType(v.value if isinstance(v, PointType) else str(v).upper()))
        except ValueError:
            raise ValueError(f"`detect`: unknown point type {v!r}; use any of "
                             f"{sorted(t.value for t in detectable)}") from None
    bad = out - detectable
    if bad:
        raise ValueError(f"`detect`: {sorted(t.value for t in bad)} cannot be detected on {branch_kind} "
                         f"branches; use any of {sorted(t.value for t in detectable)}")
    return frozenset(out)


def set_positive_floats(opts, names) -> None:
    """Each named setting must be a finite number > 0; it is stored as a float."""
    for name in names:
        v = getattr(opts, name)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"`{name}` ({v!r}) must be a finite number > 0")
        object.__setattr__(opts, name, float(v))


def check_integers(opts, names_lows) -> None:
    """Each (name, lo) setting must be an integer >= lo."""
    for name, lo in names_lows:
        v = getattr(opts, name)
        if not isinstance(v, int) or isinstance(v, bool) or v < lo:
            raise ValueError(f"`{name}` ({v!r}) must be an integer >= {lo}")


def set_numbers(opts, names) -> None:
    """Each named setting must be a number other than NaN (may be infinite); it is stored as a float."""
    for name in names:
        v = getattr(opts, name)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or math.isnan(v):
            raise ValueError(f"`{name}` ({v!r}) must be a number (may be infinite)")
        object.__setattr__(opts, name, float(v))


def check_steps(opts) -> None:
    """ds_min <= ds <= ds_max and p_min < p_max."""
    if opts.ds_min > opts.ds:
        raise ValueError(f"`ds_min` ({opts.ds_min}) must be <= `ds` ({opts.ds})")
    if opts.ds > opts.ds_max:
        raise ValueError(f"`ds_max` ({opts.ds_max}) must be >= `ds` ({opts.ds})")
    if opts.p_min >= opts.p_max:
        raise ValueError(f"`p_min` ({opts.p_min}) must be < `p_max` ({opts.p_max})")


def check_step_factors(opts, order=("grow", "shrink", "max_turn_deg")) -> None:
    """grow >= 1, shrink < 1 and max_turn_deg <= 180, checked in the given order."""
    for name in order:
        v = getattr(opts, name)
        if name == "grow" and v < 1.0:
            raise ValueError(f"`grow` ({v}) must be >= 1")
        if name == "shrink" and v >= 1.0:
            raise ValueError(f"`shrink` ({v}) must be < 1")
        if name == "max_turn_deg" and v > 180.0:
            raise ValueError(f"`max_turn_deg` ({v}) must be <= 180")


class OptionsMixin:
    """`from_dict` (unknown keys rejected by name) and `replace` for a frozen options dataclass."""

    _where = "options"    # default key-path prefix of error messages

    @classmethod
    def from_dict(cls, d: dict, where: str | None = None):
        """Build from a plain mapping, rejecting unknown keys by name (`where` prefixes messages)."""
        where = cls._where if where is None else where
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"`{where}`: unknown key(s) {unknown}; known keys are {sorted(known)}")
        try:
            return cls(**d)
        except ValueError as exc:
            raise ValueError(f"`{where}`: {exc}") from None

    def replace(self, **changes):
        """A copy with some settings changed (validated again)."""
        d = asdict(self)
        d.update(changes)
        return type(self)(**d)
