"""tpp.core."""
