"""Trim: damped Newton on exact (complex-step) Jacobians, for general and symmetric equilibria."""

from __future__ import annotations

import numpy as np

from f4bif.errors import DataError, TrimError  # noqa: F401  (TrimError re-exported)
from f4bif.facts import CONTROL_NAMES
from f4bif.units import display_unit, to_display

from .interp import OutOfTableRange

H = 1e-30   # complex step


def batched_jacobian(fun, z: np.ndarray) -> np.ndarray:
    """d fun/d z at real z (m,) by the complex step, all columns in one batched call of fun."""
    z = np.asarray(z, dtype=float)
    zz = z[None, :] + 1j * H * np.eye(z.size)
    return (np.imag(fun(zz)) / H).T


def newton(fun, z0, *, names=None, tol: float = 1e-10, max_iter: int = 50, what: str = "trim") -> np.ndarray:
    """Solve fun(z) = 0 (fun vectorised over a leading batch axis, complex-safe) from z0.

    Damped Newton: the full step is halved until the residual max-norm decreases (or a step leaving the
    table range is avoided). Converged when max|fun| <= tol. Raises `TrimError` otherwise.
    """
    z = np.asarray(z0, dtype=float).copy()
    names = list(names) if names is not None else [f"z{i}" for i in range(z.size)]
    try:
        res = np.real(fun(z[None, :])[0])
    except OutOfTableRange as e:
        raise TrimError(f"{what}: the starting guess is outside the tables ({e})") from e
    norm = np.max(np.abs(res))
    for it in range(max_iter):
        if norm <= tol:
            return z
        J = batched_jacobian(fun, z)
        try:
            step = np.linalg.solve(J, -res)
        except np.linalg.LinAlgError:
            raise TrimError(f"{what}: singular Jacobian at iteration {it} "
                            f"({_fmt(names, z)}); try another guess", norm, z) from None
        lam = 1.0
        while lam > 1e-6:
            trial = z + lam * step
            try:
                r_t = np.real(fun(trial[None, :])[0])
            except OutOfTableRange:
                lam *= 0.5
                continue
            n_t = np.max(np.abs(r_t))
            if np.isfinite(n_t) and n_t < norm:
                break
            lam *= 0.5
        else:
            raise TrimError(f"{what}: Newton stalled at iteration {it}, residual max|f| = {norm:.3e} "
                            f"({_fmt(names, z)}); try another guess", norm, z)
        z, res, norm = trial, r_t, n_t
    if norm <= tol:
        return z
    raise TrimError(f"{what}: no convergence in {max_iter} iterations, residual max|f| = {norm:.3e} "
                    f"({_fmt(names, z)})", norm, z)


def _fmt(names, z) -> str:
    return ", ".join(f"{n} = {to_display(n, v):.5g} {display_unit(n)}".rstrip() for n, v in zip(names, z))


LONGITUDINAL = ("q", "alpha", "V", "theta")


