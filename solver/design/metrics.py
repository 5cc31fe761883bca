"""Solution metrics (paper section 5.1).

All grids are in voxel units. Compatibility, compactness and accessibility are
recomputed on the remaining volumes R_i after each piece; noticeability comes
from the voxelizer and is computed once.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from dissect.core.grid import ROTATIONS, boundary, neighbour_count, shift

from .state import Transform

# ------------------------------------------------------------ accessibility


def accessibility(R: np.ndarray, alpha: float = 0.1, j: int = 3) -> np.ndarray:
    """A_j(v) of [SFCO12]: A_0 = number of face neighbours in R;
    A_j = A_{j-1} + alpha^j * sum of A_{j-1} over the neighbours in R.
    Zero outside R."""
    R = R.astype(bool)
    A = neighbour_count(R).astype(np.float64) * R
    for level in range(1, j + 1):
        s = np.zeros_like(A)
        for d in range(6):
            s += shift(A, d)
        A = (A + alpha**level * s) * R
    return A


# --------------------------------------------------------------- compactness


def compactness(R: np.ndarray, original: np.ndarray, diag: float) -> np.ndarray:
    """C(v) = delta - min over v_b of dist(v, v_b), eq. (2), on the boundary
    voxels of R; {v_b} are boundary voxels of R that are not on the boundary of
    the model (they touch extracted or deleted voxels). Before any piece is
    extracted {v_b} is empty and C = delta everywhere."""
    R = R.astype(bool)
    bR = boundary(R)
    vb = _touches_removed(R, original)
    C = np.zeros(R.shape)
    if vb.any():
        dist = ndimage.distance_transform_edt(~vb)
        C[bR] = diag - dist[bR]
    else:
        C[bR] = diag
    return C


def _touches_removed(R: np.ndarray, original: np.ndarray) -> np.ndarray:
    """Voxels of R with a face neighbour inside the original but not in R
    (an extracted or deleted voxel)."""
    removed = original.astype(bool) & ~R
    out = np.zeros_like(R)
    for d in range(6):
        out |= shift(removed, d, fill=False)
    return R & out


# ------------------------------------------------------------- compatibility


def principal_axes(pts: np.ndarray):
    """Centroid, eigenvalues (descending) and eigenvectors (columns) of the
    covariance of voxel centres."""
    c = pts.mean(0)
    cov = np.cov((pts - c).T) if len(pts) > 1 else np.zeros((3, 3))
    w, v = np.linalg.eigh(cov)
    order = np.argsort(w)[::-1]
    return c, w[order], v[:, order]


def snapped_rotations(E0: np.ndarray, E1: np.ndarray) -> list[np.ndarray]:
    """The proper axis rotations closest to the rotations taking the principal
    axes E0 onto E1 under the four sign ambiguities of the eigenvectors."""
    out, seen = [], set()
    for s0 in (1, -1):
        for s1 in (1, -1):
            A = E1.copy()
            A[:, 0] *= s0
            A[:, 1] *= s1
            A[:, 2] = np.cross(A[:, 0], A[:, 1])
            B = E0.copy()
            B[:, 2] = np.cross(B[:, 0], B[:, 1])
            Q = A @ B.T
            scores = np.einsum("kij,ij->k", ROTATIONS, Q)
            idx = int(np.argmax(scores))
            if idx not in seen:
                seen.add(idx)
                out.append(ROTATIONS[idx])
    return out


def overlap_counts(
    V0: np.ndarray, R1: np.ndarray, rot: np.ndarray, t0: np.ndarray, radius: int
) -> tuple:
    """Overlap |T(R0) & R1| for T = (rot, t0 + delta), all delta in
    [-radius, radius]^3. Returns (best count, best translation)."""
    W = V0 @ rot.T + t0
    r = np.arange(-radius, radius + 1)
    deltas = np.stack(np.meshgrid(r, r, r, indexing="ij"), -1).reshape(-1, 3)
    dims = np.array(R1.shape)
    best, best_t = -1, t0
    # chunk over deltas to bound memory
    for i in range(0, len(deltas), 64):
        P = W[None, :, :] + deltas[i : i + 64, None, :]
        ok = np.all((P >= 0) & (P < dims), axis=-1)
        hit = np.zeros(ok.shape, dtype=bool)
        q = P[ok]
        hit[ok] = R1[q[:, 0], q[:, 1], q[:, 2]]
        cnt = hit.sum(1)
        j = int(np.argmax(cnt))
        if cnt[j] > best:
            best, best_t = int(cnt[j]), t0 + deltas[i + j]
    return best, best_t


def best_overlap(
    R0: np.ndarray,
    R1: np.ndarray,
    all_rotations: bool = True,
    radius: int = 2,
    extra: list[np.ndarray] | None = None,
) -> tuple[Transform, int]:
    """The largest overlap of two voxel sets (section 5.1): centroids and
    principal axes aligned and snapped to proper axis rotations (all 24 when
    `all_rotations`), then small axis-aligned translations (+-radius voxels).
    Returns (T: model 0 -> model 1, overlap voxel count)."""
    V0, V1 = np.argwhere(R0), np.argwhere(R1)
    c0, _, E0 = principal_axes(V0.astype(float))
    c1, _, E1 = principal_axes(V1.astype(float))
    rots = list(ROTATIONS) if all_rotations else snapped_rotations(E0, E1)
    for r in extra or []:
        if not any(np.array_equal(r, q) for q in rots):
            rots.append(r)
    best = (-1, None)
    for rot in rots:
        t0 = np.round(c1 - rot @ c0).astype(np.int64)
        cnt, t = overlap_counts(V0, R1, rot, t0, radius)
        if cnt > best[0]:
            best = (cnt, Transform(rot.astype(np.int64), t.astype(np.int64)))
    return best[1], best[0]


def overlap_candidates(
    R0: np.ndarray, R1: np.ndarray, k: int = 3, radius: int = 2
) -> list[tuple[Transform, int]]:
    """The k best distinct alignments (one per rotation) by overlap count."""
    V0, V1 = np.argwhere(R0), np.argwhere(R1)
    c0 = V0.mean(0)
    c1 = V1.mean(0)
    out = []
    for rot in ROTATIONS:
        t0 = np.round(c1 - rot @ c0).astype(np.int64)
        cnt, t = overlap_counts(V0, R1, rot, t0, radius)
        out.append((cnt, Transform(rot.astype(np.int64), t.astype(np.int64))))
    out.sort(key=lambda c: -c[0])
    return [(T, c) for c, T in out[:k]]


def signed_distance(mask: np.ndarray) -> np.ndarray:
    """Signed Euclidean distance (voxels) to the boundary of mask: positive
    outside, negative inside (a voxel inside at distance 1 from outside: -1)."""
    mask = mask.astype(bool)
    if not mask.any():
        return np.full(mask.shape, 1e3)
    pad = np.pad(mask, 1)
    out = ndimage.distance_transform_edt(~pad)[1:-1, 1:-1, 1:-1]
    inn = ndimage.distance_transform_edt(pad)[1:-1, 1:-1, 1:-1]
    return np.where(mask, -inn + 0.5, out - 0.5)


def compatibility(R0: np.ndarray, R1: np.ndarray, T: Transform) -> tuple[np.ndarray, np.ndarray]:
    """O(v) = 1 / (1 + exp(SDF(v))), eq. (1), in each model, where SDF is the
    signed distance to the boundary of the overlap of the aligned models."""
    from .state import gather

    V0 = np.argwhere(R0)
    in1 = gather(R1, T.fwd(V0), False)
    ov0 = np.zeros(R0.shape, bool)
    ov0[tuple(V0[in1].T)] = True
    V1 = np.argwhere(R1)
    in0 = gather(R0, T.inv(V1), False)
    ov1 = np.zeros(R1.shape, bool)
    ov1[tuple(V1[in0].T)] = True
    out = []
    for R, ov in ((R0, ov0), (R1, ov1)):
        O = 1.0 / (1.0 + np.exp(np.clip(signed_distance(ov), -50, 50)))
        out.append(np.where(R, O, 0.0))
    return out[0], out[1]


# ----------------------------------------------------------------- seeding


def seed_suitability(R: np.ndarray, O: np.ndarray, A: np.ndarray, gamma: float = 3.0) -> np.ndarray:
    """S(v) = 1 / (O(v) A(v)^gamma_A), eq. (3), on the boundary voxels of R (0 elsewhere)."""
    b = boundary(R)
    S = np.zeros(R.shape)
    S[b] = 1.0 / (np.maximum(O[b], 1e-12) * np.maximum(A[b], 1e-6) ** gamma)
    return S
