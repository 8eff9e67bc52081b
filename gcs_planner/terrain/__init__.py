"""Terrain: height grids, DEM tiles and the synthetic environments."""
