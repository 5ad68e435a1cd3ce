"""optimization.app."""