def trim_symmetric(ac, alpha: float, u, *, unknown: str = "delta_stab", guess: dict | None = None,
                   tol: float = 1e-10):
    """Symmetric equilibrium at a given alpha: solve for the free longitudinal states and one control.

    p = r = beta = phi = 0 (and the SAS states at rest); delta_a and delta_r are taken from u and should
    be 0 for a true symmetric solution. Unknowns: q, and V, theta where the order has them, plus `unknown`
    (a control name). Equations: q-dot, alpha-dot and V-dot, theta-dot where present. Returns (x, u).
    """
    u = np.asarray(u, dtype=float).copy()
    if unknown not in CONTROL_NAMES:
        raise ValueError(f"unknown control {unknown!r}; have {list(CONTROL_NAMES)}")
    j = CONTROL_NAMES.index(unknown)
    names = ac.state_names
    lon = [s for s in LONGITUDINAL if s in names and s != "alpha"]
    rows = [names.index(s) for s in LONGITUDINAL if s in names]
    x0 = symmetric_guess(ac, alpha, u)
    g = dict(guess or {})
    z0 = np.array([g.get(s, x0[names.index(s)]) for s in lon] + [g.get(unknown, u[j])], dtype=float)
    cols = [names.index(s) for s in lon]

    def residual(z):
        z = np.asarray(z)
        x = np.broadcast_to(x0.astype(z.dtype), z.shape[:-1] + x0.shape).copy()
        x[..., cols] = z[..., :-1]
        if "delta_r_act" in names:
            x[..., names.index("delta_r_act")] = u[2]
        uu = np.broadcast_to(u.astype(z.dtype), z.shape[:-1] + u.shape).copy()
        uu[..., j] = z[..., -1]
        return ac.f(x, uu)[..., rows]

    z = newton(residual, z0, names=lon + [unknown], tol=tol, what=f"symmetric trim at alpha = "
               f"{np.degrees(alpha):.4g} deg")
    x = x0.copy()
    x[cols] = z[:-1]
    u[j] = z[-1]
    if "theta" in names:  # theta enters through sin, cos, tan only: report it in (-180, 180] deg
        k = names.index("theta")
        x[k] = -((-x[k] + np.pi) % (2.0 * np.pi) - np.pi)
    if "V" in names and not x[names.index("V")] > 0:
        raise TrimError(f"symmetric trim at alpha = {np.degrees(alpha):.4g} deg converged to V = "
                        f"{x[names.index('V')]:.4g} m/s (not positive); give a guess for V")
    if "delta_r_act" in names:
        x[names.index("delta_r_act")] = u[2]
    return x, u


def symmetric_guess(ac, alpha: float, u) -> np.ndarray:
    """A wings-level state at alpha with V and theta from the force balance: lift = weight and
    thrust - drag = W sin(gamma) where V is a state; the flight-path angle from the normal-force balance
    at the held V otherwise (|theta - alpha| small when the lift exceeds the weight)."""
    u = np.asarray(u, dtype=float)
    names = ac.state_names
    x0 = ac.default_state(alpha=alpha, u=u)
    if "V" in names:  # lift = weight and thrust - drag = W sin(gamma) give the starting V and theta
        P = ac.params
        c = P.aero.coefficients(np.asarray(alpha, dtype=float), beta=0.0, delta_stab=u[0], phat=0.0, rhat=0.0)
        w = P.mass * P.g
        V0 = float(np.clip(np.sqrt(2.0 * w / (P.rho * P.S * max(float(c["CL_0"]), 0.1))), 30.0, 400.0))
        drag = 0.5 * P.rho * V0 ** 2 * P.S * float(c["CD_0"])
        x0[names.index("V")] = V0
        x0[names.index("theta")] = alpha + float(np.arcsin(np.clip((u[3] - drag) / w, -0.9, 0.9)))
    elif "theta" in names:  # V held: the flight-path angle from the normal-force balance at that V
        P = ac.params
        c = P.aero.coefficients(np.asarray(alpha, dtype=float), beta=0.0, delta_stab=u[0], phat=0.0, rhat=0.0)
        w = P.mass * P.g
        qs = 0.5 * P.rho * ac.fixed_states["V"] ** 2 * P.S
        cos_g = (qs * float(c["CL_0"]) + u[3] * np.sin(alpha - u[4])) / w
        sign = 1.0 if u[3] >= qs * float(c["CD_0"]) else -1.0
        x0[names.index("theta")] = alpha + sign * float(np.arccos(np.clip(cos_g, -0.999, 0.999)))
    return x0


