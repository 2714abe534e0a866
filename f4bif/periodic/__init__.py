"""Periodic orbits: orthogonal collocation, continuation from Hopf points, Floquet multipliers, LPC/PD/NS."""

from f4bif.periodic.continue_ import continue_periodic
from f4bif.periodic.hopf_start import HopfStart, OrbitStart
from f4bif.periodic.options import PeriodicOptions
from f4bif.periodic.switching import PDStart, pd_start

__all__ = ["continue_periodic", "HopfStart", "OrbitStart", "PDStart", "PeriodicOptions", "pd_start"]
