"""Procedural puzzles for testing and benchmarking the manual (any number of
pieces, a valid disassembly order, no solver needed). They are not
interlocking; dissect.core.samples.nested_cups() is the small interlocking one.
"""

from __future__ import annotations

import numpy as np

from dissect.core.grid import DIR_NAMES
from dissect.core.puzzle import Puzzle, from_label_grids
from dissect.core.samples import make_puzzle


def peeled_grid(n_pieces: int = 25, size=(8, 8, 8), seed: int = 0):
    """A box cut by peeling slabs off its sides: each slab (1 voxel thick)
    is split into up to 3 box pieces that slide out through that side.
    Returns (labels, disassembly [(piece, direction)]) with the outer pieces
    removed first. Raises ValueError if the box is too small for n_pieces."""
    rng = np.random.default_rng(seed)
    grid = np.zeros(tuple(size), np.int32)
    lo, hi = np.zeros(3, int), np.array(size, int)
    cuts: list[tuple[np.ndarray, np.ndarray, int]] = []  # (lo, hi, direction index) per piece
    while len(cuts) < n_pieces - 1:
        sides = [d for d in range(6) if hi[d // 2] - lo[d // 2] >= 2]
        if not sides:
            raise ValueError(f"a {size} box cannot be peeled into {n_pieces} pieces")
        d = int(rng.choice(sides))
        ax = d // 2
        s_lo, s_hi = lo.copy(), hi.copy()
        if d % 2 == 0:
            s_lo[ax] = hi[ax] - 1
            hi[ax] -= 1
        else:
            s_hi[ax] = lo[ax] + 1
            lo[ax] += 1
        # split the slab along one of its two other axes into k parts
        other = [a for a in range(3) if a != ax]
        split = int(rng.choice(other))
        width = s_hi[split] - s_lo[split]
        k = int(min(rng.integers(1, 4), width, n_pieces - 1 - len(cuts)))
        edges = np.sort(rng.choice(np.arange(1, width), size=k - 1, replace=False)) if k > 1 else []
        bounds = [0, *[int(e) for e in edges], int(width)]
        for a, b in zip(bounds[:-1], bounds[1:]):
            p_lo, p_hi = s_lo.copy(), s_hi.copy()
            p_lo[split], p_hi[split] = s_lo[split] + a, s_lo[split] + b
            cuts.append((p_lo, p_hi, d))
    ids = rng.permutation(n_pieces) + 1
    order = []
    for (p_lo, p_hi, d), pid in zip(cuts, ids[:-1]):
        grid[p_lo[0] : p_hi[0], p_lo[1] : p_hi[1], p_lo[2] : p_hi[2]] = pid
        order.append((int(pid), DIR_NAMES[d]))
    grid[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = ids[-1]
    return grid, order


def peeled(
    n_pieces: int = 25, size=(8, 8, 8), forms: int = 2, seed: int = 0, voxel_size_mm: float = 10.0
) -> Puzzle:
    """A peeled box as a puzzle; extra forms are the box rotated (dissect.core.samples.make_puzzle)."""
    grid, order = peeled_grid(n_pieces, size, seed)
    return make_puzzle(grid, order, f"peeled{n_pieces}", forms, voxel_size_mm=voxel_size_mm)


def stack_and_row(n: int = 3, side: int = 4) -> Puzzle:
    """Two genuinely different forms of n square slabs (side x side x 1):
    'stack' lies them on top of each other, 'row' stands them up side by side
    along y. Stack comes apart from the top (+z), row from the +y end."""
    stack = np.zeros((side, side, n), np.int32)
    row = np.zeros((side, n, side), np.int32)
    for i in range(n):
        stack[:, :, i] = i + 1
        row[:, i, :] = i + 1
    dis = [[(i, "+z") for i in range(n, 1, -1)], [(i, "+y") for i in range(n, 1, -1)]]
    return from_label_grids(
        [stack, row],
        ["stack", "row"],
        voxel_size_mm=8.0,
        disassembly=dis,
        meta={"sample": "stack_and_row"},
    )
