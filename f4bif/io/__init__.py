"""Input and output: case-file schema and validation (`CaseError`), HDF5 results, special-point tables."""

from f4bif.io.errors import CaseError

__all__ = ["CaseError"]
