"""Print orientation and label face, chosen together per piece.

A piece can lie on any of its six axis directions ("down" = the local
direction that points at the bed). For each, from the inset solid:
- supported area: downward faces (normal within 45 degrees of down) that are
  above the bed -- what a slicer would hold up with support material;
- bed contact: downward faces that lie on the bed;
- height above the bed.
The orientation is the one with the least supported area, then the largest
bed contact, then the lowest height (then the direction order +x -x +y -y +z -z),
among those that do not put the label under an overhang (a label on a
downward face above the bed would be filled with support material).

The label goes on a face hidden in every assembled form when the piece has
one whose wall is thick enough (>= twice the engraving depth), else on a
face that lies on the bed, else on the least visible exterior face. Among
hidden faces a face pointing up in print is preferred, then a side wall, then
a bed face; ties go to the thickest wall, then the first face.
Units: mm and mm^2; directions index dissect.core.grid.DIR_NAMES.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.grid import DIR_VECTORS, ROTATIONS

from .exposure import FaceSet
from .labels import LabelPlacement, label_text, up_direction
from .solid import SolidMesh, face_area_by_direction

_EPS = 1e-6


def down_rotation(d: int) -> np.ndarray:
    """The first of dissect.core.grid.ROTATIONS that turns local direction d into -z."""
    target = np.array([0, 0, -1])
    for R in ROTATIONS:
        if np.array_equal(R @ DIR_VECTORS[d], target):
            return R.copy()
    raise AssertionError("unreachable: every axis direction can be turned to -z")


def rotate_dir(R: np.ndarray, d: int) -> int:
    v = R @ DIR_VECTORS[d]
    return int(np.flatnonzero((DIR_VECTORS == v).all(1))[0])


@dataclass
class Stance:
    """One way of laying a piece on the bed."""

    down: int  # local direction index pointing at the bed
    rotation: np.ndarray  # (3, 3) local -> print
    supported_area_mm2: float
    bed_contact_mm2: float
    size_mm: tuple  # oriented bounding box (x, y, z) of the solid

    def key(self):
        return (
            round(self.supported_area_mm2, 6),
            -round(self.bed_contact_mm2, 6),
            round(self.size_mm[2], 6),
            self.down,
        )


def stance(mesh: SolidMesh, d: int) -> Stance:
    """Supported area, bed contact and size when the piece lies on local direction d."""
    dvec = DIR_VECTORS[d].astype(float)
    areas, tri = face_area_by_direction(mesh, dvec)
    level = (mesh.vertices[mesh.faces[tri]] @ dvec).max(1)  # how far down each triangle reaches
    bed = (mesh.vertices @ dvec).max()
    on_bed = level >= bed - _EPS
    R = down_rotation(d)
    pts = mesh.vertices @ R.T
    size = tuple(float(x) for x in pts.max(0) - pts.min(0))
    return Stance(d, R, float(areas[~on_bed].sum()), float(areas[on_bed].sum()), size)


def all_stances(mesh: SolidMesh) -> list[Stance]:
    """The six stances, best first."""
    return sorted((stance(mesh, d) for d in range(6)), key=Stance.key)


def bed_faces(faces: FaceSet, d: int) -> np.ndarray:
    """Indices of faces pointing along d at the piece's extreme layer along d."""
    sel = faces.direction == d
    if not sel.any():
        return np.zeros(0, np.int64)
    level = faces.voxel @ DIR_VECTORS[d]
    extreme = level[sel].max()
    return np.flatnonzero(sel & (level == extreme))


def choose_label(
    faces: FaceSet, st: Stance, depth_mm: float, pid: int, strict: bool = True
) -> LabelPlacement | None:
    """The label for this stance, or None if none fits: with `strict`, a piece
    that has thick-walled hidden faces gets one of them or nothing (so the
    caller tries the next stance); otherwise the bed and exterior faces are
    next in line."""
    thick = faces.wall_mm >= 2 * depth_mm - _EPS
    on_bed = np.zeros(len(faces), bool)
    on_bed[bed_faces(faces, st.down)] = True
    under = (faces.direction == st.down) & ~on_bed  # downward, above the bed
    ok = thick & ~under
    print_dir = np.array([rotate_dir(st.rotation, int(d)) for d in faces.direction])
    # 0 up, 1 side wall, 2 on the bed
    facing = np.where(print_dir == 4, 0, np.where(print_dir == 5, 2, 1))

    def pick(cands, kind, order):
        if not len(cands):
            return None
        best = cands[np.lexsort(order(cands))[0]]
        pd = int(print_dir[best])
        up_print = up_direction(pd)
        up_local = rotate_dir(st.rotation.T, up_print)
        return LabelPlacement(
            label_text(pid),
            kind,
            tuple(int(c) for c in faces.voxel[best]),
            int(faces.direction[best]),
            up_local,
            depth_mm,
        )

    idx = np.arange(len(faces))
    hidden = idx[ok & faces.hidden]
    if len(hidden) or (strict and faces.hidden[thick].any()):
        # np.lexsort sorts by the last key first
        return pick(hidden, "hidden", lambda c: (c, -faces.wall_mm[c], facing[c]))
    bed = idx[ok & on_bed]
    if len(bed):
        centre = faces.voxel[bed].mean(0)
        dist = np.linalg.norm(faces.voxel[bed] - centre, axis=1)
        rank = np.empty(len(bed))
        rank[np.argsort(dist, kind="stable")] = np.arange(len(bed))
        lookup = dict(zip(bed.tolist(), rank.tolist()))
        return pick(bed, "bed", lambda c: (c, -faces.wall_mm[c], np.array([lookup[i] for i in c])))
    ext = idx[ok]
    return pick(ext, "exterior", lambda c: (c, -faces.wall_mm[c], faces.exposed_forms[c]))


def effective_depth(faces: FaceSet, depth_mm: float) -> float:
    """The engraving depth: the requested one, or half the thickest wall when
    no face has a wall of twice the requested depth."""
    return float(min(depth_mm, faces.wall_mm.max() / 2))


def plan(
    mesh: SolidMesh, faces: FaceSet | None, depth_mm: float, pid: int, fits=lambda st: True
) -> tuple[Stance, LabelPlacement | None, list[Stance]]:
    """Best stance (that fits the printer, per `fits`) and its label; also the
    ranked stances. faces=None plans without a label. Returns stance None if
    no stance fits."""
    ranked = all_stances(mesh)
    fitting = [st for st in ranked if fits(st)]
    if faces is None:
        return (fitting[0] if fitting else None), None, ranked
    for strict in (True, False):
        for st in fitting:
            lab = choose_label(faces, st, depth_mm, pid, strict)
            if lab is not None:
                return st, lab, ranked
    return (fitting[0] if fitting else None), None, ranked