def trim_level(ac, V: float, u, *, alpha_guess: float = np.radians(5.0), tol: float = 1e-10):
    """Steady, wings-level, level flight (theta = alpha) at speed V: solve for alpha, delta_stab, thrust.

    Needs an order with V as a state (8 or 10). Returns (x, u).
    """
    names = ac.state_names
    if "V" not in names:
        raise ValueError(f"level trim needs V as a state; order {ac.order} holds V fixed")
    u = np.asarray(u, dtype=float).copy()
    ia, iv, it = names.index("alpha"), names.index("V"), names.index("theta")
    rows = [names.index(s) for s in ("q", "alpha", "V")]
    js = [CONTROL_NAMES.index("delta_stab"), CONTROL_NAMES.index("thrust")]
    x0 = ac.default_state(alpha=alpha_guess, u=u)
    x0[iv] = V
    thrust_scale = ac.params.mass * ac.params.g

    def residual(z):
        z = np.asarray(z)
        x = np.broadcast_to(x0.astype(z.dtype), z.shape[:-1] + x0.shape).copy()
        x[..., ia] = z[..., 0]
        x[..., it] = z[..., 0]
        uu = np.broadcast_to(u.astype(z.dtype), z.shape[:-1] + u.shape).copy()
        uu[..., js[0]] = z[..., 1]
        uu[..., js[1]] = z[..., 2] * thrust_scale
        return ac.f(x, uu)[..., rows]

    z0 = np.array([alpha_guess, u[js[0]], max(u[js[1]], 0.1 * thrust_scale) / thrust_scale])
    z = newton(residual, z0, names=["alpha", "delta_stab", "thrust/W"], tol=tol,
               what=f"level trim at V = {V:.4g} m/s")
    x = x0.copy()
    x[ia] = x[it] = z[0]
    u[js[0]] = z[1]
    u[js[1]] = z[2] * thrust_scale
    return x, u


# alpha (deg) of the further starts a trim search tries when the given guess fails: the low-alpha range
SEARCH_ALPHA_DEG = (2.0, 5.0, 8.0, 12.0, 16.0, 20.0)


def _row_name(name: str) -> str:
    return f"{name}-dot"


def trim_search(ac, u, x_guess, *, tol: float = 1e-10, max_iter: int = 50,
                alphas_deg=SEARCH_ALPHA_DEG) -> np.ndarray:
    """`newton` on f(x, u) = 0 from x_guess first (the plain trim, unchanged); only when that fails, from
    a wings-level `symmetric_guess` at each alpha of `alphas_deg`. Of the converged starts the one whose
    alpha is nearest the guess's is kept. When none converges, the `TrimError` says what was tried, the
    closest residual and, at a held V, whether the speed can be trimmed at this stabilator at all."""
    u = np.asarray(u, dtype=float)
    names = list(ac.state_names)
    what = f"trim (order {ac.order})"

    def fun(z):
        return ac.f(z, u)

    try:
        return newton(fun, x_guess, names=names, tol=tol, max_iter=max_iter, what=what)
    except TrimError as err:
        first = err
    ia = names.index("alpha")
    a0 = float(np.asarray(x_guess, dtype=float)[ia])
    found, failed = [], [first]
    for a in alphas_deg:
        try:
            found.append(newton(fun, symmetric_guess(ac, np.radians(a), u), names=names, tol=tol,
                                max_iter=max_iter, what=what))
        except TrimError as err:
            failed.append(err)
    if found:
        return min(found, key=lambda x: abs(x[ia] - a0))
    tried = (f"tried {1 + len(alphas_deg)} starts: the given guess (alpha = {np.degrees(a0):.4g} deg), then "
             f"alpha = {', '.join(f'{a:g}' for a in alphas_deg)} deg")
    raise _failure(what, tried, failed, names, fun, hint=held_speed_diagnosis(ac, u))


def _failure(what: str, tried: str, failed: list, names, fun, hint: str = "") -> TrimError:
    """One TrimError for a search none of whose starts converged: the closest residual reached."""
    best = min((e for e in failed if e.residual is not None and e.z is not None), key=lambda e: e.residual,
               default=None)
    msg = f"{what}: no equilibrium found; {tried}"
    if best is None:
        msg += f" (every start left the tables: {failed[0]})"
    else:
        where = ""
        if fun is not None:
            res = np.abs(np.real(fun(best.z[None, :])[0]))
            where = f" (largest in {_row_name(_rows_of(names, res))})"
        shown = np.array(best.z, dtype=float)
        for k, n in enumerate(names):   # attitude angles shown in (-180, 180] deg
            if n in ("phi", "theta") and k < shown.size:
                shown[k] = -((-shown[k] + np.pi) % (2.0 * np.pi) - np.pi) + 0.0
        msg += f"; the closest residual max|f| = {best.residual:.3e}{where} at {_fmt(names, shown)}"
    if hint:
        msg += f". {hint}"
    return TrimError(msg, None if best is None else best.residual, None if best is None else best.z)


