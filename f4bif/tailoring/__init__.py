"""Bifurcation tailoring (paper §5): state–control swap, schedules, the scheduled system, eigenvalue placement, modal studies."""

from .modal import ModalReport, modal_report, rank_controls
from .placement import drag_eigenvalue, hold_eigenvalue
from .schedule import Schedule, ScheduleTravelError
from .scheduled import scheduled_system
from .swap import Swap, compute_schedule, swap

__all__ = ["ModalReport", "Schedule", "ScheduleTravelError", "Swap", "compute_schedule", "drag_eigenvalue",
           "hold_eigenvalue", "modal_report", "rank_controls", "scheduled_system", "swap"]
