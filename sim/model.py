"""From a puzzle form to the bodies the simulator builds (plain data, no engine).

`SimParams` holds every physical and numerical parameter with its unit and
default (docs/sim.md says where each default comes from). `build_form`
turns one form into a `FormModel`: per piece its collision boxes, exact mass
properties, body frame and contact stiffness, and the snug fit's friction
patches (sim/fit.py) on the faces the geometry keeps pressed. Lengths are in
millimetres (the engine's unit, see sim/world.py) unless a name says `_vox`,
masses in kg, forces in mN (kg*mm/s^2), stiffnesses in N/m (= mN/mm).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .fit import FitPads, build_fit, pad_force_mn  # noqa: F401 - pad_force_mn is part of the model API
from .geometry import (
    MassProperties,
    Pad,
    confined,
    face_windows,
    fit_pads,
    mass_properties,
    merge_boxes,
    touching_pairs,
)

# PLA-on-PLA static friction of FDM prints: 0.12-0.38 depending on how the
# filament lines of the two faces cross (Santana, Lino Alves, Sabino Netto,
# Proc. IMechE Part L, 2020, doi:10.1177/1464420720978997, inclined-plane tests).
# 0.25 is the middle of that range.
DEFAULT_FRICTION = 0.25
PLA_DENSITY_G_CM3 = 1.24


@dataclass(frozen=True)
class SimParams:
    """Physical and numerical parameters (units in the names)."""

    friction: float = DEFAULT_FRICTION  # Coulomb coefficient of every contact pair
    density_g_cm3: float = PLA_DENSITY_G_CM3
    restitution: float = 0.2  # piece-floor; piece-piece is its square
    fit_pressure_kpa: float = 30.0  # snug-fit contact pressure on confined faces (docs/sim.md)
    clearance_vox: float = 0.01  # gap between the boxes of touching pieces
    pad_max_side: int = 2  # a fit pad covers at most 2 x 2 shared faces
    # The fit's friction patches (sim/fit.py) let go when a pad opens along its
    # normal (voxels) or the two pieces turn against each other (degrees):
    # from the first value on they press less, from the second on not at all.
    fit_release_vox: tuple = (0.05, 0.15)
    fit_release_deg: tuple = (5.0, 10.0)
    fit_window_vox: int = 2  # how far a pad's overlap with the other piece is tracked
    # Each step the patches apply this fraction of the deadbeat correction
    # (1 = all of it; with Bullet's own contact friction acting on the same
    # motion in the same step, 1 overshoots and keeps pieces jittering), and
    # a sticking patch's rest position creeps after the pieces with this time
    # constant (relaxes stresses locked in by settling; docs/sim.md).
    fit_gain: float = 0.5
    fit_creep_s: float = 0.2
    fit_creep_below: float = 0.1  # ... while it carries less than this fraction of its limit
    # Contacts are spring-dampers: a piece of mass m has stiffness m*omega^2
    # per contact point (docs/sim.md, "stiffness").
    contact_omega_rad_s: float = 1000.0
    contact_damping_ratio: float = 0.5
    hard_floor_damping_n_s_per_m: float = 2000.0  # per point: a 0.3 kg landing stops in ~1 ms
    time_step_s: float = 1.0 / 1000.0
    solver_iterations: int = 30
    solver_residual: float = 1e-7  # (mm/s)^2: stop iterating below this squared velocity error
    # shake
    shake_hz: float = 5.0
    shake_amplitude_mm: float = 10.0
    shake_seconds: float = 2.0  # per axis
    settle_s: float = 0.4  # at most, after the shaking, before the verdict
    # drop
    drop_height_m: float = 0.8
    drops: int = 8
    drop_settle_s: float = 0.8  # at most, after the impact
    # soft floor: a folded blanket on a hard floor, per m^2 of footprint. A
    # solid puzzle of 52-75 kg/m^2 of footprint from 80 cm: peak 43-34 g,
    # stopped within 19.5-25 mm, no bounce (docs/sim.md, "Floors and the table")
    blanket_stiffness_pa_per_m: float = 8.0e5
    blanket_damping_pa_s_per_m: float = 5.0e3  # while it is being squeezed
    blanket_rebound_damping_pa_s_per_m: float = (
        3.0e4  # while it springs back: a blanket hardly bounces
    )
    blanket_thickness_mm: float = 25.0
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
    """One piece as a rigid body. The body frame is the principal frame:
    origin at the centroid, axes the columns of `axes` (form frame)."""

    pid: int
    voxels: np.ndarray  # (n, 3) form voxel coordinates
    boxes: np.ndarray  # (m, 2, 3) int, form voxel coordinates [lo, hi)
    mass: MassProperties
    axes: np.ndarray  # (3, 3) proper rotation, principal axes as columns
    inertia_diag: np.ndarray  # (3,) kg*mm^2 about the principal axes
    stiffness: float  # contact stiffness per contact point, N/m
    damping: float  # contact damping per contact point, N s/m


@dataclass
class FormModel:
    name: str
    voxel_mm: float
    labels: np.ndarray
    bodies: list[Body]
    params: SimParams
    pads: list[Pad]  # every patch of shared faces
    confined: np.ndarray  # (len(pads),) bool: the fit keeps it pressed
    fit: FitPads | None  # the confined pads as friction patches (None: no fit)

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

    def fit_summary(self) -> dict:
        """Pads, confined pads and their area (voxel faces), for the report."""
        area = float(sum(p.area for p, c in zip(self.pads, self.confined) if c))
        return {
            "pads": len(self.pads),
            "confined_pads": int(np.count_nonzero(self.confined)),
            "confined_area_faces": area,
        }


def principal_axes(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigen-decomposition of a symmetric inertia tensor as a proper rotation
    (columns = axes, determinant +1, deterministic signs) and the diagonal."""
    w, v = np.linalg.eigh(inertia)
    for i in range(3):
        j = int(np.argmax(np.abs(v[:, i])))
        if v[j, i] < 0:
            v[:, i] = -v[:, i]
    if np.linalg.det(v) < 0:
        v[:, 2] = -v[:, 2]
    return v, w