def _rows_of(names, res) -> str:
    return list(names)[int(np.argmax(res))] if len(names) == len(res) else f"equation {int(np.argmax(res))}"


def _level(ac, u, alpha: float) -> np.ndarray:
    """Wings-level state at alpha with q = 0 and theta = alpha (where theta is a state)."""
    x = ac.default_state(alpha=alpha, u=u)
    return x


def held_speed_diagnosis(ac, u) -> str:
    """At a held V (order 7): where the pitching moment balances at the given stabilator, the lift there
    in units of the weight (a steady state needs at most 1), the stabilator level flight at this V needs
    and the speed this stabilator trims at. '' where V is a state or theta is held."""
    names = list(ac.state_names)
    if "V" in names or "theta" not in names:
        return ""
    u = np.asarray(u, dtype=float)
    V = float(ac.fixed_states["V"])
    iq, ia = names.index("q"), names.index("alpha")
    js = CONTROL_NAMES.index("delta_stab")
    g = ac.params.g
    lo, hi = ac.aero.alpha_range
    grid = np.radians(np.arange(-10.0, 60.5, 0.5))
    grid = grid[(grid > lo) & (grid < hi)]
    xs = np.stack([_level(ac, u, a) for a in grid])
    fs = np.real(ac.f(xs, np.broadcast_to(u, (grid.size, u.size))))
    qd = fs[:, iq]
    ds = f"delta_stab = {to_display('delta_stab', u[js]):.4g} deg"
    cross = np.nonzero(np.sign(qd[:-1]) != np.sign(qd[1:]))[0]
    if cross.size == 0:
        return (f"At {ds} the pitching moment does not balance anywhere in alpha = "
                f"{np.degrees(grid[0]):.3g} ... {np.degrees(grid[-1]):.3g} deg")
    k = int(cross[0])
    am = grid[k] - qd[k] * (grid[k + 1] - grid[k]) / (qd[k + 1] - qd[k])

    def pitch(z):
        z = np.asarray(z)
        x = np.broadcast_to(_level(ac, u, am).astype(z.dtype), z.shape[:-1] + (len(names),)).copy()
        x[..., ia] = z[..., 0]
        if "theta" in names:
            x[..., names.index("theta")] = z[..., 0]
        return ac.f(x, np.broadcast_to(u.astype(z.dtype), z.shape[:-1] + u.shape))[..., [iq]]

    try:
        am = float(newton(pitch, [am], names=["alpha"], what="pitch balance")[0])
    except TrimError:
        pass
    xm = _level(ac, u, am)
    n = 1.0 - V * float(np.real(ac.f(xm, u))[ia]) / g      # (lift + thrust normal component) / weight
    where = (f"the pitching moment balances at alpha = {np.degrees(am):.4g} deg, where the lift is "
             f"{n:.3g} times the weight")
    if n <= 1.0:
        return f"At V = {V:.4g} m/s and {ds} {where} (a climb or dive can carry it; no start found it)"
    out = f"V = {V:.4g} m/s cannot be trimmed at {ds}: {where} (a steady state needs at most 1)"
    try:
        xl, ul = _level_held_speed(ac, u, am)
        dl = float(to_display("delta_stab", ul[js]))
        out += (f"; level flight at V = {V:.4g} m/s needs delta_stab = {dl:.4g} deg (alpha = "
                f"{np.degrees(xl[ia]):.4g} deg)")
    except TrimError:
        pass
    out += (f"; this stabilator trims near V = {V / np.sqrt(n):.4g} m/s: lower speeds need more nose-up "
            "(more negative) stabilator")
    return out


