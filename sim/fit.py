"""The snug fit as friction patches between pieces (stick-slip, capped at mu p A).

A printed puzzle holds a piece along its free direction by the friction of a
snug fit: the faces it is clamped between press on it with the fit pressure
p, and sliding along them takes mu * p * (their area) on top of the ordinary
friction from weight and inertia (docs/sim.md, "The snug fit").

A rigid-body engine cannot hold the squeeze itself: a self-balanced internal
pressure needs interference and soft contacts, and contacts soft enough for
Bullet's solver to converge make the interference grow with the pressure
until the stored energy throws pieces apart. So the pressure is not put into
the contacts. Each confined pad (sim/geometry.py: the two pieces clamp each
other along its normal) is a friction patch at its centre, acting between
the two pieces in the plane of the pad, equal and opposite at the same point:
it never pushes pieces apart and adds no momentum to the assembly, and a
tighter fit only raises its limit.

Stick and slip. Every patch has an anchor, the tangential offset of the two
pieces at which it is at rest. Before each engine step the patches together
apply the forces that would bring every patch back to its anchor by the end
of the step if nothing else acted: the deadbeat solution f = -G r / dt^2 of
the patch network, r = (offset - anchor) + dt * (relative velocity), where
G is the limit-weighted pseudo-inverse of the network's compliance
A = J M^-1 J^T (J: tangential velocity of every patch point per piece
velocity, M: the pieces' masses and inertia tensors; build_fit). A patch
whose force would exceed its limit mu * p * area gets its limit along the
same direction and slips: its anchor moves to where the pieces are. Only
`fit_gain` (0.5) of that deadbeat force is applied: Bullet's own contact
friction corrects the same relative motion inside the step, and the two at
full gain overshoot and keep clamped pieces jittering. So a patch holds any
load below its limit with a small lag (an offset of about the load's
acceleration x dt^2 / gain: 0.02 mm per g at 1 ms) and slides at the limit.
A sticking patch creeps (its anchor follows the pieces with time constant
`fit_creep_s`) while it carries less than `fit_creep_below` of its limit,
and along a direction in which it pushes its owner into a face of the other
piece that the two touch on, with the clearance there closed: stresses the
contacts' compliance locked in (settling, sinking in during an impact)
relax instead of being held for ever (docs/sim.md). G is computed once per form in the form frame (the pieces move
little relative to each other while the fit holds) for free pieces and for
the largest piece held in the hand.

The limit fades out when a pad no longer touches: by the fraction of the pad
that still faces the other piece after the two have slipped against each
other (tracked over `fit_window_vox` voxels around the pad), when the faces
open along the normal by more than `fit_release_vox`, and when the two pieces
have turned against each other by more than `fit_release_deg`.

Bullet cannot do this itself: its user constraints between rigid bodies
ignore `maxForce` (a friction joint would be one) and do not report their
forces, and its contact friction is always mu times that contact's own normal
impulse; hence the hand-written patch forces (vectorised, a few pybullet
calls per piece and step).

Units: millimetres, kilograms, seconds; forces in mN (kg mm / s^2).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def pad_force_mn(area_faces: float, voxel_mm: float, pressure_kpa: float) -> float:
    """Force on `area_faces` voxel faces at `pressure_kpa`: kPa x mm^2 = mN."""
    return pressure_kpa * area_faces * voxel_mm**2


@dataclass
class FitPads:
    """The friction patches of one form (arrays over the P confined pads) and
    the factored deadbeat solve of their network (see the module doc)."""

    owner: np.ndarray  # (P,) int, index into the form's bodies
    other: np.ndarray  # (P,) int
    centre_mm: np.ndarray  # (P, 3) the pad's centre on its plane, form mm
    axis: np.ndarray  # (P,) int, normal axis
    tangent: np.ndarray  # (P, 2) int, the two tangential axes (increasing)
    sign: np.ndarray  # (P,) +1: the owner lies on the -axis side
    side_vox: np.ndarray  # (P, 2) pad size along the tangential axes, voxels
    window: np.ndarray  # (P, S, S) the other piece's cells around the pad (geometry.face_windows)
    margin: int  # voxels the window reaches beyond the pad
    limit_mn: np.ndarray  # (P,) mu * p * area: the largest friction force
    area_faces: np.ndarray  # (P,) voxel faces
    jacobian: np.ndarray  # (2P, 6n) patch_jacobian
    mass_kg: np.ndarray  # (n,) the pieces' masses
    inertia: np.ndarray  # (n, 3, 3) their inertia tensors (form axes, kg mm^2)
    solves: dict = field(default_factory=dict)  # held body index or None -> deadbeat_factors
    # (P, 2, 2) bool: [pad, tangent k, 0 = -, 1 = +]: the owner has a face on
    # the other piece in that direction (pushed that way, it presses on it)
    touches: np.ndarray | None = None
    gap_mm: float = 0.0  # the clearance between touching boxes

    def __len__(self) -> int:
        return len(self.owner)

    def factors(self, held: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(U, V), G = U @ V.T, for free pieces or with body `held` driven
        1000 times heavier (world.World.hold); computed once, then cached."""
        if held not in self.solves:
            n = len(self.mass_kg)
            inv_mass = np.zeros((6 * n, 6 * n))
            for j in range(n):
                f = 1e-3 if j == held else 1.0
                inv_mass[6 * j : 6 * j + 3, 6 * j : 6 * j + 3] = np.eye(3) * f / self.mass_kg[j]
                inv_mass[6 * j + 3 : 6 * j + 6, 6 * j + 3 : 6 * j + 6] = (
                    np.linalg.inv(self.inertia[j]) * f
                )
            self.solves[held] = deadbeat_factors(
                self.jacobian, inv_mass, np.repeat(self.limit_mn, 2)
            )
        return self.solves[held]


