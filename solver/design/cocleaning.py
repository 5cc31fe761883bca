"""Co-cleaning (paper section 5.2): the piece absorbs the fragments it cut
off from the remaining volumes, so that R_i stays connected.

Fragments are the face-connected components of a remaining volume other than
the largest. A fragment touching the piece joins it: each of its voxels with
a corresponding voxel in the other model (under T) is added together with
its column along the extraction direction (and the corresponding column);
voxels without a correspondent are deleted. A fragment that does not touch
the piece (cut off by deletions) is deleted. Repeated until no fragment is
left. The piece is discarded when it exceeds 1.4 M voxels or the deleted
voxels' total noticeability exceeds 0.05 M.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from dissect.core.grid import FACE6

from .coexpanding import Build
from .state import columns, gather


def fragments(r: np.ndarray, piece: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(fragment voxels touching the piece, fragment voxels not touching it)."""
    lab, n = ndimage.label(r, FACE6)
    if n <= 1:
        z = np.zeros(r.shape, bool)
        return z, z
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    main = int(np.argmax(sizes))
    near = ndimage.binary_dilation(piece, FACE6)
    touching = np.unique(lab[near & (lab > 0)])
    frag = (lab > 0) & (lab != main)
    touch = frag & np.isin(lab, touching)
    return touch, frag & ~touch


def coclean(
    build: Build, notice: tuple, max_size: float, max_notice: float, max_rounds: int = 30
) -> tuple[bool, str]:
    """Clean `build` in place. Returns (ok, reason when not ok)."""
    T = build.T
    for _ in range(max_rounds):
        touch0, far0 = fragments(build.r[0], build.p[0])
        touch1, far1 = fragments(build.r[1], build.p[1])
        if not (touch0.any() or far0.any() or touch1.any() or far1.any()):
            break
        starts = []
        for k, touch, far in ((0, touch0, far0), (1, touch1, far1)):
            f = np.argwhere(touch)
            other = build.r[1 - k]
            mapped = T.fwd(f) if k == 0 else T.inv(f)
            has = gather(other, mapped, False)
            starts.append(f[has] if k == 0 else mapped[has])
            lone = np.zeros(touch.shape, bool)
            lone[tuple(f[~has].T)] = True
            gone = (lone | far) & build.r[k]
            build.deleted[k] |= gone
            build.r[k] &= ~gone
        s = np.concatenate(starts) if starts else np.zeros((0, 3), int)
        if len(s):
            s = np.unique(s, axis=0)
            s = s[gather(build.r[0], s, False) & gather(build.r[1], T.fwd(s), False)]
            if len(s):
                col = columns(build.r[0], build.r[1], T, s, build.dirs[0])
                build.add_columns(col, np.arange(len(s)))
        if build.size > max_size:
            return False, "too large after co-cleaning"
        if deleted_notice(build, notice) > max_notice:
            return False, "deletes too much noticeable surface"
    else:
        return False, "fragments remain"
    if build.size > max_size:
        return False, "too large after co-cleaning"
    if deleted_notice(build, notice) > max_notice:
        return False, "deletes too much noticeable surface"
    return True, ""


def deleted_notice(build: Build, notice: tuple) -> float:
    return float(notice[0][build.deleted[0]].sum() + notice[1][build.deleted[1]].sum())
