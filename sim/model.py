"""From a puzzle form to the bodies the simulator builds (plain data, no engine).

`SimParams` holds every physical and numerical parameter with its unit and
default (docs/sim.md says where each default comes from). `build_form`
turns one form into a `FormModel`: per piece its voxel boxes, exact mass
properties and convex-hull corners, and the face groups between pieces
(dissect.core.faces), with the snug fit's friction on the clamped ones.
Lengths are in millimetres (the engine's unit, see sim/engine.py) unless a
name says `_vox`, masses in kg, forces in mN (kg*mm/s^2).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from dissect.core.faces import FaceGroups, face_groups, hull_corners
from dissect.core.protocol import Protocol

from .geometry import MassProperties, mass_properties, merge_boxes

# The tests' protocol and the print's physics are declared once, in
# dissect.core.protocol (friction: the middle of the 0.12-0.38 measured for
# FDM-printed PLA, docs/sim.md); SimParams takes its defaults from there.
_P = Protocol()
DEFAULT_FRICTION = _P.friction
PLA_DENSITY_G_CM3 = _P.density_g_cm3


@dataclass(frozen=True)
class SimParams:
    """Physical and numerical parameters (units in the names)."""

    friction: float = DEFAULT_FRICTION  # Coulomb coefficient of every contact pair
    density_g_cm3: float = PLA_DENSITY_G_CM3
    restitution: float = 0.2  # of a piece landing on the hard floor or the table
    fit_pressure_kpa: float = (
        _P.fit_pressure_kpa
    )  # snug-fit pressure on clamped faces (docs/sim.md)
    # The fit's friction lets go when a group of faces opens along its normal
    # (voxels) or the two pieces turn against each other (degrees): from the
    # first value on it holds less, from the second on not at all.
    fit_release_vox: tuple = (0.05, 0.15)
    fit_release_deg: tuple = (5.0, 10.0)
    time_step_s: float = 1.0 / 1000.0
    solver_iterations: int = 60  # sweeps per step at most (warm-started; most steps need few)
    position_iterations: int = 10  # sweeps of the penetration pass
    # shake
    shake_hz: float = _P.shake_hz
    shake_amplitude_mm: float = _P.shake_amplitude_mm
    shake_seconds: float = 2.0  # per axis
    settle_s: float = 0.4  # at most, after the shaking, before the verdict
    # drop
    drop_height_m: float = _P.drop_height_m
    drops: int = 8
    drop_settle_s: float = 0.8  # at most, after the impact
    # soft floor: a folded blanket on a hard floor, per m^2 of footprint. A
    # solid puzzle of 52-75 kg/m^2 of footprint from 80 cm: peak 43-34 g,
    # stopped within 19.5-25 mm, no bounce (docs/sim.md, "Floors and the table")
    blanket_stiffness_pa_per_m: float = _P.blanket_stiffness_pa_per_m
    blanket_damping_pa_s_per_m: float = _P.blanket_damping_pa_s_per_m  # while it is squeezed
    blanket_rebound_damping_pa_s_per_m: float = (
        3.0e4  # while it springs back: a blanket hardly bounces
    )
    blanket_thickness_mm: float = _P.blanket_thickness_mm
    blanket_sheet_mass_ratio: float = (
        0.01  # the blanket's top layer that moves with the object, x its mass
    )
    # verdict and early stops
    tol_voxels: float = 0.25
    tol_degrees: float = 5.0
    rest_speed_mm_s: float = 20.0  # slower than this (and the verdict steady for 0.1 s): at rest
    broken_voxels: float = 2.0  # a piece this far off: the test has failed, stop

    def but(self, **kw) -> "SimParams":
        return replace(self, **kw)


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


def build_form(puzzle, k: int, params: SimParams, voxel_mm: float | None = None) -> FormModel:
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
