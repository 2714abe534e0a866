"""Basins of attraction at scale: samples of initial conditions, trajectories measured chunk by chunk against
known attractors (equilibria and periodic orbits), labels with new attractors found by clustering, and the
distribution of chunks over a Dask cluster."""

from f4bif.basins.attractors import Attractor, cycle_attractor, equilibrium_attractor
from f4bif.basins.classify import (DEPARTED, UNSETTLED, BasinSettings, ChunkMeasures, Labels, assign_labels,
                                   measure_chunk)
from f4bif.basins.samples import grid_samples, sobol_samples

__all__ = ["Attractor", "BasinSettings", "ChunkMeasures", "DEPARTED", "Labels", "UNSETTLED", "assign_labels",
           "cycle_attractor", "equilibrium_attractor", "grid_samples", "measure_chunk", "sobol_samples"]
