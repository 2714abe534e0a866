"""Generic numerical continuation: equilibria, special points, branch switching, discovery, codim-2."""

from .system import ODESystem, complex_step_jacobian
from .types import Branch, PeriodicBranch, PointStatus, PointType, SpecialPoint

__all__ = ["ODESystem", "complex_step_jacobian", "Branch", "PeriodicBranch", "PointStatus", "PointType",
           "SpecialPoint"]
