"""Planners on occupancy grids that options (and reference explorers) are built from."""
