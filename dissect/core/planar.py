"""Planar (2D) puzzles: `"motion": "planar"` in puzzle.json (shared/puzzle-format.md,
"Planar (2D) puzzles").

A planar puzzle is one voxel thick (dims[2] == 1, the tiles lie on a table, +z up),
its pieces move only along +x -x +y -y, generalized interlocking (Tang et al. 2019,
section 4) is tested on the 6 pairs of these four directions, and a voxel is on the
boundary when one of its four in-plane neighbours is outside the shape. Rotations
stay proper 3D rotations that keep the grid one voxel thick (R maps z to +z or -z):
the 4 turns in the plane, and the same 4 after turning the tile over.
"""

from __future__ import annotations

import numpy as np

from .blocking import DIR_PAIRS
from .grid import ROTATIONS, shift

MOTION_KEY = "motion"
PLANAR = "planar"
SPATIAL = "spatial"
MOTIONS = (SPATIAL, PLANAR)

# the tilt of the planar tests (sim/planar.py) and of the designer's hold (solver
# design.planar_steady): beyond the friction angle, so the form slides
TILT_DEG = 30.0
PLANAR_DIRS = (0, 1, 2, 3)  # +x -x +y -y (grid.DIR_NAMES)
PLANAR_PAIRS = [(a, b) for a, b in DIR_PAIRS if a in PLANAR_DIRS and b in PLANAR_DIRS]
# the 8 proper rotations taking z to +-z: 4 turns about z, 4 after a flip
PLANAR_ROTATIONS = np.array([R for R in ROTATIONS if abs(R[2, 2]) == 1])


def is_planar(puzzle) -> bool:
    """True for a puzzle written with "motion": "planar"."""
    return getattr(puzzle, "extra", {}).get(MOTION_KEY) == PLANAR


def directions(planar: bool) -> tuple[int, ...]:
    """The direction indices pieces may move along."""
    return PLANAR_DIRS if planar else tuple(range(6))


def pairs(planar: bool) -> list[tuple[int, int]]:
    """The direction pairs of the generalized-interlocking test (6 or 15)."""
    return PLANAR_PAIRS if planar else DIR_PAIRS


def rotations(planar: bool) -> np.ndarray:
    """The rotations a piece may take between forms (8 or 24)."""
    return PLANAR_ROTATIONS if planar else ROTATIONS


def planar_boundary(mask: np.ndarray) -> np.ndarray:
    """Voxels of mask with one of their four in-plane neighbours outside it
    (the planar rule of shared/tools/verify_puzzle.py)."""
    m = np.asarray(mask).astype(bool)
    inner = m.copy()
    for d in PLANAR_DIRS:
        inner &= shift(m, d, fill=False)
    return m & ~inner


def boundary_of(mask: np.ndarray, planar: bool) -> np.ndarray:
    """The boundary voxels by the puzzle's rule (grid.boundary for spatial puzzles)."""
    from .grid import boundary

    return planar_boundary(mask) if planar else boundary(mask)
