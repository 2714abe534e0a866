"""AUTO-07p constants (the `c.<name>` file): defaults, validation of names and values, and the new-style text format."""

from __future__ import annotations

from typing import Any, Mapping

# AUTO-07p constants f4bif writes; values not given fall back to AUTO's own defaults.
KNOWN = {
    "NDIM", "IPS", "IRS", "ILP", "ICP", "NTST", "NCOL", "IAD", "ISP", "ISW", "IPLT", "NBC", "NINT", "NMX",
    "NPR", "MXBF", "IID", "ITMX", "ITNW", "NWTN", "JAC", "EPSL", "EPSU", "EPSS", "DS", "DSMIN", "DSMAX",
    "IADS", "THL", "THU", "UZR", "UZSTOP", "RL0", "RL1", "A0", "A1", "NPAR", "IIS", "IBR", "LAB", "TY",
    "SP", "STOP", "PAR", "U", "NUNSTAB", "NSTAB", "IEQUIB", "ITWIST", "ISTART", "IPSI", "IREV", "IFIXED",
    "e", "s", "dat", "sv", "unames", "parnames", "U0", "PAR0",
}
_INT = {"NDIM", "IPS", "IRS", "ILP", "NTST", "NCOL", "IAD", "ISP", "ISW", "IPLT", "NBC", "NINT", "NMX", "NPR",
        "MXBF", "IID", "ITMX", "ITNW", "NWTN", "JAC", "IADS", "NPAR", "IIS", "IBR", "LAB"}
_FLOAT = {"EPSL", "EPSU", "EPSS", "DS", "DSMIN", "DSMAX", "RL0", "RL1", "A0", "A1"}

# Tight settings for cross-checks: special points located to ~1e-9 in arclength.
TIGHT = {"EPSL": 1e-10, "EPSU": 1e-10, "EPSS": 1e-8, "ITMX": 30, "ITNW": 10, "NWTN": 5}


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(float(value))
    if isinstance(value, str):
        return f"'{value}'"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_fmt(k)}: {_fmt(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    try:   # numpy scalars
        return _fmt(value.item())
    except AttributeError:
        raise TypeError(f"cannot write {value!r} ({type(value).__name__}) as an AUTO-07p constant") from None


def validate_constants(const: Mapping[str, Any]) -> None:
    """Raise ValueError naming the key for unknown names, wrong types or impossible values."""
    for key, val in const.items():
        if key not in KNOWN:
            raise ValueError(f"unknown AUTO-07p constant {key!r}; known: {sorted(KNOWN)}")
        if key in _INT and not (isinstance(val, int) or hasattr(val, "__index__")):
            raise ValueError(f"AUTO-07p constant {key} must be an integer, got {val!r}")
        if key in _FLOAT and not isinstance(val, (int, float)):
            raise ValueError(f"AUTO-07p constant {key} must be a number, got {val!r}")
    for key in ("NDIM", "ICP"):
        if key not in const:
            raise ValueError(f"AUTO-07p constants need {key}")
    if int(const["NDIM"]) < 1:
        raise ValueError(f"AUTO-07p constant NDIM must be >= 1, got {const['NDIM']}")
    if "DSMIN" in const and "DSMAX" in const and not 0 < const["DSMIN"] <= const["DSMAX"]:
        raise ValueError(f"AUTO-07p constants need 0 < DSMIN ({const['DSMIN']}) <= DSMAX ({const['DSMAX']})")


def format_constants(const: Mapping[str, Any]) -> str:
    """The text of a new-style AUTO-07p constants file: one `KEY=value` per line."""
    validate_constants(const)
    return "".join(f"{k}={_fmt(v)}\n" for k, v in const.items())
