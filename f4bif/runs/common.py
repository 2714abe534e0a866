"""What every run shares: the progress callback, the short `repr` of run results, plot file names."""

from __future__ import annotations

import os
from typing import Callable

from f4bif.continuation.arclength import StepProgress
from f4bif.errors import CaseError, DataError, OutOfTableRange, StartPointError, TrimError

Progress = Callable[[str], None]

# Errors that mean bad input (a case, a table, a start guess that cannot be trimmed): the command line
# prints them as one line and exits with status 2.
INPUT_ERRORS: tuple[type[Exception], ...] = (CaseError, DataError, OutOfTableRange, TrimError, StartPointError)


def numerical_stop(reason: str | None) -> bool:
    """Whether a branch's stop reason is a numerical failure (the step fell below ds_min without a bound
    being reached, a period turned non-positive) rather than a bound, a special point or max_steps.
    Reasons of both directions are joined by '; '."""
    for part in (reason or "").split("; "):
        if "below ds_min" in part and "at the bound of" not in part:
            return True
        if "non-positive" in part:
            return True
    return False


def incomplete_meta(reason: str) -> dict:
    """The result attributes of a file that holds a run's points so far (a checkpoint, an interrupted run,
    a numerical stop): `complete = False` and the reason (docs/results-format.md)."""
    return {"complete": False, "incomplete_reason": reason}


def say_nothing(stage: str) -> None:
    """The progress callback of a run called without one."""


def step_progress(progress, stage: str, unit: str = "step") -> StepProgress | None:
    """The per-step callback `(done, total)` the engines take, for one stage of a run: what
    `progress.steps(stage, unit)` returns when the run's progress callback has that method (the command
    line's bars), else None (no per-step reports)."""
    steps = getattr(progress, "steps", None)
    return steps(stage, unit) if callable(steps) else None


class ShortRepr:
    """Mixin for run results: a one-line `repr` naming what was computed and where it went, never the
    arrays themselves (a result holds thousands of numbers)."""

    def _summary(self) -> str:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._summary()})"


def plot_file(h5: str, spec: dict, default_stem: str) -> str:
    """Path of a plot: the spec's `file` (relative to the result's directory) or `<h5 stem>_<default_stem>.png`."""
    if spec.get("file"):
        path = spec["file"]
        return path if os.path.isabs(path) else os.path.join(os.path.dirname(h5), path)
    return f"{os.path.splitext(h5)[0]}_{default_stem}.png"
