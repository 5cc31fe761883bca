"""How printable and holdable a piece's shape is, from its voxels alone.

Three numbers per piece (voxels in local coordinates; a print lies on one of
its six axis directions, as fab/orient.py lays it):

* `support_faces`: voxel faces that would need support material in the
  piece's best orientation: faces pointing at the bed with no voxel of the
  piece under them, other than those on the bed. 0: it prints without
  supports. fab's orientation also weighs the label and bed contact, so it may
  lay a piece otherwise; this is the piece's best case. Faces count voxel
  faces (an area of voxel_mm^2 each).
* `compactness`: the surface of a cube of the same volume over the piece's
  surface, 6 n^(2/3) / faces, at most 1 (a cube): 0.71 for a straight bar
  of 8, lower the more it sprawls (an isoperimetric quotient on the grid).
* `thin_voxels`: voxels in no 2x2x2 block of the piece: arms and plates one
  voxel wide (at 8 mm voxels, 8 mm of material and less after clearance).

Units: voxels and voxel faces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .grid import DIR_VECTORS, shift


@dataclass(frozen=True)
class PieceShape:
    voxels: int
    faces: int  # exposed voxel faces
    compactness: float  # 6 n^(2/3) / faces
    support_faces: int  # in the best of the six orientations
    down: int  # that orientation: the local direction (DIR_NAMES index) at the bed
    thin_voxels: int  # in no 2x2x2 block of the piece

    def to_dict(self) -> dict:
        return {
            "voxels": self.voxels,
            "faces": self.faces,
            "compactness": round(self.compactness, 3),
            "support_faces": self.support_faces,
            "thin_voxels": self.thin_voxels,
        }


def _grid(vox: np.ndarray) -> np.ndarray:
    v = np.asarray(vox, dtype=np.int64)
    v = v - v.min(0)
    g = np.zeros(tuple(v.max(0) + 1), dtype=bool)
    g[tuple(v.T)] = True
    return g


def piece_shape(vox: np.ndarray) -> PieceShape:
    """The shape numbers (module docstring) of a piece's (n, 3) voxels."""
    g = _grid(vox)
    n = int(g.sum())
    faces = sum(int((g & ~shift(g, d, fill=False)).sum()) for d in range(6))
    best = None
    for d in range(6):
        ax, sign = d // 2, DIR_VECTORS[d][d // 2]
        down = g & ~shift(g, d, fill=False)  # faces pointing at the bed when d points down
        # the bed touches the piece's extreme layer along d
        coords = np.nonzero(g)[ax]
        bed = coords.max() if sign > 0 else coords.min()
        layer = np.zeros_like(g)
        idx = [slice(None)] * 3
        idx[ax] = bed
        layer[tuple(idx)] = True
        need = int((down & ~layer).sum())
        if best is None or need < best[0]:
            best = (need, d)
    # the union of the 2x2x2 blocks inside the piece: its opening by a 2x2x2 cube
    block = ndimage.binary_opening(g, structure=np.ones((2, 2, 2), bool))
    thin = int((g & ~block).sum())
    return PieceShape(n, faces, 6.0 * n ** (2.0 / 3.0) / faces, best[0], best[1], thin)


def shape_summary(pieces_voxels) -> dict:
    """report.json's `piece_shape`: every piece's numbers and, over the pieces,
    how many print without supports, the median compactness and the share of
    thin voxels."""
    shapes = [piece_shape(v) for v in pieces_voxels]
    total = sum(s.voxels for s in shapes)
    return {
        "support_free": sum(s.support_faces == 0 for s in shapes),
        "pieces": len(shapes),
        "median_compactness": round(float(np.median([s.compactness for s in shapes])), 3),
        "thin_voxel_share": round(sum(s.thin_voxels for s in shapes) / max(total, 1), 3),
        "all": [s.to_dict() for s in shapes],
    }
