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
from f4bif.aircraft.atmosphere import atmosphere
from f4bif.aircraft.definition import STATES, Definition
from f4bif.aircraft.engine import Engine
from f4bif.continuation.system import ODESystem, complex_step_jacobian
from f4bif.errors import DataError

REDUCED = ("V", "alpha", "beta", "phi", "theta", "p", "q", "r")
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
        self.compiled, self.compiled_note = _compiled.build(self) if compiled else (None, "off")

    # ---------------------------------------------------------------- inputs
    def orders(self) -> tuple[int, ...]:
        return ORDERS if self.engine.has_lag else (12,)

    def state_names(self, order: int = 13) -> tuple[str, ...]:
        return STATES if order == 13 else STATES[:12]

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

    def coefficients(self, env: dict) -> dict:
        """The six body-axis coefficients about the c.g. (after the moment transfer)."""
        out = {}
        for cname, terms in self.d.coefficients.items():
            total = 0.0
            for t in terms:
                total = total + self._term(t, env)
            out[cname] = total
        if self.d.force_axes == "stability":
            ca, sa = np.cos(env["alpha"]), np.sin(env["alpha"])
            CL, CD = out.pop("CL"), out.pop("CD")
            out["CX"] = -CD * ca + CL * sa
            out["CZ"] = -CD * sa - CL * ca
        dx = self.d.cg_reference - env[self.d.cg_parameter]
        out["Cm"] = out["Cm"] + out["CZ"] * dx
        out["Cn"] = out["Cn"] - out["CY"] * dx * self.d.cbar / self.d.b
        return out

    def environment(self, x, controls: dict, params: dict) -> dict:
        """Every variable a build-up may name, at state `x` (12 or 13 states, SI)."""
        d = self.d
        env = dict(zip(STATES, x))
        if len(x) == 12:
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
        for dv in d.derived.values():
            total = sum(self._term(t, env) for t in dv.terms) * dv.to_si
            lo, hi = dv.limit
            if lo is not None and _re(total) < lo:
                total = lo + 0.0 * total
            elif hi is not None and _re(total) > hi:
                total = hi + 0.0 * total
            env[dv.name] = total
        return env

    # ---------------------------------------------------------------- equations of motion
    def rhs(self, x, controls: dict, params: dict | None = None):
        """State derivative (same length as `x`: 13, or 12 with the power held at its commanded value)."""
        if self.compiled is not None:
            xd = self.compiled.rhs(x, controls, params)
            if xd is not None:
                return xd
        return self.rhs_python(x, controls, params)

    def rhs_python(self, x, controls: dict, params: dict | None = None):
        """`rhs` in Python (the reference of the compiled kernel; it raises the errors of bad input)."""
        d = self.d
        params = self.params(params) if params is None or set(params) != set(d.parameters) else params
        x = list(x)
        order = len(x)
        if order not in (12, 13):
            raise ValueError("a state vector has 12 or 13 entries")
        env = self.environment(x, controls, params)
        C = self.coefficients(env)
        V, alpha, beta = env["V"], env["alpha"], env["beta"]
        phi, theta, psi = env["phi"], env["theta"], env["psi"]
        p, q, r = env["p"], env["q"], env["r"]
        qS = env["qbar"] * d.S
        T = self.engine.thrust(env["power"], env["h"], env["mach"], controls)
        m, g = d.mass, d.g
        ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
        cph, sph, cth, sth = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
        cps, sps = np.cos(psi), np.sin(psi)
        u, v, w = V * ca * cb, V * sb, V * sa * cb
        rm = 1.0 / m if self.rounded is None else self.rounded["inverse_mass"]
        udot = r * v - q * w - g * sth + (qS * C["CX"] + T) * rm
        vdot = p * w - r * u + g * cth * sph + qS * C["CY"] * rm
        wdot = q * u - p * v + g * cth * cph + qS * C["CZ"] * rm
        Vdot = (u * udot + v * vdot + w * wdot) / V
        uw2 = u * u + w * w
        alphadot = (u * wdot - w * udot) / uw2
        betadot = (V * vdot - v * Vdot) * cb / uw2
        phidot = p + (sth / cth) * (q * sph + r * cph)
        thetadot = q * cph - r * sph
        psidot = (q * sph + r * cph) / cth
        L = qS * d.b * C["Cl"]
        M = qS * d.cbar * C["Cm"]
        N = qS * d.b * C["Cn"]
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
        out = [Vdot, alphadot, betadot, phidot, thetadot, psidot, pdot, qdot, rdot, ndot, edot, hdot]
        if order == 13:
            out.append(self.engine.power_rate(env["power"], controls[self.engine.control])
                       if self.engine.has_lag else 0.0 * V)
        return np.array(out)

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
                  h: float | None = None, order: int | None = None) -> ODESystem:
        """`ODESystem` over the reduced states (V, alpha, beta, phi, theta, p, q, r, and power when the
        engine has a lag and `order` is 13) with par = [free] (a control or a parameter, SI); psi, north and
        east drop out and the altitude is held at `h`. f accepts complex x and par (exact Jacobians)."""
        order = order or max(self.orders())
        if order not in self.orders():
            raise DataError(f"order must be one of {self.orders()}", key="order", value=order)
        base_c = self.controls(controls)
        base_p = self.params(params)
        if free not in base_c and free not in base_p:
            raise DataError(f"free parameter must be a control or a parameter "
                            f"({', '.join(list(base_c) + list(base_p))})", key="free", value=free)
        h = self.d.condition["h"] if h is None else h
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
