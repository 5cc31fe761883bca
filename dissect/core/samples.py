"""Small procedural puzzles with known answers, for tests, docs and demos.

Every builder returns a `Puzzle` (see solver.puzzle). Forms after the first
are the same assembly under a proper rotation, so placements with non-trivial
rotations are exercised without needing the solver.
"""

from __future__ import annotations

import numpy as np

from .grid import DIR_NAMES, DIR_VECTORS, ROTATIONS
from .puzzle import Puzzle, from_label_grids


def nested_cups_grid() -> np.ndarray:
    """6x6x6, three pieces, generalized interlocking:
    1 = block, in 2 = cup open to +z, in 3 = cup open to +x whose roof holds
    the block down. {1, 2} slides out along +x only; 1 alone is immobile.
    Disassembly: 3 along -x, then 1 along +z."""
    g = np.full((6, 6, 6), 3, dtype=np.int32)
    g[1:6, 1:5, 1:5] = 2  # inner cup fills the outer cup's cavity
    g[2:5, 2:4, 2:5] = 1  # block in the inner cup's cavity (open at z = 4)
    return g


NESTED_CUPS_DISASSEMBLY = [(3, "-x"), (1, "+z")]


def two_slabs_grid() -> np.ndarray:
    """4x4x2: slab 1 under slab 2. Not interlocking: 14 of 15 direction pairs violate."""
    g = np.ones((4, 4, 2), dtype=np.int32)
    g[:, :, 1] = 2
    return g


def slabs_grid(n: int = 3, size: int = 6) -> np.ndarray:
    """A size^3 cube cut into n horizontal slabs (ids 1..n bottom to top)."""
    g = np.zeros((size, size, size), dtype=np.int32)
    for z in range(size):
        g[:, :, z] = 1 + (z * n) // size
    return g


def blocks_grid(size: int = 4) -> np.ndarray:
    """A size^3 cube cut into 2x2x2 = 8 equal blocks."""
    h = size // 2
    g = np.zeros((size, size, size), dtype=np.int32)
    for i, (x, y, z) in enumerate(np.ndindex(2, 2, 2)):
        g[x * h : (x + 1) * h, y * h : (y + 1) * h, z * h : (z + 1) * h] = i + 1
    return g


def pair_moves_in_two_grid() -> np.ndarray:
    """3x3x3, four pieces, found by a random search (seed 0, 2,290 random
    partitions): every single piece is free along at most one direction
    (1: none, 2: +y, 3: -z, 4: +z) yet the pair {2, 3} moves along both +y
    and -z (and {1, 4} along -y and +z). A per-piece test calls it steady;
    the exact test does not."""
    return np.array(
        [
            [[1, 1, 1], [3, 4, 4], [3, 2, 4]],
            [[3, 1, 4], [3, 4, 4], [2, 2, 4]],
            [[2, 1, 4], [2, 1, 4], [2, 1, 1]],
        ],
        dtype=np.int32,
    )


def rotate_grid(g: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The grid under a proper axis rotation R, shifted back to start at 0."""
    idx = np.argwhere(g > 0)
    full = np.argwhere(np.ones(g.shape, bool))
    rf = full @ R.T
    lo = rf.min(0)
    dims = tuple(int(v) for v in rf.max(0) - lo + 1)
    out = np.zeros(dims, dtype=g.dtype)
    r = idx @ R.T - lo
    out[tuple(r.T)] = g[tuple(idx.T)]
    return out


def rotate_direction_name(R: np.ndarray, name: str) -> str:
    v = R @ DIR_VECTORS[DIR_NAMES.index(name)]
    return DIR_NAMES[int(np.flatnonzero((DIR_VECTORS == v).all(1))[0])]


def make_puzzle(
    grid: np.ndarray,
    disassembly=None,
    name: str = "form",
    forms: int = 1,
    rotation_index: int = 9,
    voxel_size_mm: float = 10.0,
) -> Puzzle:
    """A puzzle from one labelled grid; extra forms are the grid rotated by
    ROTATIONS[rotation_index] (repeatedly), with the disassembly rotated too."""
    grids, names, dis = (
        [grid.astype(np.int32)],
        [name if forms == 1 else f"{name}_a"],
        [list(disassembly or [])],
    )
    R = ROTATIONS[rotation_index]
    for k in range(1, forms):
        Rk = np.linalg.matrix_power(R, k)
        grids.append(rotate_grid(grid, Rk))
        names.append(f"{name}_{'abcdefgh'[k]}")
        dis.append([(p, rotate_direction_name(Rk, d)) for p, d in (disassembly or [])])
    return from_label_grids(
        grids, names, voxel_size_mm=voxel_size_mm, disassembly=dis, meta={"sample": name}
    )


def nested_cups(forms: int = 2, voxel_size_mm: float = 10.0) -> Puzzle:
    return make_puzzle(
        nested_cups_grid(), NESTED_CUPS_DISASSEMBLY, "cups", forms, voxel_size_mm=voxel_size_mm
    )


def two_slabs() -> Puzzle:
    return make_puzzle(two_slabs_grid(), [(2, "+z")], "slabs")


def greedy_order(grid: np.ndarray):
    from .blocking import greedy_disassembly

    ids = sorted(set(np.unique(grid).tolist()) - {0})
    return greedy_disassembly(grid, ids)
