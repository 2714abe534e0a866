"""Build the project's `Aircraft` (8th order) over in-memory reconstructed tables, for calibration loops."""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from f4bif.calibration import reconstruct as R
from f4bif.model import Aircraft
from f4bif.model.aero import AeroModel
from f4bif.model.tables import AeroTables, Table1D, Table2D
from f4bif.units import DEG


@lru_cache(maxsize=1)
def _base() -> Aircraft:
    return Aircraft.from_config(order=8, interpolation="cubic")


def aero_tables(tab: dict[str, np.ndarray]) -> AeroTables:
    """The sampled tables of `reconstruct.tables` as the model's AeroTables (radians)."""
    a = R.ALPHA_GRID_DEG * DEG
    out = {}
    for name, v in tab.items():
        if name == "Cl_beta":
            out[name] = Table2D(name, a, R.BETA_GRID_DEG * DEG, np.asarray(v, float))
        else:
            out[name] = Table1D(name, a, np.asarray(v, float))
    return AeroTables("f4bif.calibration (in memory)", out)


def aircraft(ks: dict | None = None, kind: str = "cubic") -> Aircraft:
    """8th-order Aircraft with the packaged mass/geometry and the tables of knot set `ks` (default: shipped)."""
    base = _base()
    params = dataclasses.replace(base.params, aero=AeroModel(aero_tables(R.tables(ks)), kind))
    return Aircraft(params, 8, default_thrust=base.default_thrust, name=base.name,
                    tables_source="f4bif.calibration (in memory)", altitude=base.altitude,
                    nozzle_travel=base.nozzle_travel)