def _level_held_speed(ac, u, alpha0: float):
    """Level flight (theta = alpha, q = 0) at the held V: solve alpha and delta_stab on the q-dot and
    alpha-dot equations. -> (x, u)."""
    names = list(ac.state_names)
    iq, ia, it = names.index("q"), names.index("alpha"), names.index("theta")
    js = CONTROL_NAMES.index("delta_stab")
    u = np.asarray(u, dtype=float).copy()
    x0 = _level(ac, u, alpha0)

    def residual(z):
        z = np.asarray(z)
        x = np.broadcast_to(x0.astype(z.dtype), z.shape[:-1] + x0.shape).copy()
        x[..., ia] = z[..., 0]
        x[..., it] = z[..., 0]
        uu = np.broadcast_to(u.astype(z.dtype), z.shape[:-1] + u.shape).copy()
        uu[..., js] = z[..., 1]
        return ac.f(x, uu)[..., [iq, ia]]

    best = None
    for a in (alpha0,) + tuple(np.radians(SEARCH_ALPHA_DEG)):
        try:
            z = newton(residual, [a, u[js]], names=["alpha", "delta_stab"], what="level trim at the held V")
        except TrimError as err:
            best = best or err
            continue
        x = x0.copy()
        x[ia] = x[it] = z[0]
        u[js] = z[1]
        return x, u
    raise best


def trim_condition(ac, u, *, V: float | None = None, gamma: float | None = None, theta: float | None = None,
                   unknowns=("delta_stab", "thrust"), alpha_guess: float | None = None, tol: float = 1e-10,
                   alphas_deg=SEARCH_ALPHA_DEG):
    """Wings-level steady flight at the stated speed V (m/s) and flight-path angle gamma (rad, theta =
    alpha + gamma) or pitch attitude theta (rad); any of them may be None (not imposed).

    p = r = beta = phi = 0. Unknowns: q, alpha, the states not imposed (V, theta) and as many controls
    of `unknowns`, in order, as the longitudinal equations (q-, alpha-, V-, theta-dot where present)
    leave free; thrust is solved in units of the weight. At a held V, V must equal it. The starts are
    alpha_guess (if given) and then each alpha of `alphas_deg`; of the converged ones the one nearest
    alpha_guess (else the first) is kept. Returns (x, u, solved), solved the names of the controls solved.
    """
    names = list(ac.state_names)
    u = np.asarray(u, dtype=float).copy()
    if gamma is not None and theta is not None:
        raise DataError("give the flight-path angle or theta, not both", key="gamma_deg")
    if V is not None and "V" not in names and abs(V - ac.fixed_states["V"]) > 1e-9 * V:
        raise DataError(f"order {ac.order} holds V = {ac.fixed_states['V']:.6g} m/s; set model.fixed_states.V "
                        "instead", key="V", value=V)
    if theta is not None and "theta" not in names and abs(theta - ac.fixed_states["theta"]) > 1e-12:
        raise DataError(f"order {ac.order} holds theta; set model.fixed_states.theta instead", key="theta_deg",
                        value=np.degrees(theta))
    if gamma is not None and "theta" not in names:
        raise DataError(f"order {ac.order} holds theta, so the flight-path angle is alpha - theta: give no "
                        "gamma_deg", key="gamma_deg", value=np.degrees(gamma))
    rows_names = [s for s in LONGITUDINAL if s in names]
    free_states = ["q", "alpha"] + [s for s in ("V",) if s in names and V is None] \
        + [s for s in ("theta",) if s in names and gamma is None and theta is None]
    n_ctrl = len(rows_names) - len(free_states)
    unknowns = [c for c in unknowns]
    for c in unknowns:
        if c not in CONTROL_NAMES:
            raise DataError(f"unknown control (known: {', '.join(CONTROL_NAMES)})", key="solve_for", value=c)
    if n_ctrl > len(unknowns):
        raise DataError(f"the stated condition needs {n_ctrl} controls solved; name them", key="solve_for",
                        value=unknowns)
    solved = unknowns[:n_ctrl]
    js = [CONTROL_NAMES.index(c) for c in solved]
    w = ac.params.mass * ac.params.g
    cscale = np.array([w if c == "thrust" else 1.0 for c in solved])
    rows = [names.index(s) for s in rows_names]
    cols = [names.index(s) for s in free_states]
    lat = [i for i, s in enumerate(names) if s not in LONGITUDINAL]
    znames = free_states + [c if c != "thrust" else "thrust/W" for c in solved]
    cond = []
    if V is not None:
        cond.append(f"V = {V:.4g} m/s")
    if gamma is not None:
        cond.append(f"gamma = {np.degrees(gamma):.4g} deg")
    if theta is not None:
        cond.append(f"theta = {np.degrees(theta):.4g} deg")
    what = "trim at " + ", ".join(cond) if cond else "trim"

    def state_of(z, base):
        x = np.broadcast_to(base.astype(z.dtype), z.shape[:-1] + base.shape).copy()
        x[..., cols] = z[..., :len(cols)]
        if gamma is not None:
            x[..., names.index("theta")] = x[..., names.index("alpha")] + gamma
        if "delta_r_act" in names:
            x[..., names.index("delta_r_act")] = u[2]
        return x

    def controls_of(z):
        uu = np.broadcast_to(u.astype(z.dtype), z.shape[:-1] + u.shape).copy()
        for k, j in enumerate(js):
            uu[..., j] = z[..., len(cols) + k] * cscale[k]
        return uu

    starts = ([alpha_guess] if alpha_guess is not None else []) + [np.radians(a) for a in alphas_deg]

    def prepare(a):
        base = symmetric_guess(ac, a, u)
        if V is not None and "V" in names:
            base[names.index("V")] = V
        if theta is not None and "theta" in names:
            base[names.index("theta")] = theta

        def residual(z):
            z = np.asarray(z)
            return ac.f(state_of(z, base), controls_of(z))[..., rows]

        return (np.concatenate([base[cols], u[js] / cscale]), residual,
                lambda z: (state_of(z[None, :], base)[0], controls_of(z[None, :])[0]))

    ia = names.index("alpha")
    x, uu = _nearest_converged(starts, prepare, names, znames, tol, what, ia, alpha_guess,
                               tried=f"solving {', '.join(znames)} from alpha = "
                                     f"{', '.join(f'{np.degrees(a):.4g}' for a in starts)} deg",
                               hint="the condition may lie beyond what these controls can hold")
    if lat:
        rl = np.abs(np.real(ac.f(x, uu)))[lat]
        if np.max(rl) > 1e-8:
            raise TrimError(f"{what}: the wings-level state is not an equilibrium at these lateral controls "
                            f"(max lateral residual {np.max(rl):.3e}); set delta_a = delta_r = 0")
    if "theta" in names:
        k = names.index("theta")
        x[k] = -((-x[k] + np.pi) % (2.0 * np.pi) - np.pi)
    return x, uu, solved


