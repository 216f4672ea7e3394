"""Baselines run through the same outputs and metrics as uvtool (xatlas)."""
