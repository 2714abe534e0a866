"""Bifurcation tailoring (paper §5): state–control swap, schedules, the scheduled system, eigenvalue placement, modal studies.

The names below are imported from their modules on first use, so that importing one module of the
package (its options, say) does not load the whole engine."""

from __future__ import annotations

from f4bif.lazy import lazy_names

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


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS, globals())