def _contact_params(mass: float, params: SimParams) -> tuple[float, float]:
    """(stiffness N/m, damping N s/m) per contact point of a piece: m * omega^2,
    the same contact time scale for every piece, and about half of critical
    damping (Bullet puts two pieces' stiffnesses in series and adds dampings)."""
    k = mass * params.contact_omega_rad_s**2
    c = params.contact_damping_ratio * np.sqrt(2.0 * k * mass)
    return float(k), float(c)


def build_form(puzzle, k: int, params: SimParams, voxel_mm: float | None = None) -> FormModel:
    """The bodies of form k of `puzzle` (a solver.puzzle.Puzzle) and its fit."""
    form = puzzle.forms[k]
    vmm = float(voxel_mm or puzzle.voxel_size_mm)
    labels = form.labels
    ids = sorted(set(np.unique(labels).tolist()) - {0})
    bodies = []
    for pid in ids:
        vox = np.argwhere(labels == pid)
        mp = mass_properties(vox, vmm, params.density_g_cm3)
        axes, diag = principal_axes(mp.inertia_kg_mm2)
        stiff, damp = _contact_params(mp.mass_kg, params)
        bodies.append(Body(pid, vox, merge_boxes(vox), mp, axes, diag, stiff, damp))
    pads = fit_pads(labels, max_side=params.pad_max_side)
    conf = confined(labels, pads)
    fit = None
    if params.fit_pressure_kpa > 0 and params.friction > 0 and conf.any():
        kept = [p for p, c in zip(pads, conf) if c]
        held = max(
            range(len(bodies)), key=lambda i: (len(bodies[i].voxels), -bodies[i].pid)
        )  # FormModel.largest
        fit = build_fit(
            bodies,
            kept,
            face_windows(labels, kept, params.fit_window_vox),
            params,
            vmm,
            held,
            touching_pairs(labels),
        )
    return FormModel(form.name, vmm, labels, bodies, params, pads, conf, fit)
