"""The faces by which the pieces of an assembled form touch (plain numpy).

Pieces touch each other only where the assembly makes them touch, so the
contact set of a form is known from its label grid. Both steadiness checks
read it: the simulator's engine (sim/engine.py) and the static check
(`dissect.core.statics`). docs/sim.md, "Contacts":

* **Face groups.** Every voxel face shared by two pieces belongs to one group:
  the faces between pieces `lo` (on the -axis side) and `hi` (on the +axis
  side) that lie in one plane normal to `axis`. A group carries normal
  forces at its faces' corners (distinct corner points, each active while
  the other piece still faces it), one friction force at its centre, and a
  window of the hi piece's cells next to the plane, so the engine can tell
  which corners and how much of the area still touch after the pieces slide.
* **Clamped groups** (the two pieces lie in one strongly connected component
  of the blocking graph of `axis`: `dissect.core.hold.clamped_faces`, as
  docs/sim.md explains) are where the snug fit presses: they carry its
  friction, mu * p * (their area), whatever their normal forces.
* **Corners.** For planes (floor, table, blanket), each piece's convex-hull
  corners (of its voxel boxes): only those can touch a plane first.

Coordinates: the form's voxel grid (+z up) scaled to millimetres unless a
name says `_vox`; tangential axes of a group are (axis + 1) % 3 and
(axis + 2) % 3, so that they and the normal are right-handed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from .hold import clamped_faces

WINDOW_MARGIN = 2  # voxels the hi-side window reaches beyond a group's faces


@dataclass
class FaceGroups:
    """Arrays over G groups, N corner points and F faces (see the module doc)."""

    lo: np.ndarray  # (G,) body index on the -axis side
    hi: np.ndarray  # (G,) body index on the +axis side
    axis: np.ndarray  # (G,) normal axis
    plane: np.ndarray  # (G,) plane coordinate along axis (voxels)
    centre: np.ndarray  # (G, 3) centre of the group's faces on the plane (voxels)
    clamped: np.ndarray  # (G,) bool
    faces: np.ndarray  # (G,) number of voxel faces
    point_start: np.ndarray  # (G + 1,) corner points of group g: point_start[g]:point_start[g+1]
    point: np.ndarray  # (N, 3) the hull corners of each group's faces (voxels)
    face_start: np.ndarray  # (G + 1,)
    face_uv: np.ndarray  # (F, 2) int: the faces' lowest tangential corner (voxels)
    win_origin: np.ndarray  # (G, 2) int: tangential coordinates of window cell (0, 0)
    win_shape: np.ndarray  # (G, 2) int
    win_start: np.ndarray  # (G,) offset of the group's window in `win`
    win: np.ndarray  # (sum of window sizes,) uint8: hi's cell next to the plane

    def __len__(self) -> int:
        return len(self.lo)


def face_groups(labels: np.ndarray, ids: list[int]) -> FaceGroups:
    """The face groups of a form (label grid, 0 empty) whose pieces are `ids`
    in body order. Deterministic order: by axis, then (lo, hi, plane)."""
    labels = np.asarray(labels)
    pos = np.full(int(labels.max()) + 1, -1)
    pos[ids] = np.arange(len(ids))
    clamp = clamped_faces(labels)
    cols = {k: [] for k in ("lo", "hi", "axis", "plane", "centre", "clamped", "faces")}
    points, faces_uv, wins = [], [], []
    win_origin, win_shape = [], []
    for ax in range(3):
        t1, t2 = (ax + 1) % 3, (ax + 2) % 3
        lo_sl = [slice(None)] * 3
        hi_sl = [slice(None)] * 3
        lo_sl[ax], hi_sl[ax] = slice(None, -1), slice(1, None)
        a, b = labels[tuple(lo_sl)], labels[tuple(hi_sl)]
        m = (a > 0) & (b > 0) & (a != b)
        cells = np.argwhere(m)
        if not len(cells):
            continue
        la, lb = a[m], b[m]
        plane = cells[:, ax] + 1
        keys = np.stack([la, lb, plane], 1)
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        for gi, (pa, pb, pl) in enumerate(uniq.tolist()):
            uv = cells[inv == gi][:, [t1, t2]]
            cols["lo"].append(pos[pa])
            cols["hi"].append(pos[pb])
            cols["axis"].append(ax)
            cols["plane"].append(pl)
            c = np.zeros(3)
            c[ax] = pl
            c[[t1, t2]] = uv.mean(0) + 0.5
            cols["centre"].append(c)
            cols["clamped"].append((ax, min(pa, pb), max(pa, pb)) in clamp)
            cols["faces"].append(len(uv))
            corners = _hull_2d(
                np.unique(
                    np.concatenate([uv + d for d in ((0, 0), (1, 0), (0, 1), (1, 1))]), axis=0
                )
            )
            p = np.zeros((len(corners), 3))
            p[:, ax] = pl
            p[:, t1], p[:, t2] = corners[:, 0], corners[:, 1]
            points.append(p)
            faces_uv.append(uv)
            # the hi piece's cells in the layer just above the plane, around the faces
            o = uv.min(0) - WINDOW_MARGIN
            shape = uv.max(0) + 1 + WINDOW_MARGIN - o
            layer = np.take(labels, pl, axis=ax) if pl < labels.shape[ax] else None
            w = np.zeros(tuple(shape), np.uint8)
            if layer is not None:
                # layer axes are the remaining two in increasing order; ours are (t1, t2)
                lay = layer if t1 < t2 else layer.T
                u0, v0 = max(o[0], 0), max(o[1], 0)
                u1, v1 = min(o[0] + shape[0], lay.shape[0]), min(o[1] + shape[1], lay.shape[1])
                w[u0 - o[0] : u1 - o[0], v0 - o[1] : v1 - o[1]] = lay[u0:u1, v0:v1] == pb
            win_origin.append(o)
            win_shape.append(shape)
            wins.append(w.ravel())
    G = len(cols["lo"])
    point_start = np.zeros(G + 1, np.int64)
    face_start = np.zeros(G + 1, np.int64)
    win_start = np.zeros(G, np.int64)
    if G:
        point_start[1:] = np.cumsum([len(p) for p in points])
        face_start[1:] = np.cumsum([len(f) for f in faces_uv])
        win_start[1:] = np.cumsum([len(w) for w in wins])[:-1]
    return FaceGroups(
        np.array(cols["lo"], np.int64),
        np.array(cols["hi"], np.int64),
        np.array(cols["axis"], np.int64),
        np.array(cols["plane"], np.int64),
        np.array(cols["centre"], float).reshape(-1, 3),
        np.array(cols["clamped"], bool),
        np.array(cols["faces"], np.int64),
        point_start,
        np.concatenate(points) if points else np.zeros((0, 3)),
        face_start,
        np.concatenate(faces_uv).astype(np.int64) if faces_uv else np.zeros((0, 2), np.int64),
        np.array(win_origin, np.int64).reshape(-1, 2),
        np.array(win_shape, np.int64).reshape(-1, 2),
        win_start,
        np.concatenate(wins) if wins else np.zeros(0, np.uint8),
    )


def _hull_2d(pts: np.ndarray) -> np.ndarray:
    """The points of an (n, 2) integer set that are vertices of its convex hull, in a fixed order."""
    try:
        keep = np.sort(ConvexHull(pts.astype(float)).vertices)
    except QhullError:  # cannot happen for unit squares, but stay safe
        keep = np.arange(len(pts))
    return pts[keep]


def hull_corners(boxes: np.ndarray) -> np.ndarray:
    """(k, 3) voxel coordinates: the corners of a piece's boxes ((m, 2, 3),
    [lo, hi)) that are vertices of their convex hull, in a fixed order."""
    pts = np.unique(
        np.concatenate(
            [np.where(np.array(m, bool), boxes[:, 1], boxes[:, 0]) for m in np.ndindex(2, 2, 2)]
        ),
        axis=0,
    ).astype(float)
    try:
        keep = np.sort(ConvexHull(pts).vertices)
    except QhullError:  # flat or degenerate: keep every corner
        keep = np.arange(len(pts))
    return pts[keep]
