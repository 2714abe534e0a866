"""The run layer: the only code that turns a validated case into engine calls.

One module per command (`continue_`, `periodic`, `tailor`, `simulate`, `export_auto`, `check`) and one
builder (`build`) that makes the aircraft, the system, the schedules and the start point of a case. The
command line (`f4bif.cli`) and the paper's figures (`f4bif.figures`) call these functions and nothing below
them. Each run returns a typed result with a short `repr`.

``from f4bif.runs import run_continue`` works for every name below; a run's module is imported when one of
its names is first asked for, so that importing one command does not load every engine.
"""

from __future__ import annotations

from f4bif.lazy import lazy_names

_WHERE = {
    "ContinueResult": "continue_", "run_continue": "continue_",
    "PeriodicResult": "periodic", "run_periodic": "periodic",
    "TailorResult": "tailor", "CurveResult": "tailor", "ModalResult": "tailor", "ScheduledResult": "tailor",
    "run_tailor": "tailor", "run_curve": "tailor", "run_modal": "tailor", "run_scheduled": "tailor",
    "SimulateResult": "simulate", "run_simulate": "simulate",
    "run_export_auto": "export_auto",
    "run_check": "check", "run_info": "check",
}

__all__ = sorted(_WHERE)


__getattr__, __dir__ = lazy_names(__name__, _WHERE, globals())
