"""Stability-coefficient build-up: the 24 tables as interpolants, combined into CL, CD, CY, Cl, Cm, Cn."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .interp import Interpolant1D, horner, locate, make_interpolant, make_interpolant_2d, pp_coefficients
from .tables import COEFFICIENTS, TABLE_2D, AeroTables

ONE_D = tuple(n for n in COEFFICIENTS if n != TABLE_2D)


class _Group:
    """Several 1-D tables on one alpha grid, evaluated with one interval search and one Horner pass.

    The polynomial pieces are computed on first use (loading a model to check it needs none)."""

    def __init__(self, alpha: np.ndarray, names: list[str], values: np.ndarray, kind: str):
        self.alpha = alpha
        self.names = names
        self._values = values
        self._kind = kind

    @cached_property
    def c(self) -> np.ndarray:
        """The piecewise-polynomial coefficients (K, m, len(names))."""
        return pp_coefficients(self.alpha, self._values, self._kind)

    def __call__(self, a):
        idx, off = locate(self.alpha, a, "alpha")
        return horner(self.c, idx, off)                    # (*shape(a), len(names))


class AeroModel:
    """The 24 coefficient tables of one data set made into interpolants of one kind, once."""

    def __init__(self, tables: AeroTables, kind: str = "cubic"):
        self.tables = tables
        self.kind = kind
        grids: dict[bytes, list[str]] = {}
        for n in ONE_D:
            grids.setdefault(tables[n].alpha.tobytes(), []).append(n)
        self.groups = []
        for names in grids.values():
            a = tables[names[0]].alpha
            vals = np.stack([tables[n].values for n in names], axis=-1)
            self.groups.append(_Group(a, names, vals, kind))
        t2 = tables[TABLE_2D]
        self.cl_beta = make_interpolant_2d(t2.alpha, t2.beta, t2.values, kind, ("alpha", "beta"))
        self.alpha_range = tables.alpha_range
        self.beta_range = tables.beta_range

    def interpolant(self, name: str) -> Interpolant1D:
        """A stand-alone interpolant of one 1-D table (plots, checks)."""
        t = self.tables[name]
        return make_interpolant(t.alpha, t.values, self.kind, name="alpha")

    def piecewise(self, name: str):
        """The exact polynomial pieces used for one table (for exporters to other codes).

        1-D: (breakpoints (m+1,), c (K, m)) with value sum_k c[k, i] (alpha - a_i)^(K-1-k) on interval i.
        Cl_beta: (alpha breakpoints, beta breakpoints, c (Ka, ma, Kb, mb)) with value
        sum_k sum_l c[k, i, l, j] (alpha - a_i)^(Ka-1-k) (beta - b_j)^(Kb-1-l).
        """
        if name == TABLE_2D:
            return self.cl_beta.xs, self.cl_beta.xt, self.cl_beta.c
        for g in self.groups:
            if name in g.names:
                return g.alpha, g.c[..., g.names.index(name)]
        raise KeyError(f"unknown coefficient {name!r}")

    def coefficients(self, alpha) -> dict:
        """Every 1-D table at alpha (rad, complex allowed): name -> array shaped like alpha."""
        out = {}
        for g in self.groups:
            v = g(alpha)
            for k, n in enumerate(g.names):
                out[n] = v[..., k]
        return out


def build_up(aero: AeroModel, alpha, beta, phat, qhat, rhat, delta_stab, delta_a, delta_r) -> dict:
    """CL, CD, CY, Cl, Cn and Cm without its alpha-dot term, plus the Cm_adot table value.

    Rates are non-dimensional (p b/2V, q c/2V, r b/2V); angles and the deflections delta_stab (stabilator),
    delta_a (aileron), delta_r (rudder) in radians.
    """
    c = aero.coefficients(alpha)
    return {
        "CL": c["CL_0"] + c["CL_de"] * delta_stab + c["CL_q"] * qhat,
        "CD": c["CD_0"] + c["CD_de"] * delta_stab,
        "CY": (c["CY_beta"] * beta + c["CY_da"] * delta_a + c["CY_dr"] * delta_r + c["CY_p"] * phat
               + c["CY_r"] * rhat),
        "Cl": (aero.cl_beta(alpha, beta) * beta + c["Cl_da"] * delta_a + c["Cl_dr"] * delta_r + c["Cl_p"] * phat
               + c["Cl_r"] * rhat),
        "Cm_static": c["Cm_0"] + c["Cm_de"] * delta_stab + c["Cm_q"] * qhat,
        "Cm_adot": c["Cm_adot"],
        "Cn": (c["Cn_beta"] * beta + c["Cn_da"] * delta_a + c["Cn_dr"] * delta_r + c["Cn_p"] * phat
               + c["Cn_r"] * rhat),
    }
