"""`Aircraft`: the F-4J-class model at order 5, 7, 8 or 10, with exact Jacobians, trim, symmetry and `as_system`."""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

import numpy as np
import yaml

from f4bif.continuation.system import ODESystem
from f4bif.errors import DataError
from f4bif.facts import CONTROL_NAMES, HELD_STATES, MIRROR_CONTROLS, MIRROR_STATES, SAS_STATE_NAMES, STATE_NAMES
from f4bif.units import DEG, INTERNAL_UNITS, display_unit, to_display

from . import trim as _trim
from .aero import AeroModel
from .atmosphere import FT, G0, density
from .equations import ModelParams, f as f8
from .interp import KINDS, OutOfTableRange
from .sas import SASParams, sas_rhs
from .tables import load_tables

DATA_DIR = Path(__file__).resolve().parent.parent / "data" / "f4j"
H = 1e-30
HELD = HELD_STATES
BACKENDS = ("compiled", "numpy")
BACKEND_ENV = "F4BIF_MODEL_BACKEND"


def _default_backend() -> str:
    """'compiled' (numba kernels, `fast.py`) unless F4BIF_MODEL_BACKEND=numpy selects the reference path."""
    b = os.environ.get(BACKEND_ENV, "compiled").strip().lower() or "compiled"
    if b not in BACKENDS:
        raise DataError(f"must be one of {', '.join(BACKENDS)}", file="environment", key=BACKEND_ENV, value=b)
    return b


def _num(d: dict, key: str, file: str, path: str) -> float:
    if key not in d:
        raise DataError("missing value", file=file, key=f"{path}{key}")
    try:
        return float(d[key])
    except (TypeError, ValueError):
        raise DataError("must be a number", file=file, key=f"{path}{key}", value=d[key]) from None


def read_aircraft_yaml(path: Path) -> dict:
    """Mass, inertia, geometry, nozzle, condition and defaults from an aircraft.yaml (SI, display angles)."""
    file = str(path)
    try:
        d = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DataError("aircraft data file not found", file=file) from None
    if not isinstance(d, dict):
        raise DataError("must hold a mapping", file=file)
    out = {"name": str(d.get("name", "aircraft")), "mass": _num(d, "mass", file, "")}
    for sect, keys in (("inertia", ("Ixx", "Iyy", "Izz", "Ixz")), ("geometry", ("S", "b", "c")),
                       ("nozzle", ("x", "z")), ("condition", ("altitude_ft", "thrust"))):
        sub = d.get(sect)
        if not isinstance(sub, dict):
            raise DataError("missing section", file=file, key=sect)
        for k in keys:
            out[f"{sect}.{k}"] = _num(sub, k, file, f"{sect}.")
    out["fixed_states"] = dict(d.get("fixed_states") or {})
    out["sas"] = dict(d.get("sas") or {})
    out["nozzle.travel_deg"] = float(d.get("nozzle", {}).get("travel_deg", 22.0))
    st = d.get("stabilator_travel_deg", [-21.0, 9.0])
    if not (isinstance(st, (list, tuple)) and len(st) == 2 and float(st[0]) < float(st[1])):
        raise DataError("must be [min, max] in degrees with min < max", file=file, key="stabilator_travel_deg",
                        value=st)
    out["stabilator_travel_deg"] = (float(st[0]), float(st[1]))
    for k in ("mass", "inertia.Ixx", "inertia.Iyy", "inertia.Izz", "geometry.S", "geometry.b", "geometry.c"):
        if not out[k] > 0:
            raise DataError("must be positive", file=file, key=k, value=out[k])
    return out


@lru_cache(maxsize=16)
def _cached_aero_model(path: str, kind: str, stamp: tuple, fallback: str | None = None,
                       scale: tuple = ()) -> AeroModel:
    return AeroModel(load_tables(path, fallback=fallback, scale=dict(scale)), kind)


def _aero_model(path: str, kind: str, fallback: str | None = None, scale: dict | None = None) -> AeroModel:
    """Tables made into interpolants once per (directory, kind, file modification times, fallback, scale)."""
    root = Path(path)
    stamp = tuple(sorted((q.name, q.stat().st_mtime_ns) for q in root.glob("*.csv"))) if root.is_dir() else ()
    if fallback is None and not scale:
        return _cached_aero_model(path, kind, stamp)
    return _cached_aero_model(path, kind, stamp, fallback, tuple(sorted((scale or {}).items())))


