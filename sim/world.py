"""The pybullet scene: pieces as rigid bodies, floors, the table, the hand.

Units in the engine: millimetres, kilograms, seconds (gravity 9810 mm/s^2);
a force is then in mN and a stiffness in mN/mm = N/m. Bullet's absolute
tolerances (collision margin 0.001, contact breaking threshold 0.02, the
restitution threshold) are tuned for metres; read as millimetres they lie
far below the clearances and fit interferences that matter here, so no
tolerance is what holds a puzzle together.

Each piece is one btRigidBody (maximal coordinates, so the solver warm-starts
its contacts; pybullet's reduced-coordinate multibodies do not, and soft
clamps then drift). Its collision shape holds the merged voxel boxes, inset
by half the clearance. pybullet's createCollisionShapeArray silently keeps
only the first 16 shapes, so each piece is written as a small URDF (a link
with one <collision> per box) and loaded from a temporary directory. Every
contact is a spring-damper (contact stiffness and damping of the two bodies;
Bullet adds the dampings and puts the stiffnesses in series); docs/sim.md
explains the values. The snug fit's friction patches (sim/fit.py) apply
their forces before every step.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager

import numpy as np

from .fit import FitFriction
from .model import Body, FormModel

G_MM_S2 = 9810.0
RIGID = 1e12  # contact stiffness of floors and the table: effectively rigid (series with a piece)


@contextmanager
def quiet():
    """Silence the C library: pybullet prints its build time on stderr and
    URDF warnings on stdout (which would corrupt `--json` output)."""
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


_PB = []


def pybullet():
    """The pybullet module, imported once (quietly)."""
    if not _PB:
        with quiet():
            import pybullet as pb
        _PB.append(pb)
    return _PB[0]


def quat_from_matrix(R: np.ndarray) -> list[float]:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(R, float)).as_quat().tolist()  # x, y, z, w


def matrix_from_quat(q) -> np.ndarray:
    return np.asarray(pybullet().getMatrixFromQuaternion(q), float).reshape(3, 3)


def _rpy(R: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, y, z) of a rotation matrix."""
    import warnings

    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock is harmless here: any valid triple will do
        return Rotation.from_matrix(R).as_euler("xyz")


def piece_boxes_mm(body: Body, model: FormModel) -> list[tuple[np.ndarray, np.ndarray]]:
    """The piece's voxel boxes in form millimetres, inset by half the clearance."""
    v = model.voxel_mm
    half_gap = model.params.clearance_vox / 2
    return [((lo + half_gap) * v, (hi - half_gap) * v) for lo, hi in body.boxes]


def piece_urdf(body: Body, model: FormModel) -> str:
    """URDF text of one piece: link frame = principal frame at the centroid."""
    centre = body.mass.centroid * model.voxel_mm
    r = _rpy(body.axes.T)
    rpy = f"{r[0]:.12g} {r[1]:.12g} {r[2]:.12g}"
    cols = []
    for lo, hi in piece_boxes_mm(body, model):
        c = ((lo + hi) / 2 - centre) @ body.axes  # V^T (c - C): body-frame centre
        s = hi - lo
        cols.append(
            f'<collision><origin xyz="{c[0]:.12g} {c[1]:.12g} {c[2]:.12g}" rpy="{rpy}"/>'
            f'<geometry><box size="{s[0]:.12g} {s[1]:.12g} {s[2]:.12g}"/></geometry></collision>'
        )
    i = body.inertia_diag
    # one element per line: pybullet's URDF reader fails on very long lines
    return "\n".join(
        [
            '<?xml version="1.0"?>',
            f'<robot name="piece{body.pid}">',
            f'<link name="piece{body.pid}">',
            f'<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{body.mass.mass_kg:.12g}"/>'
            f'<inertia ixx="{i[0]:.12g}" ixy="0" ixz="0" iyy="{i[1]:.12g}" iyz="0" izz="{i[2]:.12g}"/></inertial>',
            *cols,
            "</link>",
            "</robot>",
            "",
        ]
    )


