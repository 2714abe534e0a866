"""Generic numerical continuation: equilibria, special points, branch switching, discovery, codim-2."""

from .options import ContinuationOptions, Detection
from .system import ODESystem, complex_step_jacobian
from f4bif.results import Branch, PeriodicBranch, PointStatus, PointType, SpecialPoint

__all__ = ["ContinuationOptions", "Detection", "ODESystem", "complex_step_jacobian", "Branch", "PeriodicBranch",
           "PointStatus", "PointType", "SpecialPoint"]
