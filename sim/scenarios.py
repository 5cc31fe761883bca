"""The tests a form goes through: shaken in the hand, shaken on a table, dropped.

Every test builds a fresh world (sim/world.py, on sim/engine.py), so tests are
independent and each is reproducible on its own. A test returns its final
piece poses, when it stopped and why, and (when asked) frames for pictures.

Coordinates: world +z up, millimetres; a test places the assembly with a
rotation R and offset t (form point x in voxels -> R @ (x * voxel_mm) + t).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model import FormModel
from .verdict import PieceSet, relative_motion
from .world import G_MM_S2, World

AXES = {"x": 0, "y": 1, "z": 2}
FRAME_DT_S = 0.04  # recorded frame spacing for pictures
CHECK_EVERY = 20  # steps between early-stop checks once the disturbance is over
BROKEN_EVERY = 100  # ... and while it lasts (only "broken" can stop a test then)
PRE_S = 0.05  # still time before the shaking starts
REST_S = 0.1  # how long the verdict must hold still to count as at rest
REST_VOXELS = 0.01  # ... within this much
DROP_START_MM = 0.5  # a drop starts this far above the floor, at the speed of the fall


@dataclass
class TestSpec:
    """One test: kind is shake-held, shake-table, drop-soft or drop-hard."""

    __test__ = False  # not a pytest class
    name: str
    kind: str
    axis: str | None = None  # shake axis
    rotation: np.ndarray | None = None  # drop orientation (3x3)


@dataclass
class Outcome:
    poses: dict  # pid -> (R, t_mm) at the end
    stopped_s: float  # simulated time when the test ended
    reason: str  # "done", "at rest" or "broken"
    frames: list = field(default_factory=list)


def shake_offset(t: float, hz: float, amp: float, duration: float) -> tuple[float, float]:
    """(offset mm, velocity mm/s) of a sinusoid of amplitude `amp` at `hz`
    for `duration` s, faded in and out over one period (smoothstep) so that
    it starts and stops at rest without a jolt."""
    if t <= 0 or t >= duration:
        return 0.0, 0.0
    ramp = min(1.0 / hz, duration / 4)
    u, du = 1.0, 0.0
    if t < ramp:
        u, du = t / ramp, 1.0 / ramp
    elif t > duration - ramp:
        u, du = (duration - t) / ramp, -1.0 / ramp
    env, denv = u * u * (3 - 2 * u), 6 * u * (1 - u) * du
    w = 2 * np.pi * hz
    return amp * env * np.sin(w * t), amp * (denv * np.sin(w * t) + env * w * np.cos(w * t))


def corners(model: FormModel) -> np.ndarray:
    """Every voxel-box corner of the assembly (voxel units)."""
    c = []
    for b in model.bodies:
        lo, hi = b.boxes[:, 0], b.boxes[:, 1]
        for m in np.ndindex(2, 2, 2):
            c.append(np.where(np.array(m, bool), hi, lo))
    return np.concatenate(c).astype(float)


def footprint_mm2(model: FormModel) -> float:
    """Mean face area of the form's bounding box: the area a blanket meets."""
    c = corners(model)
    ext = (c.max(0) - c.min(0)) * model.voxel_mm
    return float((ext[0] * ext[1] + ext[1] * ext[2] + ext[0] * ext[2]) / 3)


def placement(model: FormModel, R: np.ndarray, bottom_z: float | None) -> np.ndarray:
    """t so that the rotated assembly is centred at x = y = 0 and its lowest
    box corner is at bottom_z mm (or its box centre at the origin)."""
    c = corners(model) * model.voxel_mm @ R.T
    lo, hi = c.min(0), c.max(0)
    t = -(lo + hi) / 2
    if bottom_z is not None:
        t[2] = bottom_z - lo[2]
    return t


# ------------------------------------------------------------ running a test


class _Run:
    """Stepping loop with frames and early stops shared by all tests."""

    def __init__(self, world: World, model: FormModel, record: bool):
        self.w, self.model, self.record = world, model, record
        self.frames, self._next_frame = [], 0.0
        self._window: list = []
        self.voxels = PieceSet({b.pid: b.voxels for b in model.bodies}, model.voxel_mm)
        self.centres = {b.pid: b.mass.centroid * model.voxel_mm for b in model.bodies}

    def frame(self, extra=None):
        if self.record and self.w.t + 1e-9 >= self._next_frame:
            self.frames.append(
                {
                    "t": round(self.w.t, 4),
                    "poses": self.w.piece_poses(),
                    "extra": extra() if extra else None,
                }
            )
            self._next_frame += FRAME_DT_S

    def check(self, quiet_from: float) -> str | None:
        """'broken' once a piece is far off; 'at rest' once, after
        `quiet_from` (the end of the disturbance), the verdict has stopped
        changing: over the last REST_S no piece's displacement relative to
        the rest changed by more than REST_VOXELS and no piece travelled more
        than rest_speed x REST_S. (A tightly clamped piece keeps a small
        numerical jitter, so this looks at positions, not velocities.)"""
        p = self.model.params
        poses = self.w.piece_poses()
        mot = relative_motion(self.voxels, poses, self.model.voxel_mm, p.tol_voxels, p.tol_degrees)
        if max(m["displacement_voxels"] for m in mot.values()) > p.broken_voxels:
            return "broken"
        if self.w.t < quiet_from:
            return None
        # where each piece's centre of mass is (the pose's t is the form origin's image,
        # which a turning assembly swings round on a lever arm)
        state = (
            {k: m["displacement_voxels"] for k, m in mot.items()},
            {k: R @ self.centres[k] + t for k, (R, t) in poses.items()},
        )
        self._window.append((self.w.t, state))
        if self.w.t - self._window[0][0] < REST_S - 1e-9:
            return None
        while self.w.t - self._window[0][0] > REST_S + 1e-9:
            self._window.pop(0)
        (d0, t0) = self._window[0][1]
        rel = max(abs(state[0][k] - d0[k]) for k in d0)
        travel = max(float(np.linalg.norm(state[1][k] - t0[k])) for k in t0)
        if rel < REST_VOXELS and travel < p.rest_speed_mm_s * REST_S:
            return "at rest"
        return None


