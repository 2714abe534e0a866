"""A declarative aircraft (f4bif/aircraft) as the runs use it: the flight model at the case's altitude,
order, parameters and controls, its trim, the continuation system with one free control or parameter
(mirror symmetry and the tables' alpha/beta range as the system's state bounds), and `f(x, u)` over the
reduced states for `f4bif simulate`.
"""

from __future__ import annotations

import numpy as np

from f4bif import units
from f4bif.aircraft import REDUCED, STATES, FlightModel

# States whose sign flips under the mirror image in the plane of symmetry (the roll and yaw controls flip too).
MIRROR = frozenset({"beta", "phi", "p", "r"})


class DeclarativeAircraft:
    """A `FlightModel` with the case's held altitude `h` (m), `order` (12 or 13), parameters and controls
    (SI); `trim` replaces the controls by a trim's and keeps its state as `x_trim`."""

    def __init__(self, model: FlightModel, *, h: float, order: int, params: dict, controls: dict,
                 free: str | None = None):
        self.model, self.h, self.order = model, float(h), int(order)
        self.params, self.controls_si = dict(params), dict(controls)
        self.free = free
        self.state_names = REDUCED + (("power",) if self.order == 13 else ())
        self.control_names = tuple(model.d.controls)
        self.x_trim: np.ndarray | None = None
        self.trim_result = None
        self._idx = [STATES.index(n) for n in self.state_names]

    @property
    def par0(self) -> float:
        """The free parameter's value (SI) in the aircraft's controls or parameters."""
        f = self.free
        return float(self.controls_si[f] if f in self.controls_si else self.params[f])

    @staticmethod
    def display(name: str, value: float) -> float:
        return float(units.to_display(name, value))

    def trim(self, speed: float, gamma: float) -> None:
        """Wings-level trim at `speed` (m/s) and flight-path angle `gamma` (rad) at the held altitude; the
        trimmed controls replace the case's (the engine, pitch, roll and yaw controls)."""
        r = self.model.trim(speed, self.h, gamma=gamma, params=self.params, controls=self.controls_si)
        self.trim_result = r
        self.controls_si.update(r.controls)
        self.x_trim = np.array([r.states[n] for n in self.state_names], dtype=float)

    def table_range(self, variable: str) -> tuple[float, float]:
        """The range of `variable` (SI) common to every table with it (or abs() of it) as an axis."""
        lo, hi = -np.inf, np.inf
        for t in self.model.d.tables.values():
            for var, ax in zip(t.variables, t.axes):
                if var == variable:
                    lo, hi = max(lo, ax[0]), min(hi, ax[-1])
                elif var == f"abs({variable})":
                    lo, hi = max(lo, -ax[-1]), min(hi, ax[-1])
        return lo, hi

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.full(len(self.state_names), -np.inf)
        hi = np.full(len(self.state_names), np.inf)
        for name in ("alpha", "beta"):
            i = self.state_names.index(name)
            lo[i], hi[i] = self.table_range(name)
        return lo, hi

    def system(self, free: str):
        """The continuation `ODESystem` in `free` (a control or a parameter), par0 the current value."""
        m = self.model
        sys = m.as_system(free, controls=self.controls_si, params=self.params, h=self.h, order=self.order)
        self.free = free
        mirror_par = free in {c.name for c in m.d.controls.values() if c.role in ("roll", "yaw")}
        flips = np.array([-1.0 if n in MIRROR else 1.0 for n in self.state_names])
        sys.symmetry = (lambda x: np.asarray(x) * flips, (lambda p: -np.asarray(p)) if mirror_par
                        else (lambda p: np.array(p, copy=True)))
        sys.state_bounds = self.state_bounds()
        sys.meta.update(par0=[self.par0], free=free,
                        periodic_states={self.state_names.index(a): 2 * np.pi for a in ("phi", "theta")})
        return sys

    def f(self, x, u):
        """Reduced-state derivative at control vector `u` (in `control_names` order, SI); batches (k, n)."""
        x = np.asarray(x)
        if x.ndim == 2:
            u = np.broadcast_to(np.asarray(u), (x.shape[0], len(self.control_names)))
            return np.array([self.f(xi, ui) for xi, ui in zip(x, u)])
        full = [0.0] * self.order
        for i, j in enumerate(self._idx):
            full[j] = x[i]
        full[STATES.index("h")] = self.h
        c = dict(zip(self.control_names, np.asarray(u)))
        xd = self.model.rhs(full, c, self.params)
        return np.array([xd[j] for j in self._idx])
