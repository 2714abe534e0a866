"""The one pseudo-arclength loop of every continuation: equilibria, two-parameter curves, periodic orbits.

The loop owns what they share: the step size (`StepControl`: grown after an easy step, shrunk after a
refused one; the run ends when it falls below ds_min), the step budget (max_steps), the order in which an
accepted step is examined and the stop reason. What the curve is comes from the `Tracer` it is given:

    predict(prev, ds)              the predicted point one arclength step ds beyond the last point
    correct(prev, prediction, ds)  corrector (Newton), tangent at the new point and the tests that accept
                                   the step: `Accepted(point, niter)`, `Rejected(why)`, or `Stop(reason,
                                   point)` when the step itself ends the run (e.g. on the border of the
                                   region where the problem can be evaluated)
    detect(prev, new, ds, index)   test functions and special points between prev and new (`Detected`)
    limits                         callables (prev, new, ds) -> Stop | None, asked in order, the first
                                   answer ends the run: parameter bounds (`ParameterBounds`), other stops
    store(points, point)           add a point to the run with its per-point outputs
    ahead(points, control, budget) optional: up to `budget` (point, niter) steps computed at once (default
                                   none), each one that the step below would accept, with nothing
                                   detected, no limit reached and no stop after it; they are stored as
                                   such steps are, then the loop goes on
    after_step(points, ds)         a check once the step is stored: a stop reason or None
    short_of(points)               words added to the stop reason "max_steps (N) reached" (default none)

as BifurcationKit.jl's continuation iterator splits its problem (tangent, corrector, events) from the loop
(step control, bounds, stopping). One step of `trace`:

    prediction -> correction -> refused: shrink the step (stop below ds_min) and try again
                             -> Stop: store its point (if any) and end
                             -> Accepted: detect -> store inserted points -> stop on a special point or
                                a limit: store the point it names (if any) and end -> store the new
                                point -> after_step -> grow the step after an easy correction
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

# A per-step progress callback: `progress(done, total)` after every stored step (done steps of at most
# total); the engines call it and know nothing of how it is shown.
StepProgress = Callable[[float, float], None]


@dataclass
class Accepted:
    """A corrected point the tracer accepts, with the corrector iterations it took."""

    point: Any
    niter: int


@dataclass
class Rejected:
    """A refused step: `why` (kept for the stop reason), the step to try next (None: ds * shrink) and the
    stop reason to give if that step is below ds_min (None: `StepControl.below_min` with `why`)."""

    why: str
    ds: float | None = None
    stop: str | None = None


@dataclass
class Stop:
    """The end of the run: its reason and the point to store last (None: the run ends at the last point)."""

    reason: str
    point: Any = None


@dataclass
class Detected:
    """What `Tracer.detect` found between two points: special points, points to store before the new one
    (e.g. orbits at user-given parameter values) and a stop reason (e.g. a special point to stop at)."""

    found: Sequence = ()
    inserted: Sequence = ()
    stop: str | None = None
    keep_new: bool = True     # on a stop: store the new point last (False: the run ends at the inserted ones)


@dataclass
class StepControl:
    """The arclength step: `ds` now, within [ds_min, ds_max]; times `grow` after a step of at most
    `easy_iter` corrector iterations, times `shrink` after a refused one. `below_min` is the stop reason
    (a format string of `ds_min` and `why`) when the step falls below ds_min."""

    ds: float
    ds_min: float
    ds_max: float
    grow: float
    shrink: float
    easy_iter: int
    below_min: str = "step below ds_min ({ds_min:g}): {why}"

    @classmethod
    def of(cls, options, easy_iter: int | None = None, below_min: str | None = None) -> "StepControl":
        """From any options with ds, ds_min, ds_max, grow, shrink and easy_iter."""
        o = options
        wording = {} if below_min is None else {"below_min": below_min}
        return cls(o.ds, o.ds_min, o.ds_max, o.grow, o.shrink, o.easy_iter if easy_iter is None else easy_iter,
                   **wording)

    def refused(self, step: Rejected) -> str | None:
        """Shrink the step after a refused one; the stop reason if it is now below ds_min, else None."""
        self.ds = self.ds * self.shrink if step.ds is None else step.ds
        if self.ds < self.ds_min:
            return step.stop if step.stop is not None else self.below_min.format(ds_min=self.ds_min, why=step.why)
        return None

    def accepted(self, niter: int) -> None:
        """Grow the step after an easy correction."""
        if niter <= self.easy_iter:
            self.ds = min(self.ds * self.grow, self.ds_max)


@dataclass
class ParameterBounds:
    """A limit: the run ends where `value(point)` leaves [lo, hi], on the bound itself.

    `locate(prev, new, ds, bound)` returns the point on the bound between prev and new, or None; that
    point is stored last (if None: `new` when `keep_outside`, else nothing). `reason(bound, last)` words
    the stop (last: the point stored, or None).
    """

    lo: float
    hi: float
    value: Callable[[Any], float]
    locate: Callable[[Any, Any, float, float], Any]
    reason: Callable[[float, Any], str]
    keep_outside: bool = False

    def __call__(self, prev, new, ds: float) -> Stop | None:
        p = self.value(new)
        bound = self.hi if p > self.hi else (self.lo if p < self.lo else None)
        if bound is None:
            return None
        end = self.locate(prev, new, ds, bound)
        if end is None and self.keep_outside:
            end = new
        return Stop(self.reason(bound, end), end)


class Tracer:
    """The parts of a continuation problem `trace` is given (see the module docstring); `predict` and
    `correct` must be provided, the others default to: no special points, no limits, a plain list append
    and no check after the step."""

    limits: Sequence[Callable[[Any, Any, float], Stop | None]] = ()

    def predict(self, prev, ds: float):
        raise NotImplementedError

    def correct(self, prev, prediction, ds: float) -> Accepted | Rejected | Stop:
        raise NotImplementedError

    def detect(self, prev, new, ds: float, index: int) -> Detected:
        return Detected()

    def store(self, points: list, point) -> None:
        points.append(point)

    def ahead(self, points: list, control: "StepControl", budget: int) -> Sequence:
        return ()

    def after_step(self, points: list, ds: float) -> str | None:
        return None

    def short_of(self, points: list) -> str:
        """What to add to the max_steps stop reason (e.g. the bound not reached); default nothing."""
        return ""


@dataclass
class Traced:
    """The points of one run in the order they were stored, the special points found and why it ended."""

    points: list
    found: list = field(default_factory=list)
    stop_reason: str = ""


def trace(tracer: Tracer, first, control: StepControl, max_steps: int,
          progress: StepProgress | None = None) -> Traced:
    """Continue from the point `first` until a stop, at most `max_steps` stored points after it.

    `progress(done, max_steps)`, if given, is called once the first point is stored and after every
    stored step, and once more when the run ends (done: the points stored after the first).

    A KeyboardInterrupt (Ctrl-C; SIGTERM raised as one), from the tracer or from `progress`, propagates
    with the attribute `partial`: the `Traced` points so far, stop reason "interrupted"."""
    run = Traced([])
    tracer.store(run.points, first)
    tell = progress if progress is not None else _silent
    try:
        tell(0, max_steps)
        run = _loop(tracer, run, control, max_steps, tell)
    except KeyboardInterrupt as err:
        run.stop_reason = "interrupted"
        err.partial = run
        raise
    tell(len(run.points) - 1, max_steps)
    return run


def _silent(done: float, total: float) -> None:
    """The progress callback of a run without one."""


def _loop(tracer: Tracer, run: Traced, control: StepControl, max_steps: int, tell: StepProgress) -> Traced:
    while len(run.points) - 1 < max_steps:
        plain = tracer.ahead(run.points, control, max_steps - (len(run.points) - 1))
        for point, niter in plain:
            tracer.store(run.points, point)
            tell(len(run.points) - 1, max_steps)
            control.accepted(niter)
        if plain:
            continue
        prev, ds = run.points[-1], control.ds
        step = tracer.correct(prev, tracer.predict(prev, ds), ds)
        if isinstance(step, Rejected):
            reason = control.refused(step)
            if reason is None:
                continue
            return _ended(tracer, run, Stop(reason))
        if isinstance(step, Stop):
            return _ended(tracer, run, step)
        new = step.point
        events = tracer.detect(prev, new, ds, len(run.points) - 1)
        run.found.extend(events.found)
        for point in events.inserted:
            tracer.store(run.points, point)
        end = Stop(events.stop, new if events.keep_new else None) if events.stop \
            else _first_limit(tracer.limits, prev, new, ds)
        if end is not None:
            return _ended(tracer, run, end)
        tracer.store(run.points, new)
        tell(len(run.points) - 1, max_steps)
        reason = tracer.after_step(run.points, ds)
        if reason:
            return _ended(tracer, run, Stop(reason))
        control.accepted(step.niter)
    run.stop_reason = f"max_steps ({max_steps}) reached" + tracer.short_of(run.points)
    return run


def _first_limit(limits, prev, new, ds: float) -> Stop | None:
    for limit in limits:
        end = limit(prev, new, ds)
        if end is not None:
            return end
    return None


def _ended(tracer: Tracer, run: Traced, end: Stop) -> Traced:
    if end.point is not None:
        tracer.store(run.points, end.point)
    run.stop_reason = end.reason
    return run
