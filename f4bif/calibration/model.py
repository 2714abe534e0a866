"""Build the project's `Aircraft` (8th order) over in-memory reconstructed tables, for calibration loops."""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from f4bif.calibration import reconstruct as R
from f4bif.model import Aircraft
from f4bif.model.aero import AeroModel
from f4bif.model.tables import VARIABLES_2D, AeroTables, Table1D, Table2D
from f4bif.units import DEG


@lru_cache(maxsize=1)
def _base() -> Aircraft:
    return Aircraft.from_config(order=8, interpolation="cubic")


def aero_tables(tab: dict[str, np.ndarray], increments: dict | None = None) -> AeroTables:
    """The sampled tables of `reconstruct.tables` (made with `increments`, default knots.INCREMENTS_2D) as the
    model's AeroTables (radians), the increment tables "<coefficient>.<variable>" as its increments."""
    a = R.ALPHA_GRID_DEG * DEG
    two_d = R.grids(increments)
    out, incs = {}, {}
    for name, v in tab.items():
        if name in two_d:
            var, grid = two_d[name]
            t = Table2D(name, a, grid * VARIABLES_2D[var].factor, np.asarray(v, float), {}, var)
            (out if R.split_key(name)[1] is None else incs)[name] = t
        else:
            out[name] = Table1D(name, a, np.asarray(v, float))
    incs = {k: incs[k] for k in R.increment_tables(increments)}          # the loader's order
    return AeroTables("f4bif.calibration (in memory)", out, increments=incs)


def aircraft(ks: dict | None = None, kind: str = "cubic", increments: dict | None = None) -> Aircraft:
    """8th-order Aircraft with the packaged mass/geometry and the tables of knot set `ks` (default: shipped)
    and `increments` (default knots.INCREMENTS_2D)."""
    base = _base()
    params = dataclasses.replace(base.params, aero=AeroModel(aero_tables(R.tables(ks, increments), increments), kind))
    return Aircraft(params, 8, default_thrust=base.default_thrust, name=base.name,
                    tables_source="f4bif.calibration (in memory)", altitude=base.altitude,
                    nozzle_travel=base.nozzle_travel)
