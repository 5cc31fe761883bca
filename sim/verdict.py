"""Did the pieces stay in place? Poses relative to the rest of the assembly.

After a test every piece has a rigid transform (R_i, t_i) taking form points
(mm) to the world. Two pieces are still together when each one's voxels are
within the tolerance of where the other's pose puts them. The "rest of the
assembly" is the largest group (by voxels; ties: the group with the smallest
piece id) of pieces connected by such pairs; its best rigid fit (Kabsch,
every voxel weighted equally) is the reference frame, and every piece is
measured against it: how far its voxel centres are off (voxels) and by how
much it turned (degrees). So when a 3-piece puzzle splits into a 136-voxel
cup and an 80-voxel pair, the pair is what moved, by the full slide.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components


def rotation_angle_deg(R: np.ndarray) -> float:
    c = (np.trace(R) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def _offset(
    points: np.ndarray, R: np.ndarray, t: np.ndarray, Rf: np.ndarray, tf: np.ndarray
) -> float:
    """Largest distance between points placed by (R, t) and by (Rf, tf)."""
    return float(np.linalg.norm(points @ (R - Rf).T + (t - tf), axis=1).max())


def hull_points(points: np.ndarray) -> np.ndarray:
    """The vertices of the convex hull of `points` (all of them if flat):
    the largest displacement of a rigid motion over a set is reached at one."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) <= 8:
        return points
    try:
        return points[ConvexHull(points).vertices]
    except (QhullError, ValueError):  # coplanar or collinear voxel centres
        return points


class PieceSet:
    """Per-piece voxel centres (mm), their hull vertices and the sums the
    Kabsch fit needs; built once per form, used after every check."""

    def __init__(self, voxels: dict[int, np.ndarray], voxel_mm: float):
        self.ids = sorted(voxels)
        self.voxel_mm = voxel_mm
        self.pts = {p: (np.asarray(voxels[p], float) + 0.5) * voxel_mm for p in self.ids}
        self.hull = {p: hull_points(self.pts[p]) for p in self.ids}
        k = max(len(h) for h in self.hull.values())
        # hulls padded to one length (repeating a vertex changes no maximum), for batched pairs
        self.hull_stack = np.stack(
            [
                np.concatenate(
                    [self.hull[p], np.repeat(self.hull[p][:1], k - len(self.hull[p]), 0)]
                )
                for p in self.ids
            ]
        )
        self.n = {p: len(self.pts[p]) for p in self.ids}
        self.sum = {p: self.pts[p].sum(0) for p in self.ids}
        self.outer = {p: self.pts[p].T @ self.pts[p] for p in self.ids}

    def fit(self, members, poses) -> tuple[np.ndarray, np.ndarray]:
        """Kabsch fit of the members' assembled voxels onto their current ones."""
        n = sum(self.n[p] for p in members)
        S = sum(self.sum[p] for p in members)
        T = sum(poses[p][0] @ self.sum[p] + self.n[p] * poses[p][1] for p in members)
        H = sum(self.outer[p] @ poses[p][0].T + np.outer(self.sum[p], poses[p][1]) for p in members)
        pbar, qbar = S / n, T / n
        U, _, Vt = np.linalg.svd(H - n * np.outer(pbar, qbar))
        d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
        R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
        return R, qbar - R @ pbar


def relative_motion(
    voxels,
    poses: dict[int, tuple[np.ndarray, np.ndarray]],
    voxel_mm: float,
    tol_voxels: float = 0.25,
    tol_degrees: float = 5.0,
) -> dict[int, dict]:
    """pid -> {"displacement_voxels", "rotation_deg", "in_rest"}: each piece
    against the best-fit frame of the rest of the assembly (module doc).
    `voxels`: form voxel coordinates per piece (or a PieceSet); `poses`:
    pid -> (R, t_mm)."""
    ps = voxels if isinstance(voxels, PieceSet) else PieceSet(voxels, voxel_mm)
    ids, v = ps.ids, ps.voxel_mm
    n = len(ids)
    Rs = np.stack([poses[p][0] for p in ids])
    ts = np.stack([poses[p][1] for p in ids])
    # every pair at once: how far a's hull lands from where b's pose would put it
    D = Rs[:, None] - Rs[None, :]  # (n, n, 3, 3)
    off = np.einsum("abij,akj->abki", D, ps.hull_stack) + (ts[:, None] - ts[None, :])[:, :, None, :]
    d = np.linalg.norm(off, axis=3).max(axis=2) / v
    d = np.maximum(d, d.T)
    cos = (np.einsum("aij,bij->ab", Rs, Rs) - 1.0) / 2.0
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    together = (d <= tol_voxels) & (angle <= tol_degrees)
    _, comp = connected_components(csr_matrix(together), directed=False)
    size = {}
    for i, c in enumerate(comp):
        size[c] = size.get(c, 0) + ps.n[ids[i]]
    rest = max(size, key=lambda c: (size[c], -min(ids[i] for i in range(n) if comp[i] == c)))
    members = [ids[i] for i in range(n) if comp[i] == rest]
    Rf, tf = ps.fit(members, poses)
    out = {}
    for pid in ids:
        R, t = poses[pid]
        out[pid] = {
            "displacement_voxels": _offset(ps.hull[pid], R, t, Rf, tf) / v,
            "rotation_deg": rotation_angle_deg(Rf.T @ R),
            "in_rest": pid in members,
        }
    return out


def judge(motion: dict[int, dict], tol_voxels: float, tol_degrees: float) -> dict:
    """One test's verdict: pass, the worst piece and every piece that moved."""
    worst = max(motion, key=lambda p: (motion[p]["displacement_voxels"], -p))
    moved = [
        {
            "piece": p,
            "displacement_voxels": round(m["displacement_voxels"], 4),
            "rotation_deg": round(m["rotation_deg"], 3),
        }
        for p, m in sorted(motion.items())
        if m["displacement_voxels"] > tol_voxels or m["rotation_deg"] > tol_degrees
    ]
    return {
        "pass": not moved,
        "max_displacement_voxels": round(max(m["displacement_voxels"] for m in motion.values()), 4),
        "max_rotation_deg": round(max(m["rotation_deg"] for m in motion.values()), 3),
        "worst_piece": int(worst),
        "moved": moved,
    }
