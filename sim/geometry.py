"""Rigid-body geometry of one piece: its boxes and mass properties.

numpy and scipy, no physics engine. Coordinates are the form's voxel grid (voxel
(x, y, z) is the cube [x, x+1] x [y, y+1] x [z, z+1], +z up) unless a name
says `_mm`; masses are in kg.

* `merge_boxes` covers a piece's voxels with few axis-aligned boxes (their
  hull corners are what touches a floor; the pictures draw them).
* `mass_properties` gives mass, centroid and inertia tensor from the voxels
  themselves, not from the boxes, so they are exact.

The faces between pieces (where they touch and where the fit presses) are
`dissect.core.faces`, shared with the static check.
"""

from __future__ import annotations

from dataclasses import dataclass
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


@dataclass
class MassProperties:
    mass_kg: float
    centroid: np.ndarray  # (3,) voxel units, form frame
    inertia_kg_mm2: np.ndarray  # (3, 3) about the centroid, form axes, kg*mm^2
    volume_mm3: float


def mass_properties(voxels: np.ndarray, voxel_mm: float, density_g_cm3: float) -> MassProperties:
    """Exact mass, centroid and inertia of a union of unit cubes (solid, uniform density)."""
    centres = np.asarray(voxels, float) + 0.5
    n = len(centres)
    vol_mm3 = n * voxel_mm**3
    mass = density_g_cm3 * vol_mm3 / 1000.0 / 1000.0  # g/cm^3 * cm^3 -> g -> kg
    c = centres.mean(0)
    r = (centres - c) * voxel_mm
    m1 = mass / n
    inertia = m1 * ((r * r).sum() * np.eye(3) - r.T @ r)
    inertia += mass * voxel_mm**2 / 6.0 * np.eye(3)  # each cube about its own centre
    return MassProperties(mass, c, inertia, vol_mm3)
