"""Pick-and-place cycles: legs, timing, thermal check, where the time goes, set-points."""
