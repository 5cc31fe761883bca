"""A piece's exterior voxel faces and what surrounds them in the assembled forms.

A face is (local voxel, direction index into dissect.core.grid.DIR_NAMES): the side
of the voxel whose neighbour is not in the piece. In form k the piece sits at
R v + t, so the face points along R d there and is *hidden* when that
neighbour is a voxel of another piece, *exposed* when it is empty or outside
the grid. Used to choose label faces (a face hidden in every form is never
seen once assembled) and to measure the wall behind a face.
Units: voxels, except `wall_mm`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.grid import DIR_VECTORS

from .solid import occupancy


@dataclass
class FaceSet:
    voxel: np.ndarray  # (n, 3) int, local voxel of each face
    direction: np.ndarray  # (n,) int, outward direction index
    exposed_forms: np.ndarray  # (n,) int, number of forms in which the face is exposed
    wall_mm: np.ndarray  # (n,) float, material behind the face along -direction (after the inset)

    @property
    def hidden(self) -> np.ndarray:
        return self.exposed_forms == 0

    def __len__(self):
        return len(self.direction)


def boundary_faces(voxels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(voxel (n, 3), direction (n,)) of every face whose neighbour is not in the piece,
    ordered by direction, then voxel (C order): deterministic."""
    occ = occupancy(voxels)
    vox, dirs = [], []
    for d in range(6):
        nb = np.roll(
            occ, -DIR_VECTORS[d], axis=(0, 1, 2)
        )  # nb[p] = occ[p + d]; the pad absorbs the wrap
        idx = np.argwhere(occ & ~nb)
        vox.append(idx - 1)
        dirs.append(np.full(len(idx), d))
    return np.concatenate(vox), np.concatenate(dirs)


def run_length(voxels: np.ndarray, vox: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Number of consecutive piece voxels starting at each face's voxel and
    going against its direction (into the piece)."""
    occ = occupancy(voxels)
    out = np.zeros(len(vox), dtype=np.int64)
    for d in range(6):
        sel = np.flatnonzero(dirs == d)
        if not len(sel):
            continue
        ax, back = d // 2, -DIR_VECTORS[d]
        # run[p] = occ[p] * (1 + run[p + back]), swept slice by slice away from the face
        run = occ.astype(np.int64)
        n = occ.shape[ax]
        order = range(n - 2, -1, -1) if back[ax] > 0 else range(1, n)
        for i in order:
            cur = [slice(None)] * 3
            prev = [slice(None)] * 3
            cur[ax], prev[ax] = i, i + back[ax]
            run[tuple(cur)] = occ[tuple(cur)] * (1 + run[tuple(prev)])
        out[sel] = run[tuple((vox[sel] + 1).T)]
    return out


def face_set(
    piece, forms, voxel_size_mm: float, inset_mm: float, z_mm: float | None = None
) -> FaceSet:
    """All exterior faces of `piece` (dissect.core.puzzle.Piece) with their exposure
    across `forms` (dissect.core.puzzle.Form, in the placements' order); `z_mm`: a
    voxel's height when it differs from its width (a planar tile's thickness)."""
    vox, dirs = boundary_faces(piece.voxels)
    exposed = np.zeros(len(dirs), dtype=np.int64)
    for k, form in enumerate(forms):
        pl = piece.placements[k]
        p = pl.apply(vox)
        q = p + DIR_VECTORS[dirs] @ pl.rotation.T
        dims = np.array(form.labels.shape)
        inside = np.all((q >= 0) & (q < dims), axis=1)
        other = np.zeros(len(dirs), dtype=bool)
        qi = q[inside]
        other[inside] = form.labels[tuple(qi.T)] > 0
        exposed += ~other
    if z_mm is None:
        wall = run_length(piece.voxels, vox, dirs) * voxel_size_mm - 2 * inset_mm
    else:  # the wall behind a face runs along the face's axis: dirs // 2
        pitch = np.array([voxel_size_mm, voxel_size_mm, z_mm], float)[dirs // 2]
        wall = run_length(piece.voxels, vox, dirs) * pitch - 2 * inset_mm
    return FaceSet(vox, dirs, exposed, wall)


def flat_faces(faces: FaceSet) -> FaceSet:
    """The faces along +z and -z only: a planar tile's top and bottom."""
    sel = faces.direction >= 4
    return FaceSet(
        faces.voxel[sel], faces.direction[sel], faces.exposed_forms[sel], faces.wall_mm[sel]
    )
