"""A set of voxels as few axis-aligned boxes.

Coordinates are integer voxel indices; voxel (x, y, z) is the unit cube
[x, x+1] x [y, y+1] x [z, z+1] (+z up). The simulator builds its rigid bodies
from these boxes (their hull corners are what touches a floor) and the
manual's 3D view draws them (dissect.manual.model3d), so both see the same
cover of each piece.
"""

from __future__ import annotations

from itertools import permutations

import numpy as np


def _greedy(occ: np.ndarray, order) -> list[tuple[int, int, int, int, int, int]]:
    """Greedy box cover of occ: take the first uncovered voxel (C order of the
    permuted axes), grow along order[2], then order[1], then order[0]."""
    occ = np.transpose(occ, order).copy()
    boxes = []
    n0, n1, n2 = occ.shape
    for a, b, c in np.argwhere(occ):
        if not occ[a, b, c]:
            continue
        c1 = c + 1
        while c1 < n2 and occ[a, b, c1]:
            c1 += 1
        b1 = b + 1
        while b1 < n1 and occ[a, b1, c:c1].all():
            b1 += 1
        a1 = a + 1
        while a1 < n0 and occ[a1, b:b1, c:c1].all():
            a1 += 1
        occ[a:a1, b:b1, c:c1] = False
        lo, hi = np.empty(3, int), np.empty(3, int)
        lo[list(order)] = (a, b, c)
        hi[list(order)] = (a1, b1, c1)
        boxes.append((*lo.tolist(), *hi.tolist()))
    return boxes


def merge_boxes(voxels: np.ndarray) -> np.ndarray:
    """(n, 3) integer voxels -> (m, 2, 3) int boxes [lo, hi) covering exactly
    those voxels without overlap. Greedy merging along each of the six axis
    orders; the order giving the fewest boxes wins (ties: the first order)."""
    voxels = np.asarray(voxels, dtype=np.int64)
    lo = voxels.min(0)
    local = voxels - lo
    occ = np.zeros(tuple(local.max(0) + 1), dtype=bool)
    occ[tuple(local.T)] = True
    best = None
    for order in permutations(range(3)):
        boxes = _greedy(occ, order)
        if best is None or len(boxes) < len(best):
            best = boxes
    arr = np.array(best, dtype=np.int64).reshape(-1, 2, 3)
    return arr + lo[None, None, :]
