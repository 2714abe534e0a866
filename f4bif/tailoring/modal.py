"""Modal report at a bifurcation (eigenvector table, dominant states, plane of symmetry) and ranking of controls by eigenvalue sensitivity.

Numbers only; the bar plot of a `ModalReport` is `f4bif.plot.modal.save_modal_plot`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from f4bif import units
from f4bif.continuation.eigen import eig_normalised, eigen_sensitivities
from f4bif.continuation.system import ODESystem


@dataclass
class ModalReport:
    """The mode of one eigenvalue of f_x at (x, par). `vector` is scaled so that its largest component
    is 1 (real); magnitudes are in internal units (rad, rad/s, m/s), as the paper's figure 5 shows them."""

    eigenvalue: complex
    vector: np.ndarray
    state_names: tuple[str, ...]
    magnitudes: np.ndarray
    phases_deg: np.ndarray
    dominant: tuple[str, ...]
    symmetric_fraction: float | None      # share of |v|^2 in the plane of symmetry (None: no symmetry)
    plane: str                            # 'symmetric', 'antisymmetric' or 'mixed' (or 'unknown')

    @property
    def in_symmetry_plane(self) -> bool:
        return self.plane == "symmetric"

    def table(self) -> str:
        lam = self.eigenvalue
        head = (f"mode lambda = {lam.real:.6g} {'+' if lam.imag >= 0 else '-'} {abs(lam.imag):.6g}i 1/s"
                + (f" (frequency {abs(lam.imag):.4g} rad/s)" if lam.imag != 0 else ""))
        lines = [head, f"{'state':>8} {'|v|':>10} {'phase [deg]':>12}"]
        for n, m, ph in zip(self.state_names, self.magnitudes, self.phases_deg):
            lines.append(f"{n:>8} {m:10.4f} {ph:12.1f}" + ("  *" if n in self.dominant else ""))
        sym = "" if self.symmetric_fraction is None else f" (share in the plane of symmetry {self.symmetric_fraction:.3g})"
        lines.append(f"dominant: {', '.join(self.dominant)}; mode is {self.plane}{sym}")
        return "\n".join(lines)


def _pick(w: np.ndarray, eigenvalue) -> int:
    if eigenvalue is not None:
        return int(np.argmin(np.abs(w - complex(eigenvalue))))
    # default: the eigenvalue nearest the imaginary axis (Im >= 0 of a pair)
    cand = np.nonzero(w.imag >= 0)[0]
    return int(cand[np.argmin(np.abs(w[cand].real))])


def modal_report(system: ODESystem, x, par, eigenvalue=None, dominant: float = 0.1,
                 sym_tol: float = 1e-6) -> ModalReport:
    """Eigenvector of the eigenvalue nearest `eigenvalue` (default: nearest the imaginary axis).

    `dominant`: components with |v_i| >= dominant (of the largest, 1) are listed as dominant. With
    `system.symmetry` (Sx, Spar) the mode is 'symmetric' when Sx v = v (lies in the plane of symmetry),
    'antisymmetric' when Sx v = -v, to `sym_tol` in the share of |v|^2, else 'mixed'.
    """
    x = np.asarray(x, dtype=float)
    par = np.asarray(par, dtype=float)
    w, V = eig_normalised(system.dfdx(x, par))
    j = _pick(w, eigenvalue)
    v = V[:, j] / np.max(np.abs(V[:, j]))
    k = int(np.argmax(np.abs(v)))
    v = v * (abs(v[k]) / v[k])
    mags = np.abs(v)
    phases = np.degrees(np.angle(v))
    dom = tuple(n for n, m in sorted(zip(system.state_names, mags), key=lambda t: -t[1]) if m >= dominant)
    frac, plane = None, "unknown"
    if system.symmetry is not None:
        Sv = np.asarray(system.symmetry[0](v))
        sym = 0.5 * (v + Sv)
        frac = float(np.vdot(sym, sym).real / np.vdot(v, v).real)
        plane = "symmetric" if frac >= 1 - sym_tol else ("antisymmetric" if frac <= sym_tol else "mixed")
    return ModalReport(complex(w[j]), v, tuple(system.state_names), mags, phases, dom, frac, plane)


@dataclass
class ControlSensitivity:
    name: str
    dlambda: complex          # d lambda / d control (internal units: per rad or per N), equilibrium moving
    dlambda_partial: complex  # the same with the state held
    per_display: float        # d Re lambda per display unit (per deg, per N)


def rank_controls(system: ODESystem, x, par, eigenvalue, controls=None) -> list[ControlSensitivity]:
    """Controls ordered by |d Re lambda / d control| per display unit (largest first), for the eigenvalue
    nearest `eigenvalue`; `controls` restricts the list (default: every parameter)."""
    x = np.asarray(x, dtype=float)
    par = np.asarray(par, dtype=float)
    A = system.dfdx(x, par)
    w, V = eig_normalised(A)
    j = int(np.argmin(np.abs(w - complex(eigenvalue))))
    try:
        total, partial = eigen_sensitivities(system, x, par, V, A)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):
        # the equilibrium's own sensitivity blows up (f_x near singular, e.g. at a fold): keep the
        # partial sensitivities (state held) and mark the total ones undefined
        total, partial = _partial_only(system, x, par, V)
    names = list(system.par_names) if controls is None else list(controls)
    out = []
    for n in names:
        k = system.par_index(n)
        fac = float(units.from_display(n, 1.0))           # internal units per display unit
        out.append(ControlSensitivity(n, complex(total[j, k]), complex(partial[j, k]),
                                      float(total[j, k].real * fac)))
    if not any(np.isfinite(c.per_display) for c in out):      # totals undefined: rank by the partial ones
        for c in out:
            c.per_display = float(c.dlambda_partial.real * units.from_display(c.name, 1.0))
    out.sort(key=lambda c: -abs(c.per_display) if np.isfinite(c.per_display) else 0.0)
    return out


def _partial_only(system: ODESystem, x, par, V):
    W = np.linalg.inv(V).conj().T
    n, m = V.shape[0], par.size
    partial = np.empty((n, m), complex)
    h = 1e-6 * (1.0 + float(np.linalg.norm(par)))
    for j in range(m):
        e = np.zeros(m)
        e[j] = h
        D = (system.dfdx(x, par + e) - system.dfdx(x, par - e)) / (2 * h)
        partial[:, j] = np.sum(W.conj() * (D @ V), axis=0)
    return np.full((n, m), np.nan + 0j), partial


def modal_at_point(system: ODESystem, par0, branch, sp, controls=None) -> tuple[ModalReport, list[ControlSensitivity]]:
    """Modal report and control ranking at a special point `sp` of `branch` (parameter values from sp).

    The eigenvalue is the critical one: for HB the pair +i omega, for LP/BP the real one nearest zero,
    otherwise the one nearest the imaginary axis.
    """
    par = np.array(par0, dtype=float)
    for name, v in sp.parameter.items():
        if name in system.par_names:
            par[system.par_index(name)] = v
    x = np.asarray(sp.state, dtype=float)
    w = np.linalg.eigvals(system.dfdx(x, par))
    t = getattr(sp.type, "value", str(sp.type))
    if t == "HB" and "frequency" in sp.data:
        lam = w[np.argmin(np.abs(w - 1j * float(sp.data["frequency"])))]
    elif t in ("LP", "BP"):
        lam = w[np.argmin(np.abs(w))]
    else:
        lam = None
    rep = modal_report(system, x, par, eigenvalue=lam)
    return rep, rank_controls(system, x, par, rep.eigenvalue, controls)