class World:
    """One pybullet client (DIRECT, headless) holding one form's pieces.

    `add_pieces(R, t)` puts the assembly in the world: a form point x (voxel
    units) goes to R @ (x * voxel_mm) + t millimetres. `piece_poses()`
    returns, per piece, the same kind of transform as it is now, so an
    undisturbed piece keeps (R, t) and a moved one drifts from it."""

    def __init__(self, model: FormModel, time_step_s: float | None = None):
        pb = pybullet()
        self.pb = pb
        self.model = model
        self.params = model.params
        self.dt = float(time_step_s or self.params.time_step_s)
        self.c = pb.connect(pb.DIRECT)
        self._tmp = tempfile.mkdtemp(prefix="dissect-sim-")
        pb.resetSimulation(physicsClientId=self.c)
        pb.setGravity(0, 0, -G_MM_S2, physicsClientId=self.c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=int(self.params.solver_iterations),
            numSubSteps=0,
            useSplitImpulse=0,  # the pad pressure must be a real impulse: friction uses it
            restitutionVelocityThreshold=100.0,  # mm/s: no bouncing at rest
            deterministicOverlappingPairs=1,
            enableConeFriction=0,  # the classic friction pyramid: cheaper, same verdicts
            solverResidualThreshold=float(self.params.solver_residual),
            enableFileCaching=0,
            physicsClientId=self.c,
        )
        self.f_body = float(np.sqrt(self.params.friction))  # Bullet multiplies the two coefficients
        self.bodies: dict[int, int] = {}
        self.floor_id = None
        self.driven = None  # (body id, mass) of a kinematically driven body
        self.fit = None  # FitFriction once the pieces are in
        self.sheet = None  # the blanket's top sheet (add_soft_floor)
        self.t = 0.0

    # ------------------------------------------------------------ building
    def add_pieces(self, R: np.ndarray, t_mm: np.ndarray) -> None:
        pb, p, v = self.pb, self.params, self.model.voxel_mm
        R = np.asarray(R, float)
        for body in self.model.bodies:
            path = os.path.join(self._tmp, f"piece{body.pid}.urdf")
            with open(path, "w") as fh:
                fh.write(piece_urdf(body, self.model))
            centre = body.mass.centroid * v
            pos = R @ centre + np.asarray(t_mm, float)
            with quiet():
                bid = pb.loadURDF(
                    path,
                    pos.tolist(),
                    quat_from_matrix(R @ body.axes),
                    useMaximalCoordinates=True,
                    flags=pb.URDF_USE_INERTIA_FROM_FILE,
                    physicsClientId=self.c,
                )
            pb.changeDynamics(
                bid,
                -1,
                lateralFriction=self.f_body,
                restitution=p.restitution,
                rollingFriction=0.0,
                spinningFriction=0.0,
                linearDamping=0.0,
                angularDamping=0.0,
                contactStiffness=body.stiffness,
                contactDamping=body.damping,
                activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
                physicsClientId=self.c,
            )
            self.bodies[body.pid] = bid
        if self.model.fit is not None:
            self.fit = FitFriction(self, self.model.fit)

    def _static_box(self, half, centre, friction, restitution, stiffness, damping) -> int:
        pb = self.pb
        s = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half), physicsClientId=self.c)
        bid = pb.createMultiBody(
            0, s, basePosition=list(centre), useMaximalCoordinates=True, physicsClientId=self.c
        )
        pb.changeDynamics(
            bid,
            -1,
            lateralFriction=friction,
            restitution=restitution,
            contactStiffness=stiffness,
            contactDamping=damping,
            physicsClientId=self.c,
        )
        return bid

    def add_hard_floor(self, z_mm: float = 0.0) -> None:
        """A hard floor with its top at z_mm: as stiff as the pieces allow and
        a strong dashpot, so a landing corner stops within about one step."""
        p = self.params
        self.floor_id = self._static_box(
            [3000, 3000, 50],
            [0, 0, z_mm - 50],
            self.f_body,
            1.0,
            RIGID,
            p.hard_floor_damping_n_s_per_m,
        )

    def add_soft_floor(self, footprint_mm2: float, z_mm: float = 0.0) -> None:
        """A blanket on a hard floor, top at z_mm: a rigid 40 mm sheet (what the
        pieces touch; 1 % of the puzzle's mass, moved only along z, see
        _hold_sheet) lying on a spring-damper (soft contact with the ground:
        4 corner points share the stiffness and damping; the damping is
        stronger while the blanket springs back than while it is squeezed).
        Both are per m^2 of the object's footprint. When the blanket is
        squeezed through its thickness the sheet meets the hard floor
        underneath (docs/sim.md, "Floors and the table")."""
        pb, p = self.pb, self.params
        area_m2 = footprint_mm2 * 1e-6
        k = p.blanket_stiffness_pa_per_m * area_m2  # N/m
        c = p.blanket_damping_pa_s_per_m * area_m2  # N s/m
        sheet_h = 40.0
        m_sheet = p.blanket_sheet_mass_ratio * self.model.total_mass
        ground_top = z_mm - sheet_h
        self.floor_id = self._static_box(
            [3000, 3000, 50], [0, 0, ground_top - 50], 1.0, 0.0, k / 4, c / 4
        )
        self._blanket_k, self._blanket_c = k / 4, c / 4
        self._blanket_c_up = p.blanket_rebound_damping_pa_s_per_m * area_m2 / 4
        self._rebound = False
        self._static_box(
            [3000, 3000, 50],
            [0, 0, ground_top - p.blanket_thickness_mm - 50],
            1.0,
            0.0,
            RIGID,
            p.hard_floor_damping_n_s_per_m,
        )
        s = pb.createCollisionShape(
            pb.GEOM_BOX, halfExtents=[1500, 1500, sheet_h / 2], physicsClientId=self.c
        )
        sheet = pb.createMultiBody(
            m_sheet,
            s,
            basePosition=[0, 0, z_mm - sheet_h / 2],
            useMaximalCoordinates=True,
            physicsClientId=self.c,
        )
        pb.changeDynamics(
            sheet,
            -1,
            lateralFriction=self.f_body,
            restitution=0.0,
            contactStiffness=RIGID,
            contactDamping=0.0,
            linearDamping=0.0,
            angularDamping=0.0,
            activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
            physicsClientId=self.c,
        )
        self.sheet = sheet

    def add_table(self, size_mm: float, top_z_mm: float) -> int:
        """A heavy table top, rigid, driven kinematically by `drive`."""
        pb, p = self.pb, self.params
        s = pb.createCollisionShape(
            pb.GEOM_BOX, halfExtents=[size_mm / 2, size_mm / 2, 10.0], physicsClientId=self.c
        )
        mass = 1000.0 * self.model.total_mass
        tid = pb.createMultiBody(
            mass,
            s,
            basePosition=[0, 0, top_z_mm - 10.0],
            useMaximalCoordinates=True,
            physicsClientId=self.c,
        )
        pb.changeDynamics(
            tid,
            -1,
            lateralFriction=self.f_body,
            restitution=1.0,
            linearDamping=0.0,
            angularDamping=0.0,
            contactStiffness=RIGID,
            contactDamping=p.hard_floor_damping_n_s_per_m,
            activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
            physicsClientId=self.c,
        )
        self.driven = (tid, mass)
        return tid

    def hold(self, pid: int) -> int:
        """Make piece pid the held one: 1000x heavier, then driven by `drive`.
        Its contact stiffness and damping stay those of the real piece."""
        pb = self.pb
        bid = self.bodies[pid]
        body = self.model.body(pid)
        factor = 1000.0
        mass = body.mass.mass_kg * factor
        pb.changeDynamics(
            bid,
            -1,
            mass=mass,
            localInertiaDiagonal=(body.inertia_diag * factor).tolist(),
            physicsClientId=self.c,
        )
        self.driven = (bid, mass)
        if self.fit is not None:
            self.fit.hold([b.pid for b in self.model.bodies].index(pid))
        return bid

    # ------------------------------------------------------------ running
    def drive(self, pos_mm, vel_mm_s, orn) -> None:
        """Before a step: put the driven body where the motion says, with that
        velocity, and cancel its weight, so it follows the path exactly
        whatever the pieces do (a hand or a shaker table)."""
        pb = self.pb
        bid, mass = self.driven
        pb.resetBasePositionAndOrientation(bid, list(pos_mm), list(orn), physicsClientId=self.c)
        pb.resetBaseVelocity(bid, list(vel_mm_s), [0, 0, 0], physicsClientId=self.c)
        pb.applyExternalForce(
            bid, -1, [0, 0, mass * G_MM_S2], list(pos_mm), pb.WORLD_FRAME, physicsClientId=self.c
        )

    def _hold_sheet(self) -> None:
        """The blanket only gives way downwards: its sheet moves along z alone
        (a blanket lying on a floor neither slides nor turns under a puzzle;
        a free light sheet would spin away under a tumbling one)."""
        pb, c = self.pb, self.c
        z = pb.getBasePositionAndOrientation(self.sheet, physicsClientId=c)[0][2]
        vz = pb.getBaseVelocity(self.sheet, physicsClientId=c)[0][2]
        pb.resetBasePositionAndOrientation(
            self.sheet, [0.0, 0.0, z], [0.0, 0.0, 0.0, 1.0], physicsClientId=c
        )
        pb.resetBaseVelocity(self.sheet, [0.0, 0.0, vz], [0.0, 0.0, 0.0], physicsClientId=c)
        up = vz > 0.0
        if up != self._rebound:  # squeezed / springing back: the blanket's two dampings
            self._rebound = up
            pb.changeDynamics(
                self.floor_id,
                -1,
                contactStiffness=self._blanket_k,
                contactDamping=self._blanket_c_up if up else self._blanket_c,
                physicsClientId=c,
            )

    def step(self) -> None:
        if self.sheet is not None:
            self._hold_sheet()
        if self.fit is not None:
            self.fit.apply()
        self.pb.stepSimulation(physicsClientId=self.c)
        self.t += self.dt

    def set_velocity(self, v_mm_s) -> None:
        """Give every piece the same linear velocity (a falling assembly)."""
        for bid in self.bodies.values():
            self.pb.resetBaseVelocity(bid, list(v_mm_s), [0, 0, 0], physicsClientId=self.c)

    def quat(self, bid: int) -> list[float]:
        return list(self.pb.getBasePositionAndOrientation(bid, physicsClientId=self.c)[1])

    def body_pose(self, bid: int) -> tuple[np.ndarray, np.ndarray]:
        pos, q = self.pb.getBasePositionAndOrientation(bid, physicsClientId=self.c)
        return np.asarray(pos, float), matrix_from_quat(q)

    def piece_poses(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """pid -> (R, t_mm): the piece maps form point x (voxels) to R @ (x*voxel_mm) + t."""
        v = self.model.voxel_mm
        out = {}
        for body in self.model.bodies:
            pos, Rb = self.body_pose(self.bodies[body.pid])
            R = Rb @ body.axes.T
            out[body.pid] = (R, pos - R @ (body.mass.centroid * v))
        return out

    def close(self) -> None:
        try:
            self.pb.disconnect(physicsClientId=self.c)
        except Exception:  # already disconnected
            pass
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
