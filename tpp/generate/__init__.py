"""tpp.generate.plane."""
