"""Topological path planning (TPP, TPP*) and PRM on occupancy grids for the SCARA's tool point."""

from tpp.errors import NoPathError, ScenarioError, TppError

__all__ = ["NoPathError", "ScenarioError", "TppError"]
