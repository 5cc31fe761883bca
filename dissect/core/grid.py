"""Axis directions, proper axis rotations and small voxel-grid helpers.

Conventions (shared/puzzle-format.md): a grid has shape (nx, ny, nz); voxel
(x, y, z) is the unit cube [x, x+1] x [y, y+1] x [z, z+1] in voxel units;
+z is up. Direction index i in 0..5 is DIR_NAMES[i]; the opposite of i is i ^ 1.
"""

import itertools

import numpy as np
from scipy import ndimage

DIR_NAMES = ("+x", "-x", "+y", "-y", "+z", "-z")
DIR_VECTORS = np.array(
    [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)], dtype=np.int64
)
DIR_INDEX = {n: i for i, n in enumerate(DIR_NAMES)}
FACE6 = ndimage.generate_binary_structure(3, 1)  # face-connectivity structuring element


def opposite(d: int) -> int:
    return d ^ 1


def dir_axis(d: int) -> int:
    return d // 2


def dir_sign(d: int) -> int:
    return 1 if d % 2 == 0 else -1


def _proper_rotations() -> np.ndarray:
    mats = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            m = np.zeros((3, 3), dtype=np.int64)
            for r, (c, s) in enumerate(zip(perm, signs)):
                m[r, c] = s
            if round(np.linalg.det(m)) == 1:
                mats.append(m)
    mats.sort(key=lambda m: (not np.array_equal(m, np.eye(3, dtype=np.int64)), m.ravel().tolist()))
    return np.array(mats)


ROTATIONS = _proper_rotations()  # (24, 3, 3); ROTATIONS[0] is the identity
# ROT_DIR[r, d]: index of the direction ROTATIONS[r] @ DIR_VECTORS[d]
ROT_DIR = np.array(
    [
        [int(np.flatnonzero((DIR_VECTORS == R @ v).all(1))[0]) for v in DIR_VECTORS]
        for R in ROTATIONS
    ]
)


def is_proper_axis_rotation(m) -> bool:
    """True iff m is a signed permutation matrix with determinant +1."""
    m = np.asarray(m)
    if m.shape != (3, 3):
        return False
    if not np.all(np.isin(m, (-1, 0, 1))):
        return False
    a = np.abs(m)
    return bool(
        np.all(a.sum(0) == 1) and np.all(a.sum(1) == 1) and round(float(np.linalg.det(m))) == 1
    )


def rotate_direction(rot: np.ndarray, d: int) -> int:
    """Index of the direction R @ DIR_VECTORS[d]."""
    v = rot @ DIR_VECTORS[d]
    return int(np.flatnonzero((DIR_VECTORS == v).all(1))[0])


def shift(mask: np.ndarray, d: int, fill=0) -> np.ndarray:
    """out[p] = mask[p + DIR_VECTORS[d]] (the value of the d-neighbour), `fill` outside."""
    out = np.full_like(mask, fill)
    ax, s = dir_axis(d), dir_sign(d)
    src = [slice(None)] * 3
    dst = [slice(None)] * 3
    if s > 0:
        src[ax], dst[ax] = slice(1, None), slice(None, -1)
    else:
        src[ax], dst[ax] = slice(None, -1), slice(1, None)
    out[tuple(dst)] = mask[tuple(src)]
    return out


def ahead(mask: np.ndarray, d: int) -> np.ndarray:
    """out[p] is True iff some voxel p + k*d (k >= 1) is set in mask: the ray
    from p along d (excluding p) hits the mask. Vectorised with a cumulative OR."""
    ax, s = dir_axis(d), dir_sign(d)
    m = mask.astype(bool)
    if s > 0:
        acc = np.flip(np.logical_or.accumulate(np.flip(m, ax), axis=ax), ax)
    else:
        acc = np.logical_or.accumulate(m, axis=ax)
    return shift(acc, d, fill=False)


def behind_or_self(mask: np.ndarray, d: int) -> np.ndarray:
    """out[p] True iff p or some p - k*d is in mask (the 'shadow' of mask cast along d)."""
    ax, s = dir_axis(d), dir_sign(d)
    m = mask.astype(bool)
    if s > 0:
        return np.logical_or.accumulate(m, axis=ax)
    return np.flip(np.logical_or.accumulate(np.flip(m, ax), axis=ax), ax)


def interior(mask: np.ndarray) -> np.ndarray:
    """Voxels of mask whose six face neighbours are all in mask (outside counts as empty)."""
    m = mask.astype(bool)
    out = m.copy()
    for d in range(6):
        out &= shift(m, d, fill=False)
    return out


def boundary(mask: np.ndarray) -> np.ndarray:
    """Voxels of mask with at least one face neighbour outside mask; the same
    definition as shared/tools/verify_puzzle.py uses for 'boundary voxels'."""
    m = mask.astype(bool)
    return m & ~interior(m)


def n_components(mask: np.ndarray) -> int:
    """Number of face-connected components of mask."""
    return int(ndimage.label(mask, structure=FACE6)[1])


def is_connected(mask: np.ndarray) -> bool:
    return n_components(mask) == 1


def largest_component(mask: np.ndarray) -> np.ndarray:
    lab, n = ndimage.label(mask, structure=FACE6)
    if n <= 1:
        return mask.astype(bool)
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    return lab == int(np.argmax(sizes))


def neighbour_count(mask: np.ndarray) -> np.ndarray:
    """Number of face neighbours of each voxel that are in mask."""
    m = mask.astype(np.int32)
    out = np.zeros_like(m)
    for d in range(6):
        out += shift(m, d)
    return out


def crop_box(mask: np.ndarray):
    """Slices of the tight bounding box of mask (raises on an empty mask)."""
    idx = np.argwhere(mask)
    lo, hi = idx.min(0), idx.max(0) + 1
    return tuple(slice(int(a), int(b)) for a, b in zip(lo, hi))