def _skew(r: np.ndarray) -> np.ndarray:
    """S(r) with S(r) @ x = r x x."""
    x, y, z = r
    return np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])


def patch_jacobian(
    bodies,
    centre_mm: np.ndarray,
    tangent: np.ndarray,
    owner: np.ndarray,
    other: np.ndarray,
    voxel_mm: float,
) -> np.ndarray:
    """(2P, 6n): tangential velocity of each patch point on the owner relative
    to the same point on the other piece, per piece velocity (v, omega) in
    the form frame (v + omega x r = v - S(r) omega)."""
    n, P = len(bodies), len(owner)
    J = np.zeros((P, 2, 6 * n))
    eye = np.eye(3)
    for i in range(P):
        for j, sgn in ((owner[i], 1.0), (other[i], -1.0)):
            S = _skew(centre_mm[i] - bodies[j].mass.centroid * voxel_mm)
            J[i, :, 6 * j : 6 * j + 3] += sgn * eye[tangent[i]]
            J[i, :, 6 * j + 3 : 6 * j + 6] -= sgn * S[tangent[i]]
    return J.reshape(2 * P, 6 * n)


def deadbeat_factors(
    J: np.ndarray, inv_mass: np.ndarray, weight: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(U, V) with U @ V.T = G = W A (A W A)^+, A = J M^-1 J^T, W = diag(weight):
    the patch forces f = -G b of least sum f^2 / weight with A f = b wherever
    b is a displacement the pieces can make (A f = b then holds exactly)."""
    A = J @ inv_mass @ J.T
    WA = weight[:, None] * A
    C = A @ WA
    C = (C + C.T) / 2
    lam, Q = np.linalg.eigh(C)
    keep = lam > lam[-1] * 1e-10 if len(lam) else lam > 0
    return WA @ (Q[:, keep] / lam[keep]), Q[:, keep]


def build_fit(
    bodies,
    pads,
    windows: np.ndarray,
    params,
    voxel_mm: float,
    held: int | None = None,
    touching: set | None = None,
) -> FitPads:
    """FitPads from the confined pads. `bodies`: the form's sim.model.Body
    list (mass, centroid, inertia tensor in form axes); `params`: SimParams
    (friction, fit pressure, fit window); `held`: index of the body a hand
    will hold (its solve is prepared too); `touching`: (a, b, axis, sign)
    for every piece a with a face on piece b in direction sign * axis
    (geometry.touching_pairs)."""
    index = {b.pid: i for i, b in enumerate(bodies)}
    owner = np.array([index[p.owner] for p in pads], int)
    other = np.array([index[p.other] for p in pads], int)
    axis = np.array([p.axis for p in pads], int)
    tangent = np.array([[a for a in range(3) if a != p.axis] for p in pads], int).reshape(-1, 2)
    centre = np.array([(p.lo + p.hi) / 2 * voxel_mm for p in pads]).reshape(-1, 3)
    side = np.array([(p.hi - p.lo)[t] for p, t in zip(pads, tangent)], float).reshape(-1, 2)
    area = np.array([p.area for p in pads], float)
    limit = params.friction * pad_force_mn(area, voxel_mm, params.fit_pressure_kpa)
    J = patch_jacobian(bodies, centre, tangent, owner, other, voxel_mm)
    fit = FitPads(
        owner,
        other,
        centre,
        axis,
        tangent,
        np.array([p.sign for p in pads], int),
        side,
        windows,
        int(params.fit_window_vox),
        limit,
        area,
        J,
        np.array([b.mass.mass_kg for b in bodies]),
        np.stack([b.mass.inertia_kg_mm2 for b in bodies]),
    )
    touching = touching or set()
    fit.touches = np.array(
        [
            [[(p.owner, p.other, int(t), sg) in touching for sg in (-1, 1)] for t in tg]
            for p, tg in zip(pads, tangent)
        ],
        bool,
    ).reshape(-1, 2, 2)
    fit.gap_mm = float(params.clearance_vox) * voxel_mm
    for h in (None, held):
        fit.factors(h)
    return fit


def _quat_matrices(q: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions (x, y, z, w) -> (n, 3, 3) rotation matrices."""
    x, y, z, w = q.T
    out = np.empty((len(q), 3, 3))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def overlap_fraction(fit: FitPads, shift_vox: np.ndarray, sel=slice(None)) -> np.ndarray:
    """Fraction of each pad (those selected by `sel`) still facing the other
    piece when the owner has slid by shift_vox ((P, 2) or the selection's,
    along the tangential axes, voxels) relative to it."""
    window, side = fit.window[sel], fit.side_vox[sel]
    S = window.shape[1]
    cells = np.arange(S)[None, :]
    out = []
    for k in range(2):
        lo = fit.margin + shift_vox[:, k : k + 1]
        hi = lo + side[:, k : k + 1]
        out.append(np.clip(np.minimum(hi, cells + 1) - np.maximum(lo, cells), 0.0, 1.0))
    touching = np.einsum("pi,pij,pj->p", out[0], window, out[1])
    return touching / (side[:, 0] * side[:, 1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (np.cross is slow on small arrays)."""
    return a[:, _I1] * b[:, _I2] - a[:, _I2] * b[:, _I1]


_I1, _I2 = [1, 2, 0], [2, 0, 1]


def _ramp(x: np.ndarray, start: float, end: float) -> np.ndarray:
    """1 below start, 0 beyond end, linear between."""
    return np.clip((end - x) * (1.0 / (end - start)), 0.0, 1.0)


TOUCH_STEP = 1e-3  # voxels: anchor motion below this keeps a patch's overlap fraction


class FitFriction:
    """The patches at run time in one engine world: `apply()` before every
    step computes the patch forces from the pieces' poses and velocities and
    applies their sums to the pieces."""

    def __init__(self, world, fit: FitPads):
        p = world.params
        self.pb, self.c = world.pb, world.c
        self.fit = fit
        model = world.model
        self.bids = [world.bodies[b.pid] for b in model.bodies]
        self.axes_T = np.stack([b.axes.T for b in model.bodies])  # body -> form axes
        self.centroid = np.stack([b.mass.centroid * model.voxel_mm for b in model.bodies])
        self.voxel_mm = model.voxel_mm
        self.dt = world.dt
        self.release = tuple(float(x) for x in p.fit_release_vox)
        self.release_cos = tuple(float(np.cos(np.radians(a))) for a in p.fit_release_deg)
        self.U, self.V = fit.factors(None)
        self.gain = float(p.fit_gain)
        self.creep = min(1.0, self.dt / p.fit_creep_s) if p.fit_creep_s > 0 else 0.0
        self.creep_below = float(p.fit_creep_below)
        self.anchor = np.zeros((len(fit), 2))  # tangential offset (mm) where the patch is at rest
        self.touch = np.ones(len(fit))  # overlap fraction at the anchor
        self._touch_at = np.zeros((len(fit), 2))  # the anchors `touch` was computed at
        rows = np.arange(len(fit))
        self._rows = rows
        self._cols = np.concatenate([fit.tangent, fit.axis[:, None]], 1)  # (P, 3) axis indices
        # incidence: +1 at the owner, -1 at the other (forces on the owner are +F)
        D = np.zeros((len(fit), len(self.bids)))
        D[rows, fit.owner] = 1.0
        D[rows, fit.other] -= 1.0
        self.D = D
        self.last_force = np.zeros((len(fit), 2))

    def hold(self, body_index: int) -> None:
        """The deadbeat solve for a world where body_index is the held piece."""
        self.U, self.V = self.fit.factors(body_index)

    def _state(self):
        pb, c = self.pb, self.c
        pos, quat, vel, omg = [], [], [], []
        for bid in self.bids:
            x, q = pb.getBasePositionAndOrientation(bid, physicsClientId=c)
            v, w = pb.getBaseVelocity(bid, physicsClientId=c)
            pos.append(x)
            quat.append(q)
            vel.append(v)
            omg.append(w)
        return np.array(pos), _quat_matrices(np.array(quat)), np.array(vel), np.array(omg)

    def _touch(self) -> np.ndarray:
        """Overlap fraction at the anchors, recomputed only where an anchor
        has moved by more than TOUCH_STEP voxel since it was last computed
        (creeping anchors move a little every step)."""
        redo = np.abs(self.anchor - self._touch_at).max(axis=1) > TOUCH_STEP * self.voxel_mm
        if redo.any():
            self.touch[redo] = overlap_fraction(self.fit, self.anchor[redo] / self.voxel_mm, redo)
            self._touch_at[redo] = self.anchor[redo]
        return self.touch

    def apply(self) -> None:
        f = self.fit
        pos, Rb, vel, omg = self._state()
        R = Rb @ self.axes_T  # form -> world, per piece
        t = pos - (R @ self.centroid[:, :, None])[:, :, 0]
        D, rows = self.D, self._rows
        X = R @ f.centre_mm.T  # (pieces, 3, P): every piece's pose of every centre
        at_other = X[f.other, :, rows] + t[f.other]
        d = (
            X[f.owner, :, rows] + t[f.owner] - at_other
        )  # the owner's centre off where the other has it
        mid = at_other + d / 2
        vrel = D @ vel + _cross(D @ omg, mid) - D @ _cross(omg, pos)
        # the other piece's form axes in the world: tangent 1, tangent 2, normal (P, 3, 3)
        Q = R[f.other[:, None], :, self._cols]
        loc = Q @ np.stack([d, vrel], 2)  # (P, 3, 2): components along Q
        ut, vt = loc[:, :2, 0], loc[:, :2, 1]
        gap = f.sign * loc[:, 2, 0] * (-1.0 / self.voxel_mm)
        cos = ((R[f.owner] * R[f.other]).sum((1, 2)) - 1.0) / 2.0
        # the overlap is taken where the pieces have slipped to (the anchor)
        limit = (
            f.limit_mn
            * self._touch()
            * _ramp(gap, *self.release)
            * _ramp(-cos, -self.release_cos[0], -self.release_cos[1])
        )
        r = self.gain * ((ut - self.anchor) + self.dt * vt)
        force = (self.U @ (self.V.T @ r.reshape(-1))).reshape(-1, 2) * (-1.0 / self.dt**2)
        nf = np.sqrt((force * force).sum(1))
        slip = nf > limit
        if slip.any():
            # at the limit: slide; the anchor follows so far that the offset
            # left would ask for no more than the limit
            scale = (limit[slip] / np.maximum(nf[slip], 1e-300))[:, None]
            force[slip] *= scale
            self.anchor[slip] = ut[slip] - scale * (ut[slip] - self.anchor[slip])
        if self.creep > 0:
            # sticking patches creep: the anchor follows the pieces with time
            # constant fit_creep_s where the patch carries little (a stress the
            # contacts' compliance locked in: pieces settling by 0.01 mm) and,
            # whatever it carries, along a direction in which it pushes the
            # owner into a face of the other piece that it touches (the
            # contact, not friction, bears that push: the anchor was left
            # there by the contacts sinking in during an impact)
            lag = ut - self.anchor
            small = (nf < self.creep_below * limit) & ~slip
            pressed = (
                np.where(force > 0, f.touches[:, :, 1], f.touches[:, :, 0])
                & (np.sign(force) * ut > 0.5 * f.gap_mm)
                & ~slip[:, None]
            )
            go = pressed | small[:, None]
            self.anchor[go] += self.creep * lag[go]
        self.last_force = force
        F = (force[:, None, :] @ Q[:, :2])[:, 0]  # on the owner; the other gets -F
        Fb = D.T @ F
        Tb = D.T @ _cross(mid, F) - _cross(pos, Fb)  # torques about the centres of mass
        pb, c = self.pb, self.c
        for i, bid in enumerate(self.bids):
            pb.applyExternalForce(
                bid, -1, Fb[i].tolist(), pos[i].tolist(), pb.WORLD_FRAME, physicsClientId=c
            )
            pb.applyExternalTorque(bid, -1, Tb[i].tolist(), pb.WORLD_FRAME, physicsClientId=c)
