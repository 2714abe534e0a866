"""Input and output: case-file schema and validation, HDF5 results, schedule files, special-point tables."""
