"""Control programs in time (constant, step, ramp, pulse, doublet, piecewise-linear table) for any control."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

# Internal units throughout: rad for angles, N for thrust, s for time.


@dataclass(frozen=True)
class Program:
    """A control value as a function of time; subclasses give `value(t)` and their corner times."""

    def value(self, t):  # pragma: no cover - abstract
        raise NotImplementedError

    def breakpoints(self) -> tuple[float, ...]:
        """Times where the program or its slope jumps (the integrator restarts there)."""
        return ()

    def __call__(self, t):
        return self.value(t)


@dataclass(frozen=True)
class Constant(Program):
    level: float

    def value(self, t):
        return np.zeros_like(np.asarray(t, dtype=float)) + self.level


@dataclass(frozen=True)
class Step(Program):
    """`before` until `t0`, `after` from `t0` on."""

    t0: float
    before: float
    after: float

    def value(self, t):
        t = np.asarray(t, dtype=float)
        return np.where(t < self.t0, self.before, self.after)

    def breakpoints(self):
        return (float(self.t0),)


@dataclass(frozen=True)
class Ramp(Program):
    """`start` until `t0`, linear to `end` at `t1`, `end` afterwards."""

    t0: float
    t1: float
    start: float
    end: float

    def __post_init__(self):
        if not self.t1 > self.t0:
            raise ValueError(f"ramp: t1 ({self.t1}) must be > t0 ({self.t0})")

    def value(self, t):
        t = np.asarray(t, dtype=float)
        s = np.clip((t - self.t0) / (self.t1 - self.t0), 0.0, 1.0)
        return self.start + s * (self.end - self.start)

    def breakpoints(self):
        return (float(self.t0), float(self.t1))


@dataclass(frozen=True)
class Pulse(Program):
    """`base`, plus `amplitude` for `t0 <= t < t0 + duration`."""

    t0: float
    duration: float
    amplitude: float
    base: float = 0.0

    def __post_init__(self):
        if not self.duration > 0:
            raise ValueError(f"pulse: duration ({self.duration}) must be > 0")

    def value(self, t):
        t = np.asarray(t, dtype=float)
        on = (t >= self.t0) & (t < self.t0 + self.duration)
        return np.where(on, self.base + self.amplitude, self.base)

    def breakpoints(self):
        return (float(self.t0), float(self.t0 + self.duration))


@dataclass(frozen=True)
class Doublet(Program):
    """`base + amplitude` for `half_width`, then `base - amplitude` for `half_width`, then `base`."""

    t0: float
    half_width: float
    amplitude: float
    base: float = 0.0

    def __post_init__(self):
        if not self.half_width > 0:
            raise ValueError(f"doublet: half_width ({self.half_width}) must be > 0")

    def value(self, t):
        t = np.asarray(t, dtype=float)
        first = (t >= self.t0) & (t < self.t0 + self.half_width)
        second = (t >= self.t0 + self.half_width) & (t < self.t0 + 2 * self.half_width)
        return self.base + self.amplitude * (first.astype(float) - second.astype(float))

    def breakpoints(self):
        h = self.half_width
        return (float(self.t0), float(self.t0 + h), float(self.t0 + 2 * h))


@dataclass(frozen=True)
class Table(Program):
    """Piecewise-linear in time through (times, values); held constant outside the first/last time."""

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        t = np.asarray(self.times, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if t.ndim != 1 or t.size < 1 or t.shape != v.shape:
            raise ValueError(f"table: times ({t.size}) and values ({v.size}) must be 1-D of equal length >= 1")
        bad = np.nonzero(np.diff(t) <= 0)[0]
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"table: times must increase ({t[i]} is followed by {t[i + 1]})")
        object.__setattr__(self, "times", tuple(float(a) for a in t))
        object.__setattr__(self, "values", tuple(float(a) for a in v))

    def value(self, t):
        return np.interp(np.asarray(t, dtype=float), self.times, self.values)

    def breakpoints(self):
        return tuple(self.times)


@dataclass(frozen=True)
class Sum(Program):
    """The sum of several programs (e.g. a ramp plus a doublet on the same control)."""

    parts: tuple[Program, ...]

    def value(self, t):
        out = np.zeros_like(np.asarray(t, dtype=float))
        for p in self.parts:
            out = out + p.value(t)
        return out

    def breakpoints(self):
        return tuple(sorted({b for p in self.parts for b in p.breakpoints()}))


PROGRAM_TYPES: dict[str, type[Program]] = {"constant": Constant, "step": Step, "ramp": Ramp, "pulse": Pulse,
                                           "doublet": Doublet, "table": Table}


def program_from_data(parts: Sequence[Mapping]) -> Program:
    """A program from plain data: a list of ``{"kind": <PROGRAM_TYPES key>, <field>: <value>, ...}``
    (internal units, the fields of that program type); several parts make a `Sum` in that order."""
    progs = [PROGRAM_TYPES[p["kind"]](**{k: v for k, v in p.items() if k != "kind"}) for p in parts]
    return progs[0] if len(progs) == 1 else Sum(tuple(progs))


def programs_from_data(data: Mapping[str, Sequence[Mapping]]) -> dict[str, Program]:
    """{control: Program} from {control: parts} (see `program_from_data`), e.g. a case's `simulate.programs`."""
    return {c: program_from_data(parts) for c, parts in data.items()}


@dataclass(frozen=True)
class ControlPrograms:
    """The control vector in time: a base vector `u0` with some components replaced by programs.

    `names` are the control names in vector order (e.g. `f4bif.model.CONTROL_NAMES`); `programs` maps a
    name to its `Program`. Components without a program keep their `u0` value.
    """

    names: tuple[str, ...]
    u0: tuple[float, ...]
    programs: Mapping[str, Program] = field(default_factory=dict)

    def __post_init__(self):
        if len(self.names) != len(self.u0):
            raise ValueError(f"{len(self.names)} control names for {len(self.u0)} base values")
        for k in self.programs:
            if k not in self.names:
                raise KeyError(f"program for unknown control {k!r}; controls are {list(self.names)}")
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "u0", tuple(float(a) for a in self.u0))
        object.__setattr__(self, "_index", {k: self.names.index(k) for k in self.programs})

    @classmethod
    def constant(cls, names: Sequence[str], u0) -> "ControlPrograms":
        return cls(tuple(names), tuple(np.asarray(u0, dtype=float)))

    def __call__(self, t: float) -> np.ndarray:
        u = np.array(self.u0, dtype=float)
        for k, p in self.programs.items():
            u[self._index[k]] = float(p.value(t))
        return u

    def sample(self, t: np.ndarray) -> np.ndarray:
        """(len(t), m) control history at the times t."""
        t = np.asarray(t, dtype=float)
        u = np.tile(np.asarray(self.u0, dtype=float), (t.size, 1))
        for k, p in self.programs.items():
            u[:, self._index[k]] = p.value(t)
        return u

    def breakpoints(self) -> tuple[float, ...]:
        return tuple(sorted({b for p in self.programs.values() for b in p.breakpoints()}))
