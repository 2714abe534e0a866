"""The flat-earth rigid-body flight model of an aircraft definition: the 13-state right-hand side
(V, alpha, beta, phi, theta, psi, p, q, r, north, east, h, power), the aerodynamic build-up, trims of
wings-level flight and of coordinated turns, and the reduced `ODESystem` for continuation.

Every function accepts complex states, controls and parameters (branches on real parts only), so
complex-step Jacobians are exact to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from f4bif.aircraft import compiled as _compiled
from f4bif.aircraft import quantity as qty
from f4bif.aircraft.atmosphere import atmosphere
from f4bif.aircraft.definition import (
    ALPHADOT,
    FORCES,
    MIRROR,
    STATE_DIMS,
    STATES,
    Definition,
)
from f4bif.aircraft.engine import Engine
from f4bif.continuation.system import ODESystem, complex_step_jacobian
from f4bif.errors import DataError

REDUCED = ("V", "alpha", "beta", "phi", "theta", "p", "q", "r")
DEG = np.pi / 180.0
ORDERS = (12, 13)


def _re(x) -> float:
    return float(np.real(x))


def _abs(x):
    return x if _re(x) >= 0 else -x


def _sign(x) -> float:
    """+1 for x >= 0, -1 below: sign(x) * T(abs(x)) is the odd extension of T with the right derivative at
    x = 0 under the complex step (abs keeps the imaginary part there)."""
    return 1.0 if _re(x) >= 0 else -1.0


class TrimError(DataError):
    """No trim found from the starting guesses."""


@dataclass
class TrimResult:
    states: dict          # the 13 states (SI, rad)
    controls: dict        # SI (rad, N, throttle 0..1)
    residual: dict        # the 13 derivatives at the trim (SI)
    iterations: int
    notes: list


class FlightModel:
    """Right-hand side and trims of one `Definition`."""

    def __init__(self, d: Definition, constants: str = "exact", compiled: bool = True):
        """`constants`: 'exact' (inertia and mass as given) or 'rounded' (the definition's
        `rounded_constants`, as a published reference implementation uses them). `compiled`: evaluate
        through the numba kernel of `aircraft.compiled` where it supports the definition (`compiled_note`
        says whether it does); the Python path `rhs_python` otherwise and wherever the kernel defers."""
        if constants not in ("exact", "rounded"):
            raise DataError("constants must be exact or rounded", key="constants", value=constants)
        if constants == "rounded" and d.rounded is None:
            raise DataError("this definition has no rounded_constants", file=d.yaml_file, key="rounded_constants")
        self.rounded = d.rounded if constants == "rounded" else None
        self.constants = constants
        self.d = d
        self.engine = Engine(d)
        self.atm, self.h_range = atmosphere(d.atmosphere, file=d.yaml_file)
        I = d.inertia
        self.Ixx, self.Iyy, self.Izz, self.Ixz = I["Ixx"], I["Iyy"], I["Izz"], I["Ixz"]
        self.gam = self.Ixx * self.Izz - self.Ixz ** 2
        self.control_names = tuple(d.controls)
        self.roles = {c.role: c.name for c in d.controls.values() if c.role}
        self._axes = {}
        for name, t in d.tables.items():
            self._axes[name] = [(v[4:-1], True) if v.startswith("abs(") else (v, False) for v in t.variables]
        # The build-up as data: force coefficients split into the terms free of alpha-dot and those linear in
        # it (evaluated per rad/s of alpha-dot), then the moment coefficients (alpha-dot known by then).
        def has_ad(t):
            return any(m.var in ALPHADOT for m in t.times)
        self.force_terms = {c: ([t for t in ts if not has_ad(t)], [t for t in ts if has_ad(t)])
                            for c, ts in d.coefficients.items() if c in FORCES}
        self.moment_terms = {c: ts for c, ts in d.coefficients.items() if c not in FORCES}
        self.alphadot_forces = any(b for _, b in self.force_terms.values())
        e = d.engine
        self.vectored = e.deflection is not None
        self.thrust_moment = e.deflection is not None or e.nozzle_x != 0.0 or e.nozzle_z != 0.0
        self.compiled, self.compiled_note = _compiled.build(self) if compiled else (None, "off")

    # ---------------------------------------------------------------- inputs
    def orders(self) -> tuple[int, ...]:
        """The declared orders (`orders:` of the definition), then 12 (and 13 with a power lag)."""
        return tuple(sorted(self.d.orders)) + (ORDERS if self.engine.has_lag else (12,))

    def state_names(self, order: int = 13) -> tuple[str, ...]:
        if order in self.d.orders:
            return self.d.orders[order].states
        return STATES if order == 13 else STATES[:12]

    def held_values(self, order: int, h: float | None = None, held: dict | None = None) -> dict:
        """Values (SI) of the states a declared order does not carry: psi, north, east = 0, h the definition's
        altitude (or `h`), the order's `held` values, overridden by `held`."""
        out = {"psi": 0.0, "north": 0.0, "east": 0.0, "h": self.d.condition["h"] if h is None else h}
        if order in self.d.orders:
            out.update(self.d.orders[order].held)
        for k, v in (held or {}).items():
            if k not in out:
                raise DataError(f"not a held state of order {order} (held: {', '.join(out)})", key=k, value=v)
            out[k] = v
        return out

    def initial_extra(self, name: str, controls: dict):
        """Starting value (SI) of a declared extra state: its `initial`, or the control it replaces."""
        s = self.d.states[name]
        return controls[s.replaces] if s.initial is None else s.initial

    def mirror_names(self) -> frozenset:
        """States and controls whose sign flips under the mirror image: beta, phi, psi, p, r, east, the extra
        states declared `mirror: true`, and the roll and yaw controls."""
        return frozenset(MIRROR) | {n for n, s in self.d.states.items() if s.mirror} | \
            {c.name for c in self.d.controls.values() if c.role in ("roll", "yaw")}

    def display(self, name: str, value: float) -> tuple[float, str]:
        """A state, control or parameter value (SI) as people read it: angles in deg, angular rates in deg/s,
        a control in its own unit, an extra state in its declared unit, others in SI."""
        d = self.d
        if name in d.controls:
            c = d.controls[name]
            return value / c.to_si, "" if c.unit == "1" else c.unit
        if name in d.states:
            return value / d.states[name].to_si, d.states[name].unit
        dim = STATE_DIMS.get(name)
        if dim == qty.ANGLE:
            return value / DEG, "deg"
        if dim == qty.RATE:
            return value / DEG, "deg/s"
        return value, {qty.SPEED: "m/s", qty.LENGTH: "m"}.get(dim, "")

    def table_range(self, variable: str) -> tuple[float, float]:
        """The range of `variable` (SI) common to every table with it (or abs() of it) as an axis."""
        lo, hi = -np.inf, np.inf
        for t in self.d.tables.values():
            for var, ax, ext in zip(t.variables, t.axes, t.extrapolate):
                if var == variable:
                    if ext not in ("linear", "below"):
                        lo = max(lo, ax[0])
                    if ext not in ("linear", "above"):
                        hi = min(hi, ax[-1])
                elif var == f"abs({variable})" and ext not in ("linear", "above"):
                    lo, hi = max(lo, -ax[-1]), min(hi, ax[-1])
        return lo, hi

    def controls(self, values: dict | None = None) -> dict:
        """All controls (SI): defaults, overridden by `values`; unknown names raise `DataError`."""
        out = {n: c.default for n, c in self.d.controls.items()}
        for k, v in (values or {}).items():
            if k not in out:
                raise DataError(f"unknown control (controls: {', '.join(out)})", key=k, value=v)
            out[k] = v
        return out

    def params(self, values: dict | None = None) -> dict:
        out = dict(self.d.parameters)
        for k, v in (values or {}).items():
            if k not in out:
                raise DataError(f"unknown parameter (parameters: {', '.join(out)})", key=k, value=v)
            out[k] = v
        return out

    # ---------------------------------------------------------------- build-up
    def _lookup(self, name: str, env: dict, at: dict):
        args = []
        for var, absolute in self._axes[name]:
            v = at[var] if var in at else env[var]
            args.append(_abs(v) if absolute else v)
        return self.d.tables[name](*args)

    def _term(self, t, env: dict):
        """constant x table x multipliers of one term of the build-up (or of a derived variable)."""
        if t.when is not None:
            if _re(env[t.when]) == 0:
                return 0.0
            if t.table in self.d.switches:
                raise DataError(f"switched on by {t.when} = {_re(env[t.when]):g}, but the table file is missing",
                                file=self.d.switches[t.table], key=t.key, value=t.table)
        val = t.constant
        if t.table is not None:
            val = val * self._lookup(t.table, env, t.at)
        for m in t.times:
            if m.func is None:
                val = val * (env[m.var] * m.scale)
            elif m.func == "ratio":
                val = val * (env[m.var] / env[m.den])
            elif m.func == "sign":
                val = val * _sign(env[m.var])
            elif m.func == "abs":
                val = val * _abs(env[m.var])
            else:
                val = val * self._lookup(m.var, env, t.at)
        return val

    def _sum(self, terms, env: dict):
        total = 0.0
        for t in terms:
            if t.when is not None and _re(env[t.when]) == 0:
                continue
            total = total + self._term(t, env)
        return total

    def _body(self, out: dict, env: dict) -> dict:
        """Force coefficients of the definition's axes as body-axis CX, CY, CZ."""
        axes = self.d.force_axes
        if axes == "body":
            return out
        ca, sa = np.cos(env["alpha"]), np.sin(env["alpha"])
        CL, CD = out.pop("CL"), out.pop("CD")
        if axes == "stability":
            out["CX"] = -CD * ca + CL * sa
            out["CZ"] = -CD * sa - CL * ca
        else:   # wind: drag along -x wind (the airspeed), lift along -z wind, CY along body y
            cb, sb = np.cos(env["beta"]), np.sin(env["beta"])
            out["CX"] = -CD * ca * cb + CL * sa
            out["CY"] = out["CY"] - CD * sb
            out["CZ"] = -CD * sa * cb - CL * ca
        return out

    def force_coefficients(self, env: dict) -> tuple[dict, dict | None]:
        """Body-axis CX, CY, CZ without their alpha-dot terms, and (or None) the alpha-dot terms per rad/s
        of alpha-dot (force coefficients are linear in alpha-dot)."""
        a = self._body({c: self._sum(ts[0], env) for c, ts in self.force_terms.items()}, env)
        if not self.alphadot_forces:
            return a, None
        e1 = dict(env, alphadot=1.0, alphadot_hat=self.d.cbar / (2 * env["V"]))
        return a, self._body({c: self._sum(ts[1], e1) for c, ts in self.force_terms.items()}, env)

    def moment_coefficients(self, env: dict, forces: dict) -> dict:
        """Cl, Cm, Cn about the c.g. parameter (moment transfer with the complete CZ and CY)."""
        out = {c: self._sum(ts, env) for c, ts in self.moment_terms.items()}
        dx = self.d.cg_reference - env[self.d.cg_parameter]
        out["Cm"] = out["Cm"] + forces["CZ"] * dx
        out["Cn"] = out["Cn"] - forces["CY"] * dx * self.d.cbar / self.d.b
        return out

    def coefficients(self, env: dict, alphadot=0.0) -> dict:
        """The six body-axis coefficients about the c.g. (after the moment transfer) at the given alpha-dot
        (rad/s; the equations of motion use the alpha-dot of the alpha equation)."""
        env = dict(env, alphadot=alphadot, alphadot_hat=alphadot * self.d.cbar / (2 * env["V"]))
        a, b = self.force_coefficients(env)
        if b is not None:
            a = {k: a[k] + b[k] * alphadot for k in a}
        out = dict(a)
        out.update(self.moment_coefficients(env, a))
        return out

    def environment(self, x, controls: dict, params: dict, extras=()) -> dict:
        """Every variable a build-up may name (alpha-dot aside), at state `x` (12 or 13 states, or a mapping
        state name -> value that may hold the declared extra states `extras`; SI)."""
        return self._environment(x, controls, params, extras)[0]

    def _environment(self, x, controls: dict, params: dict, extras=()) -> tuple[dict, dict]:
        """(variables, inputs of the extra states `extras`)."""
        d = self.d
        env = dict(x) if isinstance(x, dict) else dict(zip(STATES, x))
        if "power" not in env:
            env["power"] = (self.engine.commanded_power(controls[self.engine.control])
                            if self.engine.has_lag else 0.0)
        env.update(controls)
        env.update(params)
        V, h = env["V"], env["h"]
        lo, hi = self.h_range
        if (lo is not None and _re(h) < lo) or (hi is not None and _re(h) > hi):
            raise DataError(f"altitude {_re(h):.6g} m is outside the atmosphere {d.atmosphere!r} "
                            f"[{lo}, {hi}] m", file=d.yaml_file, key="atmosphere", value=_re(h))
        if _re(V) <= 0:
            raise DataError("airspeed must be positive", key="V", value=_re(V))
        rho, a, ps = self.atm(h)
        env["mach"] = V / a
        env["qbar"] = 0.5 * rho * V * V
        env["ps"] = ps
        env["phat"] = env["p"] * d.b / (2 * V)
        env["qhat"] = env["q"] * d.cbar / (2 * V)
        env["rhat"] = env["r"] * d.b / (2 * V)
        # the extra states' inputs see the pilot's controls; afterwards the states replace them
        inputs = {s: sum(self._term(t, env) for t in d.states[s].input) * d.states[s].to_si for s in extras}
        for s in extras:
            if d.states[s].replaces is not None:
                env[d.states[s].replaces] = env[s]
        for dv in d.derived.values():
            total = sum(self._term(t, env) for t in dv.terms) * dv.to_si
            lo, hi = dv.limit
            if lo is not None and _re(total) < lo:
                total = lo + 0.0 * total
            elif hi is not None and _re(total) > hi:
                total = hi + 0.0 * total
            env[dv.name] = total
        return env, inputs

    # ---------------------------------------------------------------- equations of motion
    def rhs(self, x, controls: dict, params: dict | None = None, order: int | None = None):
        """State derivative (same length as `x`): order 13, or 12 with the power held at its commanded value
        (told apart by the length when `order` is None), or a declared order (`state_names(order)`, the
        states it does not carry at `held_values(order)`). Through the compiled kernel where it applies."""
        if self.compiled is not None:
            if order in (None, 12, 13) and (order is None or order == len(x)):
                xd = self.compiled.rhs(x, controls, params)
            else:
                xd = self.compiled.rhs_order(order, x, controls, params) if order in self.d.orders else None
            if xd is not None:
                return xd
        return self.rhs_python(x, controls, params, order)

    def rhs_python(self, x, controls: dict, params: dict | None = None, order: int | None = None):
        """`rhs` in Python (the reference of the compiled kernel; it raises the errors of bad input)."""
        d = self.d
        params = self.params(params) if params is None or set(params) != set(d.parameters) else params
        x = list(x)
        if order is None:
            order = len(x)
            if order not in (12, 13):
                raise ValueError("a state vector has 12 or 13 entries (or give a declared order)")
        names = self.state_names(order)
        if order not in self.d.orders and order not in (12, 13):
            raise DataError(f"order must be one of {self.orders()}", key="order", value=order)
        if len(x) != len(names):
            raise ValueError(f"order {order} has {len(names)} states ({', '.join(names)}), not {len(x)}")
        if order in (12, 13):
            xd = self.derivatives(x, controls, params)
            return np.array(xd[:order])
        vals = self.held_values(order)
        vals.update(zip(names, x))
        extras = self._extras(names)
        return self._select(self.derivatives(vals, controls, params, extras), names, extras)

    def _extras(self, names) -> tuple:
        return tuple(n for n in names if n in self.d.states)

    @staticmethod
    def _select(xd: list, names, extras=()) -> np.ndarray:
        """The derivatives of `names` from `derivatives`' list (the 13 states, then `extras` in order)."""
        idx = {n: i for i, n in enumerate(STATES)}
        idx.update({n: 13 + k for k, n in enumerate(extras)})
        return np.array([xd[idx[n]] for n in names])

    def derivatives(self, x, controls: dict, params: dict, extras=()):
        """Derivatives (list) of the 13 states (power 0 without a lag), then of the declared extra states
        `extras` (their values in the mapping `x`): x' = (input - x)/tau."""
        d = self.d
        env, inputs = self._environment(x, controls, params, extras)
        V, alpha, beta = env["V"], env["alpha"], env["beta"]
        phi, theta, psi = env["phi"], env["theta"], env["psi"]
        p, q, r = env["p"], env["q"], env["r"]
        qS = env["qbar"] * d.S
        T = self.engine.thrust(env["power"], env["h"], env["mach"], env)
        m, g = d.mass, d.g
        ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
        cph, sph, cth, sth = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
        cps, sps = np.cos(psi), np.sin(psi)
        u, v, w = V * ca * cb, V * sb, V * sa * cb
        rm = 1.0 / m if self.rounded is None else self.rounded["inverse_mass"]
        F, Fad = self.force_coefficients(env)
        if self.vectored:
            dtv = env[d.engine.deflection]
            Tx, Tz = T * np.cos(dtv), T * np.sin(dtv)
            udot = r * v - q * w - g * sth + (qS * F["CX"] + Tx) * rm
            wdot = q * u - p * v + g * cth * cph + (qS * F["CZ"] + Tz) * rm
        else:
            Tx, Tz = T, 0.0
            udot = r * v - q * w - g * sth + (qS * F["CX"] + T) * rm
            wdot = q * u - p * v + g * cth * cph + qS * F["CZ"] * rm
        vdot = p * w - r * u + g * cth * sph + qS * F["CY"] * rm
        uw2 = u * u + w * w
        alphadot = (u * wdot - w * udot) / uw2
        if Fad is not None:
            # the alpha equation with the alpha-dot force terms: alphadot = alphadot0 + k alphadot, solved
            du, dv, dw = qS * Fad["CX"] * rm, qS * Fad["CY"] * rm, qS * Fad["CZ"] * rm
            alphadot = alphadot / (1.0 - (u * dw - w * du) / uw2)
            udot, vdot, wdot = udot + du * alphadot, vdot + dv * alphadot, wdot + dw * alphadot
            F = {k: F[k] + Fad[k] * alphadot for k in F}
        Vdot = (u * udot + v * vdot + w * wdot) / V
        betadot = (V * vdot - v * Vdot) * cb / uw2
        phidot = p + (sth / cth) * (q * sph + r * cph)
        thetadot = q * cph - r * sph
        psidot = (q * sph + r * cph) / cth
        env["alphadot"] = alphadot
        env["alphadot_hat"] = alphadot * d.cbar / (2 * V)
        C = self.moment_coefficients(env, F)
        L = qS * d.b * C["Cl"]
        M = qS * d.cbar * C["Cm"]
        N = qS * d.b * C["Cn"]
        if self.thrust_moment:
            # thrust (Tx, 0, Tz) acting at (x, 0, z) from the c.g.: pitching moment z Tx - x Tz
            M = M + d.engine.nozzle_z * Tx - d.engine.nozzle_x * Tz
        he = d.engine.angular_momentum
        Ix, Iy, Iz, Ixz, G = self.Ixx, self.Iyy, self.Izz, self.Ixz, self.gam
        # J w' = M - w x (J w + h_e), J = [[Ix, 0, -Ixz], [0, Iy, 0], [-Ixz, 0, Iz]], h_e = (he, 0, 0)
        Lp = L - (q * (Iz * r - Ixz * p) - r * Iy * q)
        Mp = M - (r * (Ix * p - Ixz * r + he) - p * (Iz * r - Ixz * p))
        Np = N - (p * Iy * q - q * (Ix * p - Ixz * r + he))
        if self.rounded is None:
            pdot = (Iz * Lp + Ixz * Np) / G
            qdot = Mp / Iy
            rdot = (Ixz * Lp + Ix * Np) / G
        else:
            c = self.rounded
            pdot = (c["c1"] * r + c["c2"] * p + c["c4"] * he) * q + c["c3"] * L + c["c4"] * N
            qdot = (c["c5"] * p - c["c7"] * he) * r + c["c6"] * (r * r - p * p) + c["c7"] * M
            rdot = (c["c8"] * p - c["c2"] * r + c["c9"] * he) * q + c["c4"] * L + c["c9"] * N
        ndot = u * cth * cps + v * (sph * sth * cps - cph * sps) + w * (cph * sth * cps + sph * sps)
        edot = u * cth * sps + v * (sph * sth * sps + cph * cps) + w * (cph * sth * sps - sph * cps)
        hdot = u * sth - v * sph * cth - w * cph * cth
        power_dot = (self.engine.power_rate(env["power"], controls[self.engine.control])
                     if self.engine.has_lag else 0.0 * V)
        out = [Vdot, alphadot, betadot, phidot, thetadot, psidot, pdot, qdot, rdot, ndot, edot, hdot, power_dot]
        if not extras:
            return out
        for s in extras:
            st = d.states[s]
            tau = params[st.tau_param] if st.tau_param is not None else st.tau
            out.append((inputs[s] - env[s]) / tau)
        return out

    # ---------------------------------------------------------------- trim
    def _turn_attitude(self, V, alpha, beta, gamma, turn_rate):
        g = self.d.g
        G = turn_rate * V / g
        if turn_rate == 0:
            phi = 0.0 * alpha
        else:
            a = 1 - G * np.tan(alpha) * np.sin(beta)
            b = np.sin(gamma) / np.cos(beta)
            c = 1 + G ** 2 * np.cos(beta) ** 2
            num = (a - b ** 2) + b * np.tan(alpha) * np.sqrt(c * (1 - b ** 2) + G ** 2 * np.sin(beta) ** 2)
            phi = np.arctan(G * np.cos(beta) / np.cos(alpha) * num / (a ** 2 - b ** 2 * (1 + c * np.tan(alpha) ** 2)))
        a = np.cos(alpha) * np.cos(beta)
        b = np.sin(phi) * np.sin(beta) + np.cos(phi) * np.sin(alpha) * np.cos(beta)
        sg = np.sin(gamma)
        theta = np.arctan((a * b + sg * np.sqrt(a ** 2 - sg ** 2 + b ** 2)) / (a ** 2 - sg ** 2))
        p = -turn_rate * np.sin(theta) + 0.0
        q = turn_rate * np.sin(phi) * np.cos(theta)
        r = turn_rate * np.cos(phi) * np.cos(theta)
        return phi, theta, p, q, r

    def _trim_state(self, z, V, h, gamma, turn_rate):
        alpha, beta = z[1], z[2]
        phi, theta, p, q, r = self._turn_attitude(V, alpha, beta, gamma, turn_rate)
        zero = 0.0 * alpha
        return [V + zero, alpha, beta, phi, theta, zero, p, q, r, zero, zero, h + zero]

    def _trim_controls(self, z, fixed: dict):
        c = dict(fixed)
        c[self.engine.control] = z[0]
        for i, role in enumerate(("pitch", "roll", "yaw")):
            c[self.roles[role]] = z[3 + i]
        return c

    def trim(self, V: float, h: float, gamma: float = 0.0, turn_rate: float = 0.0,
             params: dict | None = None, controls: dict | None = None, tol: float = 1e-11,
             max_iter: int = 60) -> TrimResult:
        """Steady wings-level flight (turn_rate = 0) or a coordinated turn at speed V (m/s), altitude h (m),
        flight-path angle gamma and turn rate (rad, rad/s). Unknowns: the engine control, alpha, beta and
        the pitch, roll and yaw controls; phi, theta and p, q, r follow from the turn and climb constraints.
        The power state is at its commanded value."""
        missing = [r for r in ("pitch", "roll", "yaw") if r not in self.roles]
        if missing:
            raise DataError(f"trimming needs controls with the roles {', '.join(missing)}",
                            file=self.d.yaml_file, key="controls")
        params = self.params(params)
        fixed = self.controls(controls)
        eng = self.d.controls[self.engine.control]

        def resid(z):
            x = self._trim_state(z, V, h, gamma, turn_rate)
            xd = self.rhs(x, self._trim_controls(z, fixed), params)
            return np.array([xd[0], xd[1], xd[2], xd[6], xd[7], xd[8]])

        weight = self.d.mass * self.d.g
        e0 = 0.2 if self.engine.has_lag else 0.2 * weight
        e0 = min(max(e0, eng.travel[0]), eng.travel[1])
        best = None
        for a0 in (5.0, 12.0, 25.0, 40.0, 2.0, 0.0, -5.0, 45.0):
            z = np.array([e0, np.radians(a0), 0.0, 0.0, 0.0, 0.0])
            try:
                z, it, res = self._newton(resid, z, tol, max_iter)
            except (DataError, np.linalg.LinAlgError, FloatingPointError):
                continue
            if best is None or res < best[2]:
                best = (z, it, res)
            if res < tol:
                break
        if best is None or best[2] >= tol:
            raise TrimError(f"no trim found at V = {V:.6g} m/s, h = {h:.6g} m "
                            f"(smallest residual {best[2]:.3g})" if best else
                            f"no trim found at V = {V:.6g} m/s, h = {h:.6g} m", key="trim")
        z, it, _ = best
        x = self._trim_state(z, V, h, gamma, turn_rate)
        c = self._trim_controls(z, fixed)
        x13 = list(x) + [self.engine.commanded_power(c[self.engine.control]) if self.engine.has_lag else 0.0]
        xd = self.rhs(x13, c, params)
        notes = []
        for n, val in c.items():
            lo, hi = self.d.controls[n].travel
            if not lo <= val <= hi:
                f = self.d.controls[n].to_si
                notes.append(f"{n} = {val / f:.6g} {self.d.controls[n].unit} is outside its travel "
                             f"[{lo / f:.6g}, {hi / f:.6g}]")
        return TrimResult(dict(zip(STATES, map(float, np.real(x13)))), {k: float(v) for k, v in c.items()},
                          dict(zip(STATES, map(float, xd))), it, notes)

    @staticmethod
    def _newton(fun, z, tol, max_iter):
        r = fun(z)
        nr = float(np.max(np.abs(r)))
        for it in range(1, max_iter + 1):
            if nr < tol:
                return z, it - 1, nr
            J = complex_step_jacobian(fun, z)
            step = np.linalg.solve(J, -r)
            lam = 1.0
            while lam > 1e-4:
                zn = z + lam * step
                try:
                    rn = fun(zn)
                    nn = float(np.max(np.abs(rn)))
                except DataError:
                    nn = np.inf
                if np.isfinite(nn) and nn < nr:
                    break
                lam *= 0.5
            else:
                return z, it, nr
            z, r, nr = zn, rn, nn
        return z, max_iter, nr

    # ---------------------------------------------------------------- continuation
    def as_system(self, free: str, controls: dict | None = None, params: dict | None = None,
                  h: float | None = None, order: int | None = None, held: dict | None = None) -> ODESystem:
        """`ODESystem` over the reduced states (V, alpha, beta, phi, theta, p, q, r, and power when the
        engine has a lag and `order` is 13) with par = [free] (a control or a parameter, SI); psi, north and
        east drop out and the altitude is held at `h`. f accepts complex x and par (exact Jacobians).
        A declared order gives its own state vector, the states it holds at `held_values(order, h, held)`,
        with the mirror symmetry and the tables' alpha and beta range as state bounds."""
        order = order or max(self.orders())
        if order not in self.orders():
            raise DataError(f"order must be one of {self.orders()}", key="order", value=order)
        base_c = self.controls(controls)
        base_p = self.params(params)
        if free not in base_c and free not in base_p:
            raise DataError(f"free parameter must be a control or a parameter "
                            f"({', '.join(list(base_c) + list(base_p))})", key="free", value=free)
        h = self.d.condition["h"] if h is None else h
        if order in self.d.orders:
            return self._declared_system(order, free, base_c, base_p, h, held)
        names = REDUCED + (("power",) if order == 13 else ())
        idx = [STATES.index(n) for n in names]

        def f(x, par):
            c, pr = dict(base_c), dict(base_p)
            (c if free in c else pr)[free] = par[0]
            full = [0.0] * order
            for i, j in enumerate(idx):
                full[j] = x[i]
            full[STATES.index("h")] = h + 0.0 * x[0]
            xd = self.rhs(full, c, pr)
            return np.array([xd[j] for j in idx])

        fast = self.compiled.system(idx, order, free, base_c, base_p, h, f) if self.compiled else None
        f, jac_x, jac_p = fast if fast is not None else (f, None, None)
        return ODESystem(f=f, n=len(names), npar=1, state_names=names, par_names=(free,), jac_x=jac_x,
                         jac_p=jac_p, meta={"aircraft": self.d.name, "h": h, "order": order})

    def _declared_system(self, order: int, free: str, base_c: dict, base_p: dict, h: float,
                         held: dict | None) -> ODESystem:
        names = self.state_names(order)
        extras = self._extras(names)
        vals0 = self.held_values(order, h, held)

        def f(x, par):
            c, pr = dict(base_c), dict(base_p)
            (c if free in c else pr)[free] = par[0]
            vals = dict(vals0)
            vals.update(zip(names, x))
            return self._select(self.derivatives(vals, c, pr, extras), names, extras)

        fast = self.compiled.declared_system(order, free, base_c, base_p, vals0, f) if self.compiled else None
        f, jac_x, jac_p = fast if fast is not None else (f, None, None)
        mirror = self.mirror_names()
        flips = np.array([-1.0 if n in mirror else 1.0 for n in names])
        pflip = -1.0 if free in mirror else 1.0
        lo = np.full(len(names), -np.inf)
        hi = np.full(len(names), np.inf)
        for v in ("alpha", "beta"):
            if v in names:
                lo[names.index(v)], hi[names.index(v)] = self.table_range(v)
        if "V" in names:
            lo[names.index("V")] = 0.0
        return ODESystem(f=f, n=len(names), npar=1, state_names=names, par_names=(free,), jac_x=jac_x, jac_p=jac_p,
                         symmetry=(lambda x: np.asarray(x) * flips, lambda p: np.asarray(p) * pflip),
                         state_bounds=(lo, hi), display=self.display,
                         meta={"aircraft": self.d.name, "h": h, "order": order, "held": vals0,
                               "par0": [base_c[free] if free in base_c else base_p[free]],
                               "periodic_states": {names.index(a): 2 * np.pi for a in ("phi", "theta")
                                                   if a in names}})

    def trim_system(self, h: float, gamma: float = 0.0, params: dict | None = None,
                    controls: dict | None = None) -> ODESystem:
        """The wings-level trim equations as an `ODESystem` for continuation in the airspeed: unknowns
        z = (engine control, alpha, beta, pitch, roll and yaw controls), par = [V] (m/s), f(z, V) = the
        derivatives of V, alpha, beta, p, q, r at the trim state of `trim` (power at its commanded value).
        Its equilibria are trims; their stability is that of `as_system` at the trimmed controls."""
        params = self.params(params)
        fixed = self.controls(controls)
        names = (self.engine.control, "alpha", "beta", self.roles["pitch"], self.roles["roll"], self.roles["yaw"])

        def f(z, par):
            V = par[0]
            x = self._trim_state(z, V, h, gamma, 0.0)
            xd = self.rhs(x, self._trim_controls(z, fixed), params)
            return np.array([xd[0], xd[1], xd[2], xd[6], xd[7], xd[8]])

        return ODESystem(f=f, n=6, npar=1, state_names=names, par_names=("V",),
                         meta={"aircraft": self.d.name, "h": h, "gamma": gamma})

    def trim_point(self, z, V: float, h: float, gamma: float = 0.0, controls: dict | None = None):
        """(13 states, controls) of a point z of `trim_system` at airspeed V (SI)."""
        c = self._trim_controls(z, self.controls(controls))
        x = self._trim_state(z, V, h, gamma, 0.0)
        power = self.engine.commanded_power(c[self.engine.control]) if self.engine.has_lag else 0.0
        return np.array([float(np.real(v)) for v in x] + [float(power)]), c
