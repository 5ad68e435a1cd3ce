"""tpp.plane."""
