"""From a puzzle form to the bodies the simulator builds (plain data, no engine).

`SimParams` (sim.simparams) holds every physical and numerical parameter. `build_form`
turns one form into a `FormModel`: per piece its voxel boxes, exact mass
properties and convex-hull corners, and the face groups between pieces
(dissect.core.faces), with the snug fit's friction on the clamped ones.
Lengths are in millimetres (the engine's unit, see sim/engine.py) unless a
name says `_vox`, masses in kg, forces in mN (kg*mm/s^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.faces import FaceGroups, face_groups, hull_corners
from dissect.core.puzzle import Puzzle

from .geometry import MassProperties, mass_properties, merge_boxes
from .simparams import SimParams


@dataclass
class Body:
    """One piece as a rigid body. Its body frame has the form's axes and its
    origin at the centroid."""

    pid: int
    voxels: np.ndarray  # (n, 3) form voxel coordinates
    boxes: np.ndarray  # (m, 2, 3) int, form voxel coordinates [lo, hi)
    mass: MassProperties
    corners: np.ndarray  # (k, 3) voxel coordinates of its convex-hull corners


@dataclass
class FormModel:
    name: str
    voxel_mm: float
    labels: np.ndarray
    bodies: list[Body]
    params: SimParams
    groups: FaceGroups  # the faces between pieces (dissect.core.faces)

    @property
    def ids(self) -> list[int]:
        return [b.pid for b in self.bodies]

    def body(self, pid: int) -> Body:
        return next(b for b in self.bodies if b.pid == pid)

    @property
    def total_mass(self) -> float:
        return float(sum(b.mass.mass_kg for b in self.bodies))

    def largest(self) -> int:
        """Id of the piece with the most voxels (smallest id on ties): the one a hand holds."""
        return max(self.bodies, key=lambda b: (len(b.voxels), -b.pid)).pid

    def fit_limits_mn(self) -> np.ndarray:
        """(groups,) mu * p * area of every clamped group, 0 for the others (mN)."""
        p = self.params
        g = self.groups
        area = g.faces * np.where(g.clamped, 1.0, 0.0)
        return p.friction * pad_force_mn(area, self.voxel_mm, p.fit_pressure_kpa)

    def fit_summary(self) -> dict:
        """Face groups, clamped groups and their area (voxel faces), for the report."""
        g = self.groups
        return {
            "face_groups": len(g),
            "clamped_groups": int(np.count_nonzero(g.clamped)),
            "clamped_area_faces": float(g.faces[g.clamped].sum()),
        }


def pad_force_mn(area_faces, voxel_mm: float, pressure_kpa: float):
    """Force on `area_faces` voxel faces at `pressure_kpa`: kPa x mm^2 = mN."""
    return pressure_kpa * np.asarray(area_faces, float) * voxel_mm**2


def build_form(
    puzzle: Puzzle, k: int, params: SimParams, voxel_mm: float | None = None
) -> FormModel:
    """The bodies of form k of `puzzle` (a dissect.core.puzzle.Puzzle) and its face groups."""
    form = puzzle.forms[k]
    vmm = float(voxel_mm or puzzle.voxel_size_mm)
    labels = np.asarray(form.labels)
    ids = sorted(set(np.unique(labels).tolist()) - {0})
    bodies = []
    for pid in ids:
        vox = np.argwhere(labels == pid)
        mp = mass_properties(vox, vmm, params.density_g_cm3)
        boxes = merge_boxes(vox)
        bodies.append(Body(pid, vox, boxes, mp, hull_corners(boxes)))
    return FormModel(form.name, vmm, labels, bodies, params, face_groups(labels, ids))
