"""A declarative aircraft (f4bif/aircraft) as the runs use it: the flight model at the case's altitude,
order, parameters and controls, its trim, the continuation system with one free control or parameter
(mirror symmetry and the tables' alpha/beta range as the system's state bounds), and `f(x, u)` over the
reduced states for `f4bif simulate`.
"""

from __future__ import annotations

import numpy as np

from f4bif import units
from f4bif.aircraft import REDUCED, STATES, FlightModel
from f4bif.continuation.system import ODESystem
from f4bif.errors import DataError
from f4bif.model.trim import newton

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
        """The range of `variable` (SI) for the continuation's state bounds: on each side the breakpoints
        common to the tables with it (or abs() of it) as an axis that do not extrapolate on that side, and
        where every such table extrapolates (f16-lofi, whose tables all extrapolate as the book code does)
        the breakpoints common to all of them. So the f16-hifi leading-edge-flap tables, which end at
        alpha = 45 deg and extrapolate above it (there they enter multiplied by d_lef = 0), do not bound
        alpha: its range is the basic tables' -20 ... 90 deg."""
        lo, hi = [-np.inf, -np.inf], [np.inf, np.inf]       # [every table, the non-extrapolating ones]
        for t in self.model.d.tables.values():
            for var, ax, ext in zip(t.variables, t.axes, t.extrapolate):
                if var == variable:
                    a, b = ax[0], ax[-1]
                    strict_lo, strict_hi = ext not in ("linear", "below"), ext not in ("linear", "above")
                elif var == f"abs({variable})":
                    a, b = -ax[-1], ax[-1]
                    strict_lo = strict_hi = ext not in ("linear", "above")
                else:
                    continue
                lo[0], hi[0] = max(lo[0], a), min(hi[0], b)
                if strict_lo:
                    lo[1] = max(lo[1], a)
                if strict_hi:
                    hi[1] = min(hi[1], b)
        return (lo[1] if np.isfinite(lo[1]) else lo[0]), (hi[1] if np.isfinite(hi[1]) else hi[0])

    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.full(len(self.state_names), -np.inf)
        hi = np.full(len(self.state_names), np.inf)
        for name in ("alpha", "beta"):
            i = self.state_names.index(name)
            lo[i], hi[i] = self.table_range(name)
        return lo, hi

    def mirror_symmetric(self, tol: float = 1e-9) -> bool:
        """True when the model is symmetric about its plane of symmetry: in wings-level flight at beta = 0,
        p = r = 0 and the roll and yaw controls at zero, beta, p and r stay zero (checked at alpha every
        5 deg over the tables' range, the upper end left out). The f16-hifi wind-tunnel tables are not
        (Cl, Cn and CY are not zero at beta = 0), so its branches get no mirror images."""
        if getattr(self, "_mirror", None) is None:
            lo, hi = self.table_range("alpha")
            lo, hi = max(lo, np.radians(-20.0)), min(hi, np.radians(90.0))
            c = {k: (0.0 if self.model.d.controls[k].role in ("roll", "yaw") else v)
                 for k, v in self.controls_si.items()}
            bad = 0.0
            for a in np.linspace(lo, hi, round(np.degrees(hi - lo) / 5.0) + 1)[:-1]:
                x = {"V": 150.0, "alpha": a, "beta": 0.0, "phi": 0.0, "theta": a, "p": 0.0, "q": 0.0, "r": 0.0}
                xd = self.f(np.array([x.get(n, 0.0 if n != "power" else 50.0) for n in self.state_names]),
                            np.array([c[n] for n in self.control_names]))
                bad = max(bad, *(abs(xd[self.state_names.index(n)]) for n in ("beta", "p", "r")))
            self._mirror = bool(bad <= tol)
        return self._mirror

    @property
    def pitch_control(self) -> str:
        """The definition's pitch control (role pitch), e.g. delta_h of f16-hifi."""
        return next(c.name for c in self.model.d.controls.values() if c.role == "pitch")

    def system(self, free: str):
        """The continuation `ODESystem` with par = [free, the other controls...] (SI): `free` (a control or
        a parameter) first, at its current value, then every other control of the definition at the
        aircraft's value, so that a schedule or the tailoring swap can make any control a function of the
        states; par0 in meta."""
        m = self.model
        names = self.state_names
        if free not in self.controls_si and free not in self.params:
            raise DataError(f"free parameter must be a control or a parameter "
                            f"({', '.join(list(self.controls_si) + list(self.params))})", key="free", value=free)
        others = tuple(c for c in self.control_names if c != free)
        par_names = (free,) + others
        base_c, base_p, h, order, idx = dict(self.controls_si), dict(self.params), self.h, self.order, self._idx
        i_h = STATES.index("h")

        def f(x, par):
            c, pr = dict(base_c), dict(base_p)
            (c if free in c else pr)[free] = par[0]
            for k, name in enumerate(others, start=1):
                c[name] = par[k]
            full = [0.0] * order
            for i, j in enumerate(idx):
                full[j] = x[i]
            full[i_h] = h + 0.0 * x[0]
            xd = m.rhs(full, c, pr)
            return np.array([xd[j] for j in idx])

        self.free = free
        sys = ODESystem(f=f, n=len(names), npar=len(par_names), state_names=names, par_names=par_names,
                        meta={"aircraft": m.d.name, "h": h, "order": order})
        roll_yaw = {c.name for c in m.d.controls.values() if c.role in ("roll", "yaw")}
        flips = np.array([-1.0 if n in MIRROR else 1.0 for n in names])
        pflips = np.array([-1.0 if n in roll_yaw else 1.0 for n in par_names])
        sys.symmetry = (lambda x: np.asarray(x) * flips, lambda p: np.asarray(p) * pflips) \
            if self.mirror_symmetric() else None
        sys.state_bounds = self.state_bounds()
        sys.meta.update(par0=[self.par0] + [self.controls_si[c] for c in others], free=free,
                        periodic_states={names.index(a): 2 * np.pi for a in ("phi", "theta")})
        return sys

    def equilibrium(self, system, par, x_guess, what: str = "equilibrium") -> np.ndarray:
        """The equilibrium of `system` (an `ODESystem` of `system()`, schedules applied or not) at parameters
        `par`, Newton's from `x_guess` (`TrimError` naming `what` when it does not converge)."""
        par = np.asarray(par, dtype=float)
        return newton(lambda Z: np.array([system.f(z, par.astype(Z.dtype)) for z in Z]),
                      np.asarray(x_guess, dtype=float), names=tuple(self.state_names), what=what)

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
