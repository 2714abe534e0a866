"""Reconstruction of the F-4J-class aerodynamic data set: knot curves, CSV generator and calibration fit."""
