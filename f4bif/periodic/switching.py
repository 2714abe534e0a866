"""Branch switching at a period-doubling point: the doubled orbit and the direction of the new family."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from f4bif.continuation.system import ODESystem
from f4bif.results import PointType, SpecialPoint
from f4bif.periodic.batched_rhs import BatchedRHS
from f4bif.periodic.collocation import Collocation, Mesh
from f4bif.periodic.floquet import floquet_function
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
    for key in ("profile", "mesh", "period", "par"):
        if key not in sp.data:
            raise ValueError(f"the PD point lacks data[{key!r}] (it must come from continue_periodic)")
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
        raise ValueError("cannot recover the collocation mesh of the PD orbit from data['mesh']")
    k = int(k)
    mesh = Mesh(tn[::k].copy(), k)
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
