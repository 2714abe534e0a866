"""`f4bif check` and `f4bif info`: validate what a case needs before computing, and describe the model."""

from __future__ import annotations

from f4bif.errors import CaseError, DataError
from f4bif.io.case import Case
from f4bif.model import Aircraft, aot
from f4bif.runs import build


def run_check(case: Case, *, model: bool = True) -> None:
    """Load the case's aircraft tables and schedules (the case itself validated when it was loaded);
    raises `CaseError` (or the model's input errors) on the first problem. Nothing is computed."""
    if model:
        build.build_aircraft(case)
        if case.schedules:
            build.build_schedules(case)


def run_info(order: int = 8, interpolation: str = "cubic", tables: str | None = None) -> str:
    """The model summary `f4bif info` prints (states, mass and geometry, condition, table source)."""
    try:
        ac = Aircraft.from_config(order=order, interpolation=interpolation, aero_tables=tables)
    except DataError as err:
        raise CaseError.wrap(err) from None
    return ac.summary()


def kernels_line() -> str:
    """Where the equilibrium and simulation kernels come from in this installation."""
    if aot.load() is not None:
        return f"equilibrium and simulation kernels: compiled ahead of time (f4bif/model/_aot/{aot.module_name()})"
    why = "F4BIF_AOT=0" if aot.disabled() else "not built for this source: make aot"
    return f"equilibrium and simulation kernels: numba, compiled on first use ({why})"