# The equations of a steady turn: the dynamic rows (phi-dot and theta-dot vanish identically once p, q, r
# follow the turn kinematics), then the flight-path constraint and the coordination condition.
TURN_ROWS = ("p", "q", "r", "alpha", "beta", "V")
COORDINATIONS = ("beta", "ay")
TURN_CONTROLS = ("delta_stab", "delta_a", "delta_r", "thrust")


def turn_rates(phi, theta, turn_rate):
    """(p, q, r) of a steady turn at the rate turn_rate (psi-dot) from the Euler kinematics."""
    return (-turn_rate * np.sin(theta), turn_rate * np.sin(phi) * np.cos(theta),
            turn_rate * np.cos(phi) * np.cos(theta))


def flight_path_sine(alpha, beta, phi, theta):
    """sin(gamma) of the velocity vector at body attitude (phi, theta) and incidence (alpha, beta)."""
    return (np.cos(alpha) * np.cos(beta) * np.sin(theta)
            - (np.sin(phi) * np.sin(beta) + np.cos(phi) * np.sin(alpha) * np.cos(beta)) * np.cos(theta))


def lateral_specific_force(x8, g: float):
    """Specific force along the body y axis (m/s^2) at a steady state x8 = [p, q, r, alpha, beta, V, phi,
    theta] (v-dot = 0): a_y = r u - p w - g sin(phi) cos(theta), u = V cos(alpha) cos(beta), w = V sin(alpha)
    cos(beta). Zero is a centred slip ball."""
    p, r, alpha, beta, V, phi, theta = (x8[..., k] for k in (0, 2, 3, 4, 5, 6, 7))
    return (r * V * np.cos(alpha) * np.cos(beta) - p * V * np.sin(alpha) * np.cos(beta)
            - g * np.sin(phi) * np.cos(theta))


