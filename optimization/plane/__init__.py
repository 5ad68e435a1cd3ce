"""optimization.plane."""
