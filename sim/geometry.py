"""Rigid-body geometry of one assembled form: boxes, mass properties, fit pads.

numpy and scipy, no physics engine. Coordinates are the form's voxel grid (voxel
(x, y, z) is the cube [x, x+1] x [y, y+1] x [z, z+1], +z up) unless a name
says `_mm`; masses are in kg.

* `merge_boxes` covers a piece's voxels with few axis-aligned boxes (the
  collision shapes: one box per voxel would make contact generation slow).
* `mass_properties` gives mass, centroid and inertia tensor from the voxels
  themselves, not from the boxes, so they are exact.
* `fit_pads` finds the faces where two pieces touch and groups them into
  rectangular "pads", the patches where a snug fit presses (docs/sim.md).
* `confined` says which pads the geometry can keep pressed: the two pieces
  of the pad clamp each other along its normal (neither can back away from
  the face, whatever subset of pieces moves with it). A piece that merely
  rests on another, or has empty space opposite, is not confined.
* `face_windows` records, around each pad, which cells of the other piece
  face it, so that sim/fit.py can tell how much of the pad still touches
  when the pieces slide against each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from dissect.core.blocking import blocking_graphs


@dataclass
class Pad:
    """A fit pad: a rectangle of faces shared by `owner` and `other` (voxel
    units, form frame; lo and hi are equal along `axis`, the plane)."""

    owner: int
    other: int
    lo: np.ndarray  # (3,) float, voxel units
    hi: np.ndarray  # (3,) float
    area: float  # shared-face area it stands for, voxel faces
    axis: int  # normal axis 0..2
    sign: int  # +1: the owner lies on the -axis side of the plane, -1: on the +axis side


def _greedy(occ: np.ndarray, order) -> list[tuple[int, int, int, int, int, int]]:
    """Greedy box cover of occ: take the first uncovered voxel (C order of the
    permuted axes), grow along order[2], then order[1], then order[0]."""
    occ = np.transpose(occ, order).copy()
    boxes = []
    n0, n1, n2 = occ.shape
    for a, b, c in np.argwhere(occ):
        if not occ[a, b, c]:
            continue
        c1 = c + 1
        while c1 < n2 and occ[a, b, c1]:
            c1 += 1
        b1 = b + 1
        while b1 < n1 and occ[a, b1, c:c1].all():
            b1 += 1
        a1 = a + 1
        while a1 < n0 and occ[a1, b:b1, c:c1].all():
            a1 += 1
        occ[a:a1, b:b1, c:c1] = False
        lo, hi = np.empty(3, int), np.empty(3, int)
        lo[list(order)] = (a, b, c)
        hi[list(order)] = (a1, b1, c1)
        boxes.append((*lo.tolist(), *hi.tolist()))
    return boxes


def merge_boxes(voxels: np.ndarray) -> np.ndarray:
    """(n, 3) integer voxels -> (m, 2, 3) int boxes [lo, hi) covering exactly
    those voxels without overlap. Greedy merging along each of the six axis
    orders; the order giving the fewest boxes wins (ties: the first order)."""
    voxels = np.asarray(voxels, dtype=np.int64)
    lo = voxels.min(0)
    local = voxels - lo
    occ = np.zeros(tuple(local.max(0) + 1), dtype=bool)
    occ[tuple(local.T)] = True
    best = None
    for order in permutations(range(3)):
        boxes = _greedy(occ, order)
        if best is None or len(boxes) < len(best):
            best = boxes
    arr = np.array(best, dtype=np.int64).reshape(-1, 2, 3)
    return arr + lo[None, None, :]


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


def shared_faces(labels: np.ndarray):
    """Faces between two different pieces. Yields (axis, lo_cells (k,3), a, b):
    voxel `lo` of piece a has its +axis neighbour in piece b."""
    labels = np.asarray(labels)
    for ax in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[ax], hi[ax] = slice(None, -1), slice(1, None)
        a = labels[tuple(lo)]
        b = labels[tuple(hi)]
        m = (a > 0) & (b > 0) & (a != b)
        cells = np.argwhere(m)
        yield ax, cells, a[m], b[m]


def _rects(cells2d: np.ndarray, max_side: int) -> list[tuple[int, int, int, int]]:
    """Greedy rectangles [u0,u1) x [w0,w1) covering a set of 2D cells, each
    side at most max_side cells."""
    lo = cells2d.min(0)
    loc = cells2d - lo
    occ = np.zeros(tuple(loc.max(0) + 1), dtype=bool)
    occ[tuple(loc.T)] = True
    out = []
    nu, nw = occ.shape
    for u, w in np.argwhere(occ):
        if not occ[u, w]:
            continue
        w1 = w + 1
        while w1 < nw and w1 - w < max_side and occ[u, w1]:
            w1 += 1
        u1 = u + 1
        while u1 < nu and u1 - u < max_side and occ[u1, w:w1].all():
            u1 += 1
        occ[u:u1, w:w1] = False
        out.append((int(u + lo[0]), int(u1 + lo[0]), int(w + lo[1]), int(w1 + lo[1])))
    return out


def fit_pads(labels: np.ndarray, *, max_side: int = 2) -> list[Pad]:
    """Pads for every face shared by two pieces (voxel units, form frame).

    A pad belongs to the piece with the smaller id (`owner`) and faces the
    other one; it is a rectangle of shared faces, at most max_side x
    max_side, lying on one plane. lo/hi are the rectangle itself (both equal
    to the plane along the normal axis); `sign` is +1 when the owner lies on
    the -axis side of the plane. Deterministic order: by axis, then by
    (owner, other, sign, plane), then the greedy rectangle order."""
    pads: list[Pad] = []
    for ax, cells, a, b in shared_faces(labels):
        if len(cells) == 0:
            continue
        owner = np.minimum(a, b)
        other = np.maximum(a, b)
        sign = np.where(a == owner, 1, -1)  # +1: the owner is on the -ax side
        plane = cells[:, ax] + 1  # face plane coordinate
        uw = [i for i in range(3) if i != ax]
        keys = np.stack([owner, other, sign, plane], 1)
        uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        for gi, (o, t, s, pl) in enumerate(uniq.tolist()):
            sel = cells[inv == gi][:, uw]
            for u0, u1, w0, w1 in _rects(sel, max_side):
                lo = np.zeros(3)
                hi = np.zeros(3)
                lo[uw[0]], hi[uw[0]] = u0, u1
                lo[uw[1]], hi[uw[1]] = w0, w1
                lo[ax] = hi[ax] = pl
                pads.append(Pad(int(o), int(t), lo, hi, float((u1 - u0) * (w1 - w0)), ax, int(s)))
    return pads


def touching_pairs(labels: np.ndarray) -> set[tuple[int, int, int, int]]:
    """(a, b, axis, sign) for every piece a with a voxel whose neighbour in
    direction sign * axis belongs to piece b (a pushed that way presses on b)."""
    out = set()
    for ax, _cells, a, b in shared_faces(labels):
        for x, y in set(zip(a.tolist(), b.tolist())):
            out.add((int(x), int(y), ax, 1))
            out.add((int(y), int(x), ax, -1))
    return out


def confined(labels: np.ndarray, pads: list[Pad]) -> np.ndarray:
    """(len(pads),) bool: can the snug fit keep this pad pressed?

    A pad between pieces a and b, normal to axis k, is confined when a and b
    lie in one strongly connected component of the axis-k blocking graph
    (solver.blocking): moving either one away from the face along k would
    drag the other along, whatever set of pieces moves with it. So a peg in
    a slot is confined by both walls, the slot's floor (the peg could lift
    off it) is not, and a slab resting on a slab is not."""
    G = blocking_graphs(labels)
    comp = [
        connected_components(csr_matrix(G[2 * ax]), directed=True, connection="strong")[1]
        for ax in range(3)
    ]
    return np.array([comp[p.axis][p.owner] == comp[p.axis][p.other] for p in pads], dtype=bool)


def face_windows(labels: np.ndarray, pads: list[Pad], margin: int) -> np.ndarray:
    """(len(pads), S, S) float, S = the largest pad side + 2 * margin: for
    each pad, which cells on the other piece's side of its plane belong to
    the other piece, in a window reaching `margin` voxels beyond the pad on
    each side (cell [i, j] is at tangential coordinates pad.lo + (i, j) -
    margin). sim/fit.py slides the pad over it to find how much still touches."""
    labels = np.asarray(labels)
    side = max([int(max(p.hi - p.lo)) for p in pads], default=1)
    S = side + 2 * margin
    out = np.zeros((len(pads), S, S))
    for i, p in enumerate(pads):
        uw = [a for a in range(3) if a != p.axis]
        layer = int(p.lo[p.axis]) if p.sign > 0 else int(p.lo[p.axis]) - 1  # the other's cells
        if not 0 <= layer < labels.shape[p.axis]:
            continue
        sl = np.take(labels, layer, axis=p.axis)  # 2D, axes uw in order
        u0, w0 = int(p.lo[uw[0]]) - margin, int(p.lo[uw[1]]) - margin
        pu = np.pad(sl, margin + side)  # zero outside the grid
        o = margin + side
        win = pu[u0 + o : u0 + o + S, w0 + o : w0 + o + S]
        out[i] = win == p.other
    return out
