"""Stability-coefficient build-up: the 24 tables as interpolants, combined into CL, CD, CY, Cl, Cm, Cn.

A table is 1-D in alpha or 2-D in alpha and one second variable (`tables.VARIABLES_2D`: beta, delta_stab,
phat, rhat); the 1-D tables are grouped by alpha grid, each 2-D table is its own interpolant. An increment
table (`AeroTables.increments`, 2-D in alpha and a variable other than its base table's) is added to its
coefficient after the base table is evaluated."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .interp import Interpolant1D, horner, locate, make_interpolant, make_interpolant_2d, pp_coefficients
from .tables import COEFFICIENTS, VARIABLES_2D, AeroTables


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
        self.tables_2d = tables.tables_2d                  # the 2-D coefficients, COEFFICIENTS order
        self.tables_1d = tuple(n for n in COEFFICIENTS if n not in self.tables_2d)
        grids: dict[bytes, list[str]] = {}
        for n in self.tables_1d:
            grids.setdefault(tables[n].alpha.tobytes(), []).append(n)
        self.groups = []
        for names in grids.values():
            a = tables[names[0]].alpha
            vals = np.stack([tables[n].values for n in names], axis=-1)
            self.groups.append(_Group(a, names, vals, kind))
        # name -> (second variable, interpolant in (alpha, that variable))
        self.interpolants_2d = {}
        for n in self.tables_2d:
            t = tables[n]
            self.interpolants_2d[n] = (t.var, make_interpolant_2d(t.alpha, t.grid, t.values, kind, ("alpha", t.var)))
        # increment name -> (coefficient, second variable, interpolant), AeroTables.increments order
        self.increments = {}
        for k, t in tables.increments.items():
            coef = k.split(".", 1)[0]
            self.increments[k] = (coef, t.var, make_interpolant_2d(t.alpha, t.grid, t.values, kind, ("alpha", t.var)))
        self.alpha_range = tables.alpha_range
        self.beta_range = tables.beta_range
        # second variable -> the interval every 2-D table in it covers ((-inf, inf) when none depends on it)
        self.variable_ranges = {v: tables.variable_range(v) for v in VARIABLES_2D}

    def variable(self, name: str) -> str | None:
        """The second variable of table `name` (a coefficient's base table or an increment name; None for a
        1-D table)."""
        if name in self.increments:
            return self.increments[name][1]
        v = self.interpolants_2d.get(name)
        return None if v is None else v[0]

    def interpolant(self, name: str) -> Interpolant1D:
        """A stand-alone interpolant of one 1-D table (plots, checks)."""
        t = self.tables[name]
        return make_interpolant(t.alpha, t.values, self.kind, name="alpha")

    def piecewise(self, name: str):
        """The exact polynomial pieces used for one table or increment table (for exporters to other codes).

        1-D: (breakpoints (m+1,), c (K, m)) with value sum_k c[k, i] (alpha - a_i)^(K-1-k) on interval i.
        2-D in (alpha, s) (s its `variable`): (alpha breakpoints, s breakpoints, c (Ka, ma, Ks, ms)) with value
        sum_k sum_l c[k, i, l, j] (alpha - a_i)^(Ka-1-k) (s - s_j)^(Ks-1-l).
        """
        if name in self.interpolants_2d or name in self.increments:
            ip = self.interpolants_2d[name][1] if name in self.interpolants_2d else self.increments[name][2]
            return ip.xs, ip.xt, ip.c
        for g in self.groups:
            if name in g.names:
                return g.alpha, g.c[..., g.names.index(name)]
        raise KeyError(f"unknown coefficient {name!r}")

    def coefficients(self, alpha, **variables) -> dict:
        """The tables at alpha (rad, complex allowed): name -> array shaped like alpha (broadcast with the
        second variable for a 2-D table), increments added (base + increment, in AeroTables.increments
        order). Every coefficient whose tables' second variables are all among `variables` (beta,
        delta_stab, phat, rhat in internal units)."""
        out = {}
        for g in self.groups:
            v = g(alpha)
            for k, n in enumerate(g.names):
                out[n] = v[..., k]
        for n, (var, ip) in self.interpolants_2d.items():
            if var in variables:
                out[n] = ip(alpha, variables[var])
        for coef, var, ip in self.increments.values():
            if coef in out:
                if var in variables:
                    out[coef] = out[coef] + ip(alpha, variables[var])
                else:
                    del out[coef]
        return out


def build_up(aero: AeroModel, alpha, beta, phat, qhat, rhat, delta_stab, delta_a, delta_r) -> dict:
    """CL, CD, CY, Cl, Cn and Cm without its alpha-dot term, plus the Cm_adot table value.

    Rates are non-dimensional (p b/2V, q c/2V, r b/2V); angles and the deflections delta_stab (stabilator),
    delta_a (aileron), delta_r (rudder) in radians. A 2-D table is evaluated at (alpha, its second variable).
    """
    c = aero.coefficients(alpha, beta=beta, delta_stab=delta_stab, phat=phat, rhat=rhat)
    return {
        "CL": c["CL_0"] + c["CL_de"] * delta_stab + c["CL_q"] * qhat,
        "CD": c["CD_0"] + c["CD_de"] * delta_stab,
        "CY": (c["CY_beta"] * beta + c["CY_da"] * delta_a + c["CY_dr"] * delta_r + c["CY_p"] * phat
               + c["CY_r"] * rhat),
        "Cl": (c["Cl_beta"] * beta + c["Cl_da"] * delta_a + c["Cl_dr"] * delta_r + c["Cl_p"] * phat
               + c["Cl_r"] * rhat),
        "Cm_static": c["Cm_0"] + c["Cm_de"] * delta_stab + c["Cm_q"] * qhat,
        "Cm_adot": c["Cm_adot"],
        "Cn": (c["Cn_beta"] * beta + c["Cn_da"] * delta_a + c["Cn_dr"] * delta_r + c["Cn_p"] * phat
               + c["Cn_r"] * rhat),
    }
