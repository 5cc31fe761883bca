"""Rigid-body geometry of one piece: its boxes and mass properties.

numpy and scipy, no physics engine. Coordinates are the form's voxel grid (voxel
(x, y, z) is the cube [x, x+1] x [y, y+1] x [z, z+1], +z up) unless a name
says `_mm`; masses are in kg.

* `merge_boxes` (dissect.core.boxes, shared with the manual's 3D view)
  covers a piece's voxels with few axis-aligned boxes (their hull corners
  are what touches a floor; the pictures draw them).
* `mass_properties` gives mass, centroid and inertia tensor from the voxels
  themselves, not from the boxes, so they are exact.

The faces between pieces (where they touch and where the fit presses) are
`dissect.core.faces`, shared with the static check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.boxes import merge_boxes

__all__ = ["MassProperties", "mass_properties", "merge_boxes"]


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
