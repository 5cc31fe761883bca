"""Small procedural puzzles with known answers, for tests, docs and demos.

Every builder returns a `Puzzle` (see dissect.core.puzzle). Forms after the first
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


# ---------------------------------------------------------------- assemblies of 20-30 pieces
# Large contact networks for the simulator's still tests (tests/test_sim_still.py)
# and benchmark: the piece counts the designer works at. Not puzzles: none
# needs to come apart, only to stand or hang as it is.


def compartment_box_grid(ny: int = 2, nz: int = 2, nx: int = 2) -> np.ndarray:
    """Piece 1 is a box with ny*nz tubes open at +x (walls 1 voxel), each
    holding nx nested-cups modules (nested_cups_grid, 3 pieces each):
    1 + 3 * nx * ny * nz pieces (25 by default, 2925 voxels), generalized
    interlocking."""
    cup = nested_cups_grid()
    g = np.ones((1 + 6 * nx, 1 + 7 * ny, 1 + 7 * nz), np.int32)
    pid = 2
    for iy in range(ny):
        for iz in range(nz):
            for ix in range(nx):
                x0, y0, z0 = 1 + 6 * ix, 1 + 7 * iy, 1 + 7 * iz
                g[x0 : x0 + 6, y0 : y0 + 6, z0 : z0 + 6] = cup + (pid - 1)
                pid += 3
    return g


def bar_stack_grid(layers: int = 5, bars: int = 5) -> np.ndarray:
    """A cube of `bars` voxels a side built of layers x bars bars (bars x 1 x
    1 voxels), each layer crossing the one below (along x, then y, ...):
    stands on a table by its weight alone, 25 pieces by default."""
    g = np.zeros((bars, bars, layers), np.int32)
    pid = 1
    for z in range(layers):
        for i in range(bars):
            if z % 2 == 0:
                g[:, i, z] = pid
            else:
                g[i, :, z] = pid
            pid += 1
    return g


def brick_wall_grid(courses: int = 5, bricks: int = 5, depth: int = 2) -> np.ndarray:
    """A running-bond wall: `courses` courses of bricks 2 x depth x 1 voxels,
    every other course offset by one voxel, with half bricks at its ends:
    courses * bricks + courses // 2 pieces (27 by default); stands on a table."""
    g = np.zeros((2 * bricks, depth, courses), np.int32)
    pid = 1
    for z in range(courses):
        x = 0
        if z % 2:
            g[0, :, z] = pid
            pid += 1
            x = 1
        while x < 2 * bricks:
            g[x : x + 2, :, z] = pid
            pid += 1
            x += 2
    return g


def caged_blocks_grid(nx: int = 2, ny: int = 3, nz: int = 4, block: int = 2) -> np.ndarray:
    """Piece 1 is a closed cage (walls 1 voxel) around nx * ny * nz cubic
    blocks of `block` voxels (25 pieces by default): every block is held by
    the geometry alone, in the hand or on a table."""
    g = np.ones((nx * block + 2, ny * block + 2, nz * block + 2), np.int32)
    pid = 2
    for ix, iy, iz in np.ndindex(nx, ny, nz):
        x, y, z = 1 + ix * block, 1 + iy * block, 1 + iz * block
        g[x : x + block, y : y + block, z : z + block] = pid
        pid += 1
    return g


def column_cube_grid(n: int = 5) -> np.ndarray:
    """An n^3 cube cut into n * n vertical columns (1 x 1 x n voxels): 25 by
    default; stands on a table; in the hand only the fit holds the columns."""
    g = np.zeros((n, n, n), np.int32)
    for i, (x, y) in enumerate(np.ndindex(n, n)):
        g[x, y, :] = i + 1
    return g


LARGE_ASSEMBLIES = {
    "compartments": compartment_box_grid,
    "bar-stack": bar_stack_grid,
    "brick-wall": brick_wall_grid,
    "caged-blocks": caged_blocks_grid,
    "column-cube": column_cube_grid,
}
