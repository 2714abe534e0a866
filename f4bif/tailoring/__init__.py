"""Bifurcation tailoring (paper §5): state–control swap, schedules, the scheduled system, eigenvalue placement, modal studies.

The names below are imported from their modules on first use, so that importing one module of the
package (its options, say) does not load the whole engine."""

from __future__ import annotations

import importlib

# name -> module of the package that defines it
_EXPORTS = {
    "ModalReport": "modal",
    "modal_report": "modal",
    "rank_controls": "modal",
    "drag_eigenvalue": "placement",
    "hold_eigenvalue": "placement",
    "Schedule": "schedule",
    "ScheduleTravelError": "schedule",
    "scheduled_system": "scheduled",
    "Swap": "swap",
    "compute_schedule": "swap",
}
# The swap function itself is `f4bif.tailoring.swap.swap`: `swap` here is the module of that name.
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
