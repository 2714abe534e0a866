"""The run layer: the only code that turns a validated case into engine calls.

One module per command (`continue_`, `periodic`, `tailor`, `simulate`, `export_auto`) and one builder
(`build`) that makes the aircraft, the system, the schedules and the start point of a case. The command
line (`f4bif.cli`) and the paper's figures (`f4bif.figures`) call these functions and nothing below them.
Each run returns a typed result with a short `repr`.
"""

from f4bif.runs.continue_ import ContinueResult, run_continue
from f4bif.runs.export_auto import run_export_auto
from f4bif.runs.periodic import PeriodicResult, run_periodic
from f4bif.runs.simulate import SimulateResult, run_simulate
from f4bif.runs.tailor import (
           CurveResult,
           ModalResult,
           TailorResult,
           run_curve,
           run_modal,
           run_tailor,
)

__all__ = ["ContinueResult", "CurveResult", "ModalResult", "PeriodicResult", "SimulateResult", "TailorResult",
           "run_continue", "run_curve", "run_export_auto", "run_modal", "run_periodic", "run_simulate",
           "run_tailor"]
