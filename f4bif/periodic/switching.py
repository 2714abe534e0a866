"""Branch switching at a period-doubling point (the doubled orbit and the direction of the new family) and at
a branch point of cycles (the null vector of the extended Jacobian, orthogonal to the branch tangent)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from f4bif.continuation.system import ODESystem
from f4bif.results import PointType, SpecialPoint
from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.collocation import Collocation, Mesh
from f4bif.periodic.condensed import CondensedLU
from f4bif.periodic.floquet import floquet_function, floquet_multipliers
from f4bif.periodic.mesh import adapted_mesh, remesh


@dataclass
class PDStart:
    """Start of the period-doubled family at a PD point: the period-1 orbit traversed twice (nodes on
    `mesh`), period 2T, the full parameter vector, and the unit-free direction of the new family
    (the Floquet function of the multiplier -1, reversed on the second traversal)."""

    mesh: Mesh
    U: np.ndarray
    period: float
    par: np.ndarray
    direction: np.ndarray
    multiplier: complex


def pd_start(system: ODESystem, sp: SpecialPoint, free, ntst: int, ncol: int | None = None) -> PDStart:
    """A `PDStart` from a located PD `SpecialPoint` of `continue_periodic` (its data: profile, mesh,
    period, par), on a mesh of `ntst` intervals adapted to the doubled orbit."""
    if sp.type != PointType.PD:
        raise ValueError(f"period doubling starts at a PD point, not {sp.type.value}")
    mesh, U, T, par = _located_orbit(sp, ("profile", "mesh", "period", "par"))
    k = mesh.ncol
    ifree = system.par_index(free)
    col = Collocation(BatchedRHS(system), mesh, ifree)
    _, blk, _, _, _ = col.linearise(col.join(U, T, par[ifree]), par, U)
    mu, v = floquet_function(blk, -1.0)
    # doubled orbit on [0, 1]: the orbit twice, each traversal on half of the old mesh
    t2 = np.concatenate([mesh.t / 2.0, 0.5 + mesh.t[1:] / 2.0])
    m2 = Mesh(t2, k)
    U2 = np.vstack([U[:-1], U])
    V2 = np.vstack([v[:-1], -v])
    ncol = k if ncol is None else ncol
    new = adapted_mesh(m2, U2, ntst)
    if ncol != k:
        new = Mesh(new.t, ncol)
    return PDStart(new, remesh(m2, U2, new), 2.0 * T, par.copy(), remesh(m2, V2, new), mu)


def _located_orbit(sp: SpecialPoint, keys) -> tuple[Mesh, np.ndarray, float, np.ndarray]:
    """(mesh, node values, period, full parameter vector) of a special point of `continue_periodic`."""
    for key in keys:
        if key not in sp.data:
            raise ValueError(f"the {sp.type.value} point lacks data[{key!r}] (it must come from continue_periodic)")
    U = np.asarray(sp.data["profile"], float)
    tn = np.asarray(sp.data["mesh"], float)
    par = np.asarray(sp.data["par"], float)
    T = float(sp.data["period"])
    k = sp.data.get("ncol")
    if k is None:                                               # recover NCOL from the node layout
        for c in range(2, 8):
            if (U.shape[0] - 1) % c:
                continue
            t = tn[::c]
            frac = (tn[:-1].reshape(-1, c) - t[:-1, None]) / np.diff(t)[:, None]
            if np.allclose(frac, np.arange(c) / c, atol=1e-9):
                k = c
                break
    if k is None:
        raise ValueError(f"cannot recover the collocation mesh of the {sp.type.value} orbit from data['mesh']")
    k = int(k)
    return Mesh(tn[::k].copy(), k), U, T, par


@dataclass
class BPStart:
    """Start of the other family through a branch point of cycles: the orbit at the BP (nodes on `mesh`),
    its period, the full parameter vector, and the direction of the new family (node values `direction`,
    period and parameter components `d_period`, `d_par`): the null vector of the extended Jacobian
    (collocation, periodicity, phase, arclength along the branch), hence orthogonal to the branch tangent
    in the arclength norm; its sign makes its largest node component positive."""

    mesh: Mesh
    U: np.ndarray
    period: float
    par: np.ndarray
    direction: np.ndarray
    d_period: float
    d_par: float
    multiplier: complex


NULL_ITERATIONS = 4    # inverse iterations for the null vector at the branch point


def bp_start(system: ODESystem, sp: SpecialPoint, free, ntst: int | None = None,
             ncol: int | None = None) -> BPStart:
    """A `BPStart` from a located BP `SpecialPoint` of `continue_periodic` (its data: profile, mesh,
    period, par and the branch tangent before the BP, `tangent` with its arclength row `arclength_row`),
    on a mesh of `ntst` intervals adapted to the orbit (None: the BP orbit's own mesh). `free` must be
    the free parameter of the branch the BP was found on."""
    if sp.type != PointType.BP:
        raise ValueError(f"branch switching here starts at a BP point of cycles, not {sp.type.value}")
    mesh, U, T, par = _located_orbit(sp, ("profile", "mesh", "period", "par", "tangent", "arclength_row"))
    ifree = system.par_index(free)
    col = Collocation(BatchedRHS(system), mesh, ifree)
    tangent = np.asarray(sp.data["tangent"], float)
    arc = np.asarray(sp.data["arclength_row"], float)
    if tangent.shape != (col.size,) or arc.shape != (col.size,):
        raise ValueError(f"the BP point's tangent has {tangent.size} entries, its orbit {col.size} unknowns")
    y = col.join(U, T, par[ifree])
    _, blk, cT, cp, g = col.linearise(y, par, U)
    lu = CondensedLU(blk, cT, cp, g, arc)
    # inverse iteration: the extended Jacobian at the BP is (nearly) singular, its null vector dominates
    x = np.random.default_rng(0).standard_normal(col.size)
    for _ in range(NULL_ITERATIONS):
        x = lu.solve(x)
        x = x / np.abs(x).max()
    x = x - (arc @ x) / (arc @ tangent) * tangent          # exactly orthogonal to the branch tangent
    x = x / np.abs(x).max()
    if x[np.argmax(np.abs(x))] < 0:
        x = -x
    rest = floquet_multipliers(blk)[0][1:]                  # the multiplier at +1 besides the trivial one
    mu = complex(rest[np.argmin(np.abs(rest - 1.0))]) if rest.size else complex(np.nan)
    V, dT, dp = col.split(x)
    k = mesh.ncol
    ncol = k if ncol is None else ncol
    if ntst is None and ncol == k:
        return BPStart(mesh, U.copy(), T, par.copy(), V.copy(), float(dT), float(dp), mu)
    new = adapted_mesh(mesh, U, mesh.ntst if ntst is None else ntst)
    if ncol != k:
        new = Mesh(new.t, ncol)
    return BPStart(new, remesh(mesh, U, new), T, par.copy(), remesh(mesh, V, new), float(dT), float(dp), mu)