def trim_turn(ac, u, *, V: float | None = None, gamma: float | None = 0.0, turn_rate: float = 0.0,
              unknowns=TURN_CONTROLS, coordination: str = "beta", alpha_guess: float | None = None,
              tol: float = 1e-10, alphas_deg=SEARCH_ALPHA_DEG):
    """Steady coordinated turn at speed V (m/s), flight-path angle gamma (rad) and turn rate psi-dot (rad/s;
    0 is wings-level flight) for an order with phi and theta as states (7, 8, 10).

    p, q, r follow the Euler kinematics of the turn (`turn_rates`), so phi-dot = theta-dot = 0 identically.
    Equations: p-, q-, r-, alpha-, beta-dot and V-dot (where V is a state), the flight-path constraint
    sin(gamma) = `flight_path_sine` (unless gamma is None) and the coordination: `coordination='beta'`
    (default) beta = 0, or 'ay' zero lateral specific force (`lateral_specific_force`). Unknowns: alpha,
    beta, phi, theta, V (if None and a state) and as many controls of `unknowns`, in order, as these leave
    free; thrust is solved in units of the weight; the other controls (delta_tv by default) are held at u.
    At order 10 the SAS states sit at their rest values w = r and delta_r_act = delta_r.

    Newton with the complex-step Jacobian from alpha_guess (if given) and each alpha of `alphas_deg`, phi
    started at atan(V turn_rate / g); of the converged starts the one nearest alpha_guess (else the first)
    is kept. Returns (x, u, solved), solved the names of the controls solved."""
    names = list(ac.state_names)
    u = np.asarray(u, dtype=float).copy()
    if "phi" not in names or "theta" not in names:
        raise DataError(f"a turn trim needs phi and theta as states; order {ac.order} holds them (use order 8 "
                        "or 10)", key="order", value=ac.order)
    if coordination not in COORDINATIONS:
        raise DataError(f"must be one of {', '.join(COORDINATIONS)}", key="coordination", value=coordination)
    if V is not None and "V" not in names and abs(V - ac.fixed_states["V"]) > 1e-9 * V:
        raise DataError(f"order {ac.order} holds V = {ac.fixed_states['V']:.6g} m/s; set model.fixed_states.V "
                        "instead", key="V", value=V)
    for c in unknowns:
        if c not in CONTROL_NAMES:
            raise DataError(f"unknown control (known: {', '.join(CONTROL_NAMES)})", key="solve_for", value=c)
    rows = [names.index(s) for s in TURN_ROWS if s in names]
    free_states = ["alpha", "beta", "phi", "theta"] + (["V"] if "V" in names and V is None else [])
    n_eq = len(rows) + (gamma is not None) + 1
    n_ctrl = n_eq - len(free_states)
    unknowns = list(dict.fromkeys(unknowns))
    if n_ctrl > len(unknowns):
        raise DataError(f"the stated turn needs {n_ctrl} controls solved (have {', '.join(unknowns) or 'none'}); "
                        "name them or free the flight-path angle", key="solve_for", value=unknowns)
    solved = unknowns[:max(n_ctrl, 0)]
    if n_ctrl < 0:
        raise DataError("the stated turn leaves too few unknowns: state fewer conditions", key="solve_for")
    js = [CONTROL_NAMES.index(c) for c in solved]
    w = ac.params.mass * ac.params.g
    g = ac.params.g
    cscale = np.array([w if c == "thrust" else 1.0 for c in solved])
    cols = [names.index(s) for s in free_states]
    i_a, i_b, i_ph, i_th = (names.index(s) for s in ("alpha", "beta", "phi", "theta"))
    i_p, i_q, i_r = (names.index(s) for s in ("p", "q", "r"))
    znames = free_states + [c if c != "thrust" else "thrust/W" for c in solved]
    Vc = V if V is not None else (None if "V" in names else ac.fixed_states["V"])
    cond = ([f"V = {V:.4g} m/s"] if V is not None else []) \
        + ([f"gamma = {np.degrees(gamma):.4g} deg"] if gamma is not None else []) \
        + [f"turn rate = {np.degrees(turn_rate):.4g} deg/s"]
    what = "turn trim at " + ", ".join(cond)

    def state_of(z, base):
        x = np.broadcast_to(base.astype(z.dtype), z.shape[:-1] + base.shape).copy()
        x[..., cols] = z[..., :len(cols)]
        p, q, r = turn_rates(x[..., i_ph], x[..., i_th], turn_rate)
        x[..., i_p], x[..., i_q], x[..., i_r] = p, q, r
        if "r_washout" in names:
            x[..., names.index("r_washout")] = r
        return x

    def controls_of(z):
        uu = np.broadcast_to(u.astype(z.dtype), z.shape[:-1] + u.shape).copy()
        for k, j in enumerate(js):
            uu[..., j] = z[..., len(cols) + k] * cscale[k]
        return uu

    def full(z, base):
        x, uu = state_of(z, base), controls_of(z)
        if "delta_r_act" in names:
            x[..., names.index("delta_r_act")] = uu[..., 2]
        return x, uu

    def residual(z, base):
        z = np.asarray(z)
        x, uu = full(z, base)
        out = [ac.f(x, uu)[..., rows]]
        if gamma is not None:
            out.append((flight_path_sine(x[..., i_a], x[..., i_b], x[..., i_ph], x[..., i_th])
                        - np.sin(gamma))[..., None])
        if coordination == "beta":
            out.append(x[..., i_b][..., None])
        else:
            x8 = ac.expand(x)
            out.append((lateral_specific_force(x8, g) / g)[..., None])
        return np.concatenate(out, axis=-1)

    starts = ([alpha_guess] if alpha_guess is not None else []) + [np.radians(a) for a in alphas_deg]

    def prepare(a):
        base = symmetric_guess(ac, a, u)
        if V is not None and "V" in names:
            base[names.index("V")] = V
        Vs = Vc if Vc is not None else base[names.index("V")]
        base[i_ph] = np.arctan(Vs * turn_rate / g)
        if gamma is not None:
            base[i_th] = a + gamma

        def to_xu(z):
            x, uu = full(z[None, :], base)
            return x[0], uu[0]

        return np.concatenate([base[cols], u[js] / cscale]), (lambda zz: residual(zz, base)), to_xu

    x, uu = _nearest_converged(starts, prepare, names, znames, tol, what, i_a, alpha_guess,
                               tried=f"solving {', '.join(znames)} from alpha = "
                                     f"{', '.join(f'{np.degrees(a):.4g}' for a in starts)} deg, "
                                     "phi = atan(V turn_rate / g)",
                               hint="the turn may lie beyond what these controls can hold (or beyond the tables)")
    for k in (i_ph, i_th):   # attitude angles reported in (-180, 180] deg
        x[k] = -((-x[k] + np.pi) % (2.0 * np.pi) - np.pi)
    return x, uu, solved


def _nearest_converged(starts, prepare, names, znames, tol, what, i_alpha, alpha_guess, *, tried, hint):
    """Newton from every start (`prepare(alpha) -> (z0, residual, z -> (x, u))`); of the converged
    equilibria with V > 0, the one nearest the guessed alpha (else the first found). None converged: a
    TrimError listing what was tried and the closest residual."""
    found, failed = [], []
    for a in starts:
        z0, residual, to_xu = prepare(a)
        try:
            z = newton(residual, z0, names=znames, tol=tol, what=what)
        except TrimError as err:
            failed.append(err)
            continue
        x, uu = to_xu(z)
        if "V" in names and not x[names.index("V")] > 0:
            continue
        found.append((x, uu))
    if not found:
        raise _failure(what, tried, failed, znames, None, hint=hint)
    ref = alpha_guess if alpha_guess is not None else found[0][0][i_alpha]
    return min(found, key=lambda xu: abs(xu[0][i_alpha] - ref))
