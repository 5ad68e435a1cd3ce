"""tpp.cspace."""