class Aircraft:
    """The aircraft model: f(x, u) at one order, x (..., n), u (..., 5), internal units (rad, rad/s, SI)."""

    def __init__(self, params: ModelParams, order: int = 8, *, sas: SASParams | None = None,
                 fixed_states: dict | None = None, default_thrust: float = 60000.0, name: str = "aircraft",
                 tables_source: str = "", altitude: float = 0.0, nozzle_travel: float = 22.0 * DEG,
                 stabilator_travel: tuple[float, float] = (-21.0 * DEG, 9.0 * DEG), backend: str | None = None):
        if order not in HELD:
            raise DataError("must be 5, 7, 8 or 10", key="order", value=order)
        self.params = params
        self.order = order
        self.sas = sas if order == 10 else None
        if order == 10 and self.sas is None:
            self.sas = SASParams()
        fixed = {"V": 150.0, "phi": 0.0, "theta": 0.0}
        for k, v in (fixed_states or {}).items():
            if k not in fixed:
                raise DataError("unknown fixed state (known: V, phi, theta)", key=f"fixed_states.{k}")
            fixed[k] = float(v)
        if not fixed["V"] > 0:
            raise DataError("must be positive", key="fixed_states.V", value=fixed["V"])
        self.fixed_states = {k: fixed[k] for k in HELD[order]}
        self._fixed_all = fixed
        names = tuple(s for s in STATE_NAMES if s not in HELD[order])
        self.state_names = names + (SAS_STATE_NAMES if order == 10 else ())
        self.n = len(self.state_names)
        self.control_names = CONTROL_NAMES
        self._idx8 = [STATE_NAMES.index(s) for s in names]
        self.default_thrust = float(default_thrust)
        self.name = name
        self.tables_source = tables_source
        self.altitude = altitude
        self.nozzle_travel = nozzle_travel
        self.stabilator_travel = tuple(stabilator_travel)
        self.g = params.g
        self.aero = params.aero
        self.backend = _default_backend() if backend is None else backend
        self._fast = None          # compiled_model.CompiledModel, built on first use
        self._fast_key = None

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_config(cls, order: int = 8, interpolation: str = "cubic", aero_tables=None, sas=None,
                    fixed_states=None, aircraft_data=None, backend: str | None = None,
                    table_scale: dict | None = None) -> "Aircraft":
        """Build from a case's `model` section (internal units); tables default to the packaged set, and a
        user's directory missing some coefficients takes those from the packaged set. `table_scale`:
        coefficient -> factor its table is multiplied by.

        `backend`: 'compiled' (default; numba kernels) or 'numpy' (the vectorised reference path); the
        default can be changed with the environment variable F4BIF_MODEL_BACKEND.
        """
        if interpolation not in KINDS:
            raise DataError(f"must be one of {', '.join(KINDS)}", key="interpolation", value=interpolation)
        if sas is not None and order != 10:
            raise DataError(f"SAS gains need model.order 10, not {order}", key="sas")
        tables = Path(aero_tables) if aero_tables is not None else DATA_DIR
        if aircraft_data is None:
            aircraft_data = tables / "aircraft.yaml" if (tables / "aircraft.yaml").is_file() \
                else DATA_DIR / "aircraft.yaml"
        d = read_aircraft_yaml(Path(aircraft_data))
        shipped = tables.resolve() == DATA_DIR.resolve()
        aero = _aero_model(str(tables.resolve()), interpolation, None if shipped else str(DATA_DIR), table_scale)
        altitude = d["condition.altitude_ft"] * FT
        params = ModelParams(
            mass=d["mass"], Ixx=d["inertia.Ixx"], Iyy=d["inertia.Iyy"], Izz=d["inertia.Izz"],
            Ixz=d["inertia.Ixz"], S=d["geometry.S"], b=d["geometry.b"], c=d["geometry.c"],
            rho=density(altitude), g=G0, nozzle_x=d["nozzle.x"], nozzle_z=d["nozzle.z"], aero=aero)
        fx = d["fixed_states"]
        defaults = {"V": float(fx.get("V", 150.0)), "phi": float(fx.get("phi_deg", 0.0)) * DEG,
                    "theta": float(fx.get("theta_deg", 0.0)) * DEG}
        defaults.update(fixed_states or {})
        sas_p = SASParams.from_config(sas, d["sas"]) if order == 10 else None
        return cls(params, order, sas=sas_p, fixed_states=defaults, default_thrust=d["condition.thrust"],
                   name=d["name"], tables_source=str(tables), altitude=altitude,
                   nozzle_travel=d["nozzle.travel_deg"] * DEG,
                   stabilator_travel=tuple(v * DEG for v in d["stabilator_travel_deg"]), backend=backend)

    # ----------------------------------------------------------------- right-hand side
    def expand(self, x) -> np.ndarray:
        """The 8 states [p, q, r, alpha, beta, V, phi, theta] of x (..., n), held states filled in."""
        x = np.asarray(x)
        if x.shape[-1] != self.n:
            raise ValueError(f"state has {x.shape[-1]} components; order {self.order} needs {self.n} "
                             f"({', '.join(self.state_names)})")
        if self.order in (8, 10):
            return x[..., :8]
        x8 = np.empty(x.shape[:-1] + (8,), dtype=np.result_type(x, float))
        for k, s in enumerate(STATE_NAMES):
            x8[..., k] = self._fixed_all[s] if s in HELD[self.order] else x[..., self._idx8.index(k)]
        return x8

    @property
    def backend(self) -> str:
        """'compiled' (numba kernels of `f4bif.model.fast`) or 'numpy' (the vectorised reference path)."""
        return self._backend

    @backend.setter
    def backend(self, value: str) -> None:
        if value not in BACKENDS:
            raise DataError(f"must be one of {', '.join(BACKENDS)}", key="backend", value=value)
        self._backend = value

    def compiled(self):
        """The `compiled_model.CompiledModel` of this aircraft (rebuilt when params, SAS or held states are replaced),
        or None on the numpy backend or without numba."""
        if self._backend != "compiled":
            return None
        k = self._fast_key
        if k is None or k[0] is not self.params or k[1] is not self.sas or k[2] is not self._fixed_all:
            from . import compiled_model  # deferred: the kernels, only when the compiled backend is used
            # the kernels are equations.py itself: a subclass with its own right-hand side keeps numpy
            own = type(self)._f8 is Aircraft._f8 and type(self).f_reference is Aircraft.f_reference
            self._fast = compiled_model.CompiledModel(self) if own and compiled_model.available() else None
            self._fast_key = (self.params, self.sas, self._fixed_all)
        return self._fast

    def _f8(self, x8, u):
        return f8(x8, u, self.params)

    def f(self, x, u) -> np.ndarray:
        """x-dot (..., n) at x (..., n), u (..., 5); broadcasts; complex-safe."""
        fm = self.compiled()
        if fm is not None:
            out = fm.f(x, u)
            if out is not None:
                return out
        return self.f_reference(x, u)     # also what raises (OutOfTableRange, bad shapes) for the compiled path

    def f_reference(self, x, u) -> np.ndarray:
        """f by the vectorised numpy path (the reference the compiled kernels are tested against)."""
        x = np.asarray(x)
        u = np.asarray(u)
        if u.shape[-1] != 5:
            raise ValueError(f"controls have {u.shape[-1]} components; need 5 ({', '.join(CONTROL_NAMES)})")
        if self.order == 10:
            return sas_rhs(self._f8, x, u, self.sas)
        xd = self._f8(self.expand(x), u)
        return xd if self.order == 8 else xd[..., self._idx8]

    def jac_x(self, x, u) -> np.ndarray:
        """Exact d f/d x (..., n, n) by the complex step (compiled: the n complex evaluations in one call)."""
        fm = self.compiled()
        if fm is not None:
            out = fm.jac_x(x, u)
            if out is not None:
                return out
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        xx = x[..., None, :] + 1j * H * np.eye(self.n)
        return np.swapaxes(np.imag(self.f_reference(xx, u[..., None, :])) / H, -1, -2)

    def jac_u(self, x, u) -> np.ndarray:
        """Exact d f/d u (..., n, 5) by the complex step, one batched (or compiled) call."""
        fm = self.compiled()
        if fm is not None:
            out = fm.jac_u(x, u)
            if out is not None:
                return out
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        uu = u[..., None, :] + 1j * H * np.eye(5)
        return np.swapaxes(np.imag(self.f_reference(x[..., None, :], uu)) / H, -1, -2)

    # ----------------------------------------------------------------- states and controls
    @property
    def state_units(self) -> tuple[str, ...]:
        """Internal units of the states (rad, rad/s, m/s)."""
        extra = {"r_washout": "rad/s", "delta_r_act": "rad"}
        return tuple(INTERNAL_UNITS.get(s, extra.get(s, "")) for s in self.state_names)

    @property
    def state_display_units(self) -> tuple[str, ...]:
        """Units people see for the states (deg, deg/s, m/s)."""
        extra = {"r_washout": "deg/s", "delta_r_act": "deg"}
        return tuple(display_unit(s) or extra.get(s, "") for s in self.state_names)

    @property
    def control_units(self) -> tuple[str, ...]:
        return tuple(INTERNAL_UNITS[c] for c in CONTROL_NAMES)

    @property
    def control_limits(self) -> dict:
        """Travel of the deflections (rad), for reporting and case checks; f itself never clamps."""
        return {"delta_stab": self.stabilator_travel, "delta_tv": (-self.nozzle_travel, self.nozzle_travel)}

    def controls(self, values: dict | None = None) -> np.ndarray:
        """Control vector (internal units) from a name -> value mapping; missing ones take defaults."""
        u = np.array([0.0, 0.0, 0.0, self.default_thrust, 0.0])
        for k, v in (values or {}).items():
            if k not in CONTROL_NAMES:
                raise DataError(f"unknown control (known: {', '.join(CONTROL_NAMES)})", key=f"controls.{k}")
            u[CONTROL_NAMES.index(k)] = float(v)
        return u

    def default_state(self, alpha: float = 5.0 * DEG, u=None) -> np.ndarray:
        """A wings-level state at alpha: rates 0, beta 0, V and theta from the fixed values (theta = alpha if free)."""
        vals = {"p": 0.0, "q": 0.0, "r": 0.0, "alpha": alpha, "beta": 0.0, "V": self._fixed_all["V"],
                "phi": 0.0, "theta": alpha, "r_washout": 0.0,
                "delta_r_act": 0.0 if u is None else float(np.asarray(u)[2])}
        return np.array([vals[s] for s in self.state_names])

    def mirror_state(self, x) -> np.ndarray:
        x = np.array(x, copy=True)
        for k, s in enumerate(self.state_names):
            if s in MIRROR_STATES:
                x[..., k] = -x[..., k]
        return x

    def mirror_controls(self, u) -> np.ndarray:
        u = np.array(u, copy=True)
        for k, s in enumerate(CONTROL_NAMES):
            if s in MIRROR_CONTROLS:
                u[..., k] = -u[..., k]
        return u

    @property
    def state_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the valid region: alpha and beta within the tables, V > 0; inf elsewhere."""
        lo = np.full(self.n, -np.inf)
        hi = np.full(self.n, np.inf)
        names = self.state_names
        lo[names.index("alpha")], hi[names.index("alpha")] = self.aero.alpha_range
        lo[names.index("beta")], hi[names.index("beta")] = self.aero.beta_range
        if "V" in names:
            lo[names.index("V")] = 0.0
        return lo, hi

    def check_range(self, x) -> None:
        """Raise `OutOfTableRange(variable, value, lo, hi)` if any alpha or beta in x leaves the tables."""
        x = np.real(np.asarray(x))
        for name, (lo, hi) in (("alpha", self.aero.alpha_range), ("beta", self.aero.beta_range)):
            v = x[..., self.state_names.index(name)]
            bad = ~((v >= lo) & (v <= hi))
            if np.any(bad):
                raise OutOfTableRange(name, np.ravel(v[bad])[0], lo, hi)

    # ----------------------------------------------------------------- trim
    def trim(self, u, x_guess=None, tol: float = 1e-10, max_iter: int = 50, search: bool = False) -> np.ndarray:
        """Equilibrium f(x, u) = 0 near x_guess by damped Newton on the exact Jacobian; raises `TrimError`.

        `search=True`: when x_guess fails, also try wings-level starts across the low-alpha range and keep
        the converged one nearest the guess's alpha (`trim.trim_search`); the error then says what was
        tried, the closest residual and what is likely infeasible."""
        u = np.asarray(u, dtype=float)
        x0 = self.default_state(u=u) if x_guess is None else np.asarray(x_guess, dtype=float)
        if x0.shape != (self.n,):
            raise ValueError(f"x_guess has shape {x0.shape}; order {self.order} needs ({self.n},)")
        if search:
            return _trim.trim_search(self, u, x0, tol=tol, max_iter=max_iter)
        return _trim.newton(lambda z: self.f(z, u), x0, names=self.state_names, tol=tol,
                            max_iter=max_iter, what=f"trim (order {self.order})")

    def trim_symmetric(self, alpha: float, u=None, unknown: str = "delta_stab", guess: dict | None = None):
        """Symmetric equilibrium at alpha (rad), solving for q, V, theta (as present) and `unknown`; -> (x, u)."""
        return _trim.trim_symmetric(self, alpha, self.controls() if u is None else u, unknown=unknown,
                                    guess=guess)

    def trim_condition(self, u=None, *, V: float | None = None, gamma: float | None = None,
                       theta: float | None = None, unknowns=("delta_stab", "thrust"), alpha_guess: float | None = None):
        """Wings-level steady flight at speed V, flight-path angle gamma or attitude theta (internal units),
        solving as many of `unknowns` as the condition leaves free; -> (x, u, solved controls)."""
        return _trim.trim_condition(self, self.controls() if u is None else u, V=V, gamma=gamma, theta=theta,
                                    unknowns=unknowns, alpha_guess=alpha_guess)

    def trim_turn(self, u=None, *, V: float | None = None, gamma: float | None = 0.0, turn_rate: float = 0.0,
                  unknowns=_trim.TURN_CONTROLS, coordination: str = "beta", alpha_guess: float | None = None):
        """Steady coordinated turn at speed V, flight-path angle gamma and turn rate psi-dot (internal units;
        turn_rate 0: wings-level), solving alpha, beta, phi, theta and as many of `unknowns` as the condition
        leaves free; coordination 'beta' (beta = 0) or 'ay' (zero lateral specific force); -> (x, u, solved)."""
        return _trim.trim_turn(self, self.controls() if u is None else u, V=V, gamma=gamma, turn_rate=turn_rate,
                               unknowns=unknowns, coordination=coordination, alpha_guess=alpha_guess)

    def trim_level(self, V: float, u=None, alpha_guess: float = 5.0 * DEG):
        """Level wings-level flight at V (theta = alpha), solving alpha, delta_stab, thrust; -> (x, u)."""
        return _trim.trim_level(self, V, self.controls() if u is None else u, alpha_guess=alpha_guess)

    # ----------------------------------------------------------------- continuation interface
    def as_system(self, free: str = "delta_stab", controls: dict | None = None, scale: float = 1.0):
        """`ODESystem` with par = the 5 controls (internal units); par[free] is multiplied by `scale` in f.

        meta: 'par0' (the control vector from `controls`, with the free entry divided by `scale`, so that
        scale * par0[free] is the given control value), 'free', 'free_index', 'scale', 'aircraft'.
        """
        if free not in CONTROL_NAMES:
            raise DataError(f"unknown control (known: {', '.join(CONTROL_NAMES)})", key="free_parameter.name",
                            value=free)
        scale = float(scale)
        if not (np.isfinite(scale) and scale != 0.0):
            raise DataError("must be a finite non-zero number", key="free_parameter.scale", value=scale)
        jf = CONTROL_NAMES.index(free)
        mult = np.ones(5)
        mult[jf] = scale
        par0 = self.controls(controls)
        par0[jf] /= scale

        def fs(x, par):
            return self.f(x, np.asarray(par) * mult)

        def jx(x, par):
            return self.jac_x(x, np.asarray(par, dtype=float) * mult)

        def jp(x, par):
            return self.jac_u(x, np.asarray(par, dtype=float) * mult) * mult

        def display(name, value):
            v = value * scale if name == free else value
            return float(to_display(name, v)), display_unit(name)

        system = AircraftSystem(
            fs, self.n, 5, display=display, jac_x=jx, jac_p=jp, state_names=self.state_names, par_names=CONTROL_NAMES,
            symmetry=(self.mirror_state, self.mirror_controls), state_bounds=self.state_bounds, batched=True,
            meta={"par0": par0, "free": free, "free_index": jf, "scale": scale, "aircraft": self,
                  # attitude angles: x and x + 2 pi are the same flight condition (used to deduplicate)
                  "periodic_states": {self.state_names.index(a): 2 * np.pi
                                      for a in ("phi", "theta") if a in self.state_names}})
        system._compiled_for = (fs, self, mult)
        return system

    def data_set_lines(self) -> list[str]:
        """Which data set is loaded: the shipped reconstruction, or the user's directory with the
        coefficients taken from the shipped set and the scaled tables listed."""
        t = self.aero.tables
        shipped = Path(t.source).resolve() == DATA_DIR.resolve()
        lines = []
        if shipped:
            lines.append("data set: the shipped F-4J data, a reconstruction of an F-4J-class data set, calibrated "
                         "to Lowenberg (1998); they are not the Mitchell, Johnston & Myers (1980) tables.")
        else:
            own = len(t.tables) - len(t.fallbacks)
            lines.append(f"data set: your tables in {t.source} ({own} of {len(t.tables)} coefficients)")
            if t.fallbacks:
                lines.append("  taken from the shipped F-4J reconstruction: " + ", ".join(t.fallbacks))
        two = [f"{n}(alpha, {t[n].var})" for n in t.tables_2d]
        if two:
            lines.append("  tables in two variables: " + ", ".join(two))
        if t.increments:
            lines.append("  increment tables: " + ", ".join(f"{n}(alpha, {v.var})" for n, v in t.increments.items()))
        if t.scale:
            lines.append("  scaled: " + ", ".join(f"{n} x {k:g}" for n, k in t.scale.items()))
        return lines

    def summary(self) -> str:
        P = self.params
        held = ", ".join(f"{k} = {v:.6g}" for k, v in self.fixed_states.items()) or "none"
        lines = [
            f"{self.name}: order {self.order}, states {', '.join(self.state_names)} (held: {held})",
            f"aerodynamic tables: {self.tables_source} ({self.aero.kind} interpolation)",
            *self.data_set_lines(),
            f"mass {P.mass:g} kg; Ixx {P.Ixx:g}, Iyy {P.Iyy:g}, Izz {P.Izz:g}, Ixz {P.Ixz:g} kg m^2; "
            f"S {P.S:g} m^2, b {P.b:g} m, c {P.c:g} m",
            f"altitude {self.altitude:.1f} m, ISA density {P.rho:.5f} kg/m^3; default thrust {self.default_thrust:g} N; "
            f"nozzle at x = {P.nozzle_x:g} m, z = {P.nozzle_z:g} m",
        ]
        if self.sas is not None:
            s = self.sas
            lines.append(f"SAS: yaw-rate washout to rudder, gain {s.yaw_rate_gain:g} s, washout {s.washout_tau:g} s, "
                         f"actuator {s.actuator_tau:g} s")
        return "\n".join(lines)


TrimError = _trim.TrimError

class AircraftSystem(ODESystem):
    """`ODESystem` of `Aircraft.as_system`: the fused Jacobian [f_x f_p[:, cols]] is one compiled call (same
    numbers as the batched complex step of the base class; that one is used on the numpy backend or if f is
    replaced)."""

    _compiled_for = None

    def dfdxp(self, x, par, cols):
        tag = self._compiled_for
        if tag is not None and tag[0] is self.f:
            ac, mult = tag[1], tag[2]
            fm = ac.compiled()
            if fm is not None:
                cols = list(cols)
                par = np.asarray(par, dtype=float)
                idx = fm.cols_xp(cols)
                out = fm.jac(x, par * mult, idx, fm.scale_xp(mult, cols))
                if out is not None:
                    return out
        return super().dfdxp(x, par, cols)

    def f_jac_batch(self, X, par, free: int):
        """f (M, n), f_x (M, n, n) and f_par[:, free] (M, n) at the states X (M, n): one compiled call (f and
        the complex-step columns together) where the compiled path applies, else `f` and `dfdxp`."""
        X = np.asarray(X, dtype=float)
        par = np.asarray(par, dtype=float)
        tag = self._compiled_for
        if tag is not None and tag[0] is self.f and X.ndim == 2:
            ac, mult = tag[1], tag[2]
            fm = ac.compiled()
            if fm is not None:
                out = fm.f_jac(X, par * mult, fm.cols_xp([free]), fm.scale_xp(mult, [free]))
                if out is not None:
                    F, J = out
                    return F, np.ascontiguousarray(J[:, :, :self.n]), np.ascontiguousarray(J[:, :, self.n])
        F = np.asarray(self.f(X, par), dtype=float)
        J = np.asarray(self.dfdxp(X, par, [free]))
        return F, np.ascontiguousarray(J[:, :, :self.n]), np.ascontiguousarray(J[:, :, self.n])

    def point_functions(self, par0, ifree: int):
        """(G, jac) of y = (x, par[ifree]) as single compiled calls (`compiled_model.CompiledModel.point_functions`:
        None where alpha/beta leave the tables), or None when the compiled path does not apply."""
        tag = self._compiled_for
        if tag is None or tag[0] is not self.f:
            return None
        fm = tag[1].compiled()
        return None if fm is None else fm.point_functions(par0, ifree, tag[2])
