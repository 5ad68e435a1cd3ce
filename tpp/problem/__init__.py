"""tpp.problem."""
