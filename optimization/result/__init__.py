"""optimization.result.plane."""