def step_loop(
    w: World,
    run: _Run,
    n: int,
    *,
    quiet_from: float,
    drive=None,
    extra=None,
    busy_until: float | None = None,
) -> Outcome:
    """n steps of `w`: drive(i) first (what moves the table or hand, or pushes
    the pieces), a frame, the step; the early-stop check of `run` every
    CHECK_EVERY steps, every BROKEN_EVERY while the disturbance lasts (until
    `busy_until`, s of simulated time; None: no such phase). extra: the
    pictures' extra body pose (the table)."""
    reason = "done"
    for i in range(n):
        if drive is not None:
            drive(i)
        run.frame(extra)
        w.step()
        every = BROKEN_EVERY if busy_until is not None and w.t < busy_until else CHECK_EVERY
        if (i + 1) % every == 0:
            why = run.check(quiet_from=quiet_from)
            if why:
                reason = why
                break
    run.frame(extra)
    return Outcome(w.piece_poses(), round(w.t, 4), reason, run.frames)


def run_shake(
    model: FormModel, spec: TestSpec, dt: float | None = None, record: bool = False
) -> Outcome:
    p = model.params
    R = np.eye(3)
    ax = AXES[spec.axis]
    with World(model, dt) as w:
        if spec.kind == "shake-held":
            w.add_pieces(R, placement(model, R, None))
            bid = w.hold(model.largest())
            extra = None
        else:
            size = 4 * float(np.ptp(corners(model)[:, :2], axis=0).max()) * model.voxel_mm
            bid = w.add_table(size, 0.0)
            w.add_pieces(R, placement(model, R, 0.0))  # resting on the table top at z = 0
            extra = lambda: w.body_pose(bid)  # noqa: E731 - the table, for pictures
        home, orn = w.body_pose(bid)
        orn_q = w.quat(bid)
        run = _Run(w, model, record)
        end = PRE_S + p.shake_seconds
        n = int(round((end + p.settle_s) / w.dt))

        def drive(i):
            s, v = shake_offset(i * w.dt - PRE_S, p.shake_hz, p.shake_amplitude_mm, p.shake_seconds)
            pos, vel = home.copy(), np.zeros(3)
            pos[ax] += s
            vel[ax] = v
            w.drive(pos, vel, orn_q)

        return step_loop(w, run, n, quiet_from=end, drive=drive, extra=extra, busy_until=end)


def run_drop(
    model: FormModel, spec: TestSpec, dt: float | None = None, record: bool = False
) -> Outcome:
    """The free fall is not simulated (the assembly falls as one rigid body
    in vacuum): the test starts 0.5 mm above the floor at the impact speed
    sqrt(2 g h)."""
    p = model.params
    R = np.asarray(spec.rotation, float)
    h_mm = p.drop_height_m * 1000.0
    with World(model, dt) as w:
        if spec.kind == "drop-soft":
            w.add_soft_floor(footprint_mm2(model))
        else:
            w.add_hard_floor()
        w.add_pieces(R, placement(model, R, DROP_START_MM))
        w.set_velocity([0.0, 0.0, -float(np.sqrt(2 * G_MM_S2 * max(h_mm - DROP_START_MM, 0.0)))])
        run = _Run(w, model, record)
        n = int(round(p.drop_settle_s / w.dt))
        return step_loop(w, run, n, quiet_from=0.05)


def run(model: FormModel, spec: TestSpec, dt: float | None = None, record: bool = False) -> Outcome:
    if spec.kind == "tilt-table":  # a planar puzzle's test (sim/planar.py)
        from .planar import run_tilt

        return run_tilt(model, spec, dt, record)
    if spec.kind.startswith("shake"):
        return run_shake(model, spec, dt, record)
    return run_drop(model, spec, dt, record)


def drop_rotations(n: int, seed: int) -> list[np.ndarray]:
    """n orientations, uniformly random, from `seed` (the same for every form)."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    return [Rotation.random(random_state=rng).as_matrix() for _ in range(n)]


def test_specs(tests, drops: int, seed: int) -> list[TestSpec]:
    specs = []
    if "shake" in tests:
        for kind in ("shake-held", "shake-table"):
            for a in "xyz":
                specs.append(TestSpec(f"{kind}-{a}", kind, axis=a))
    if "drop" in tests:
        rots = drop_rotations(drops, seed)
        for kind in ("drop-soft", "drop-hard"):
            for i, Rm in enumerate(rots):
                specs.append(TestSpec(f"{kind}-{i + 1}", kind, rotation=Rm))
    return specs
