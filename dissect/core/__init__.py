"""The shared core every layer builds on: errors, atomic output, progress, deterministic JSON, the
puzzle model, voxel grids, blocking graphs and the checker.
"""
