"""The scene of one test: a form's pieces in the engine, with a floor, a
blanket, a table or a hand (plain Python around sim/engine.py).

`add_pieces(R, t)` puts the assembly in the world: a form point x (voxel
units) goes to R @ (x * voxel_mm) + t millimetres, and `piece_poses()`
returns, per piece, the same kind of transform as it is now, so an
undisturbed piece keeps (R, t) and a moved one drifts from it. World +z is
up; millimetres, kilograms, seconds.

The driven body (a hand holding the largest piece, or a table) follows the
path `drive` gives it exactly, whatever the pieces do: in the engine it is
kinematic (infinitely heavy). The blanket is a light rigid sheet (a share of
the puzzle's mass) that moves only vertically on a spring-damper, the
blanket's give, with a hard floor under it (docs/sim.md, "Floors and the
table").
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from . import engine
from .engine import G_MM_S2
from .model import FormModel

TABLE = -1  # the body id of the table (pieces are 0..n-1)
TABLE_HALF_THICKNESS_MM = 10.0  # the table's pose is its centre, its top this far above


def quat_from_matrix(R: np.ndarray) -> list[float]:
    """(x, y, z, w) of a rotation matrix (scipy's and pybullet's order)."""
    return Rotation.from_matrix(np.asarray(R, float)).as_quat().tolist()


def matrix_from_quat(q) -> np.ndarray:
    """Rotation matrix of an (x, y, z, w) quaternion."""
    return Rotation.from_quat(np.asarray(q, float)).as_matrix()


class World:
    """One form in the engine, with its platform and driven body."""

    def __init__(self, model: FormModel, time_step_s: float | None = None):
        self.model = model
        self.params = p = model.params
        self.dt = float(time_step_s or p.time_step_s)
        self.t = 0.0
        v = model.voxel_mm
        n = len(model.bodies)
        self.index = {b.pid: i for i, b in enumerate(model.bodies)}
        self.cent = np.array([b.mass.centroid * v for b in model.bodies], float).reshape(n, 3)
        self.inv_m = np.array([1.0 / b.mass.mass_kg for b in model.bodies])
        self.Iinv = np.stack([np.linalg.inv(b.mass.inertia_kg_mm2) for b in model.bodies])
        self.kinematic = np.zeros(n, np.bool_)
        self.x = self.cent.copy()
        self.q = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (n, 1))
        self.v = np.zeros((n, 3))
        self.w = np.zeros((n, 3))
        g = model.groups
        self.g = g
        self.g_centre_mm = g.centre * v
        self.point_mm = g.point * v
        self.point_group = np.repeat(np.arange(len(g)), np.diff(g.point_start)).astype(np.int64)
        self.fit_mn = model.fit_limits_mn()
        starts = np.zeros(n + 1, np.int64)
        starts[1:] = np.cumsum([len(b.corners) for b in model.bodies])
        self.corner_start = starts
        self.corner_rel = (
            np.concatenate([b.corners * v - c for b, c in zip(model.bodies, self.cent)])
            if n
            else np.zeros((0, 3))
        )
        self.lam_n = np.zeros(len(g.point))
        self.lam_f = np.zeros((len(g), 2))
        self.lam_cn = np.zeros(len(self.corner_rel))
        self.lam_cf = np.zeros((len(self.corner_rel), 2))
        self.plane_kind = engine.NO_PLANE
        self.plane = np.zeros(4)  # z of the platform's top, its velocity
        self.sheet = np.zeros(6)
        self.driven = None  # TABLE or a piece index
        self.table_xy = np.zeros(2)
        self.stats = np.zeros(4)
        self.release_cos = np.cos(np.radians(np.asarray(p.fit_release_deg, float)))
        self.release_vox = np.asarray(p.fit_release_vox, float)
        self.gravity = G_MM_S2  # mm/s^2, pulling along -z
        self.force = np.zeros((n, 3))  # external forces (mN) for the next step, then cleared

    # ------------------------------------------------------------ building
    def add_pieces(self, R: np.ndarray, t_mm: np.ndarray) -> None:
        R = np.asarray(R, float)
        xyzw = quat_from_matrix(R)
        self.q[:] = [xyzw[3], xyzw[0], xyzw[1], xyzw[2]]
        self.x = self.cent @ R.T + np.asarray(t_mm, float)

    def add_hard_floor(self, z_mm: float = 0.0) -> None:
        """A rigid floor with its top at z_mm."""
        self.plane_kind = engine.FLOOR
        self.plane[:] = [z_mm, 0.0, 0.0, 0.0]

    def add_soft_floor(self, footprint_mm2: float, z_mm: float = 0.0) -> None:
        """A blanket on a hard floor, its top at z_mm: a light sheet (a share of
        the puzzle's mass) that moves only along z, on a spring-damper per m^2
        of the object's footprint (stiffer damping while it springs back),
        with the floor `blanket_thickness_mm` under it."""
        p = self.params
        area_m2 = footprint_mm2 * 1e-6
        # N/m = mN/mm and N s/m = mN s/mm: the engine's units already
        self.plane_kind = engine.SHEET
        self.plane[:] = [z_mm, 0.0, 0.0, 0.0]
        self.sheet[:] = [
            p.blanket_sheet_mass_ratio * self.model.total_mass,
            p.blanket_stiffness_pa_per_m * area_m2,
            p.blanket_damping_pa_s_per_m * area_m2,
            p.blanket_rebound_damping_pa_s_per_m * area_m2,
            z_mm
            + p.blanket_sheet_mass_ratio
            * self.model.total_mass
            * G_MM_S2
            / (p.blanket_stiffness_pa_per_m * area_m2),  # at rest the sheet sinks under its weight
            z_mm - p.blanket_thickness_mm,
        ]
        self.plane[0] = z_mm

    def add_table(self, size_mm: float, top_z_mm: float) -> int:
        """A rigid table top at top_z_mm, moved by `drive` (its pose is its centre)."""
        self.plane_kind = engine.TABLE
        self.plane[:] = [top_z_mm, 0.0, 0.0, 0.0]
        self.driven = TABLE
        self.table_size = size_mm
        return TABLE

    def hold(self, pid: int) -> int:
        """Make piece pid the held one: it follows `drive` whatever the others do."""
        i = self.index[pid]
        self.kinematic[i] = True
        self.driven = i
        return i

    # ------------------------------------------------------------ running
    def drive(self, pos_mm, vel_mm_s, orn) -> None:
        """Before a step: put the driven body where the motion says, with that velocity."""
        pos, vel = np.asarray(pos_mm, float), np.asarray(vel_mm_s, float)
        if self.driven == TABLE:
            self.table_xy = pos[:2].copy()
            self.plane[0] = pos[2] + TABLE_HALF_THICKNESS_MM
            self.plane[1:4] = vel
        else:
            i = self.driven
            x, y, z, w = orn
            self.q[i] = [w, x, y, z]
            self.x[i] = pos
            self.v[i] = vel
            self.w[i] = 0.0

    def apply_force(self, pid: int, force_mn) -> None:
        """An external force on piece pid's centroid during the next step (mN)."""
        self.force[self.index[pid]] += np.asarray(force_mn, float)

    def step(self) -> None:
        p = self.params
        if self.force.any():
            free = ~self.kinematic
            self.v[free] += self.force[free] * (self.dt * self.inv_m[free, None])
            self.force[:] = 0.0
        engine.step(
            self.x,
            self.q,
            self.v,
            self.w,
            self.inv_m,
            self.Iinv,
            self.cent,
            self.kinematic,
            self.g.lo,
            self.g.hi,
            self.g.axis,
            self.g_centre_mm,
            self.g.clamped,
            self.fit_mn,
            self.g.point_start,
            self.point_group,
            self.point_mm,
            self.g.point,
            self.g.face_start,
            self.g.face_uv,
            self.g.win_origin,
            self.g.win_shape,
            self.g.win_start,
            self.g.win,
            self.corner_start,
            self.corner_rel,
            self.plane_kind,
            self.plane,
            self.sheet,
            self.lam_n,
            self.lam_f,
            self.lam_cn,
            self.lam_cf,
            self.dt,
            float(self.gravity),
            float(self.model.voxel_mm),
            float(p.friction),
            float(p.restitution),
            self.release_vox,
            self.release_cos,
            int(p.solver_iterations),
            int(p.position_iterations),
            self.stats,
        )
        self.t += self.dt

    def set_velocity(self, v_mm_s) -> None:
        """Give every free piece the same linear velocity (a falling assembly)."""
        self.v[~self.kinematic] = np.asarray(v_mm_s, float)

    def quat(self, bid: int) -> list[float]:
        """(x, y, z, w) of a body (the table: none, it does not turn)."""
        if bid == TABLE:
            return [0.0, 0.0, 0.0, 1.0]
        w, x, y, z = self.q[bid]
        return [x, y, z, w]

    def body_pose(self, bid: int) -> tuple[np.ndarray, np.ndarray]:
        """(centre mm, rotation): a piece's centroid, or the table's centre."""
        if bid == TABLE:
            return (
                np.array([*self.table_xy, self.plane[0] - TABLE_HALF_THICKNESS_MM]),
                np.eye(3),
            )
        return self.x[bid].copy(), matrix_from_quat(self.quat(bid))

    def piece_poses(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """pid -> (R, t_mm): the piece maps form point x (voxels) to R @ (x*voxel_mm) + t."""
        xyzw = self.q[:, [1, 2, 3, 0]]
        Rs = Rotation.from_quat(xyzw).as_matrix()
        out = {}
        for b, i in self.index.items():
            R = Rs[i]
            out[b] = (R, self.x[i] - R @ self.cent[i])
        return out

    def energy_uj(self) -> float:
        """Kinetic plus gravitational energy of the free pieces, kg mm^2/s^2 (uJ),
        relative to z = 0 (the energy audit of docs/sim.md)."""
        e = 0.0
        Rs = Rotation.from_quat(self.q[:, [1, 2, 3, 0]]).as_matrix()
        for b in self.model.bodies:
            i = self.index[b.pid]
            if self.kinematic[i]:
                continue
            m = b.mass.mass_kg
            Iw = Rs[i] @ b.mass.inertia_kg_mm2 @ Rs[i].T
            e += 0.5 * m * self.v[i] @ self.v[i] + 0.5 * self.w[i] @ Iw @ self.w[i]
            e += m * G_MM_S2 * self.x[i, 2]
        return float(e)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
