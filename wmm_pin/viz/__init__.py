"""Figures and Meshcat views; the only part of :mod:`wmm_pin` that imports a plotting library."""
