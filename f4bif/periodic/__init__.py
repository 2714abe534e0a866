"""Periodic orbits: orthogonal collocation, continuation from Hopf points, Floquet multipliers, LPC/PD/NS/BP.

The names below are imported from their modules on first use, so that importing one module of the
package (its options, say) does not load the whole engine."""

from __future__ import annotations

import importlib

# name -> module of the package that defines it
_EXPORTS = {
    "continue_periodic": "continue_",
    "HopfStart": "hopf_start",
    "OrbitStart": "hopf_start",
    "PeriodicOptions": "options",
    "PDStart": "switching",
    "pd_start": "switching",
    "BPStart": "switching",
    "bp_start": "switching",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
