"""Starting data of a periodic family: the zero-amplitude orbit at a Hopf point and its tangent, or a given orbit."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from f4bif.continuation.system import ODESystem


@dataclass
class HopfStart:
    """A Hopf point: equilibrium x, full parameter vector par (internal units), and optionally the
    critical frequency omega (rad/s) and eigenvector v (complex, n) of df/dx for i*omega."""

    x: np.ndarray
    par: np.ndarray
    omega: float | None = None
    v: np.ndarray | None = None


@dataclass
class OrbitStart:
    """An explicit periodic orbit: states (M, n) at normalised times (M,) in [0, 1), its period (s) and
    the full parameter vector (e.g. from a time history that settled on a limit cycle)."""

    times: np.ndarray
    states: np.ndarray
    period: float
    par: np.ndarray


def critical_pair(system: ODESystem, x: np.ndarray, par: np.ndarray, omega: float | None = None):
    """(omega, v) of the complex eigenvalue pair of df/dx nearest the imaginary axis (or nearest i*omega)."""
    A = system.dfdx(np.asarray(x, dtype=float), np.asarray(par, dtype=float))
    lam, V = np.linalg.eig(A)
    cand = np.where(lam.imag > 1e-10)[0]
    if cand.size == 0:
        raise ValueError("no complex eigenvalue pair at the given Hopf point: df/dx has only real "
                         f"eigenvalues {np.sort(lam.real)}")
    if omega is None:
        k = cand[np.argmin(np.abs(lam[cand].real))]
    else:
        k = cand[np.argmin(np.abs(lam[cand] - 1j * omega))]
    return float(lam[k].imag), V[:, k]


def hopf_from_special_point(sp, system: ODESystem, par: np.ndarray | None) -> HopfStart:
    """A `HopfStart` from an HB `SpecialPoint` (its data: frequency, eigenvector; full par vector from
    `par` or `sp.data['par']`, with the free parameter(s) of `sp.parameter` written in)."""
    full = sp.data.get("par") if par is None else par
    if full is None:
        raise ValueError("an HB special point needs the full parameter vector: pass `par` (internal units)")
    full = np.array(full, dtype=float, copy=True)
    for name, val in sp.parameter.items():
        full[system.par_index(name)] = val
    return HopfStart(np.asarray(sp.state, dtype=float), full, sp.data.get("frequency"),
                     sp.data.get("eigenvector"))


def hopf_profile(system: ODESystem, start: HopfStart, times: np.ndarray):
    """Equilibrium x0, period 2 pi / omega and the unit-free direction phi(t) = Re(v e^{2 pi i t})
    at the normalised times (M,), with v scaled so that max |phi| = 1 and phi(0) has the largest
    component of v real."""
    if start.v is None or start.omega is None:
        omega, v = critical_pair(system, start.x, start.par, start.omega)
    else:
        omega, v = float(start.omega), np.asarray(start.v, dtype=complex)
        A = system.dfdx(np.asarray(start.x, dtype=float), np.asarray(start.par, dtype=float))
        res = np.linalg.norm(A @ v - 1j * omega * v) / max(np.linalg.norm(v), 1e-300)
        if res > 1e-6 * max(1.0, np.linalg.norm(A)):
            omega, v = critical_pair(system, start.x, start.par, omega)
    if omega <= 0:
        raise ValueError(f"Hopf frequency must be > 0 (got {omega})")
    k = int(np.argmax(np.abs(v)))
    v = v * np.exp(-1j * np.angle(v[k]))
    v = v / np.abs(v).max()
    phi = np.real(v[None, :] * np.exp(2j * np.pi * np.asarray(times))[:, None])
    return np.asarray(start.x, dtype=float), 2.0 * np.pi / omega, phi
