"""Two-parameter continuation: fold and Hopf curves with cusp, Bogdanov-Takens, zero-Hopf, generalised and double Hopf points."""

from .curves import CurveStartError, continue_fold, continue_hopf
from .fold import FoldProblem
from .hopf import HopfProblem

__all__ = ["CurveStartError", "continue_fold", "continue_hopf", "FoldProblem", "HopfProblem"]
