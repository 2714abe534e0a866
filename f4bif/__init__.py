"""f4bif: bifurcation analysis and bifurcation tailoring of nonlinear flight dynamics."""

__version__ = "0.1.0"
