"""optimization.core."""
