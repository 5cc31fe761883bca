"""Small operations on the two remaining volumes under an alignment."""
from __future__ import annotations

import numpy as np

from dissect.core.grid import ROTATIONS
from .state import Transform, gather


def orphan_sets(R: tuple, T: Transform) -> tuple[np.ndarray, np.ndarray]:
    """Voxels of each remaining volume without a counterpart in the other
    under the alignment T (model 0 -> model 1): the non-overlap, in each
    model's own coordinates."""
    R0, R1 = R
    V0 = np.argwhere(R0)
    X0 = np.zeros(R0.shape, bool)
    X0[tuple(V0[~gather(R1, T.fwd(V0), False)].T)] = True
    V1 = np.argwhere(R1)
    X1 = np.zeros(R1.shape, bool)
    X1[tuple(V1[~gather(R0, T.inv(V1), False)].T)] = True
    return X0, X1


def candidate_transforms(R0: np.ndarray, R1: np.ndarray, lo: int, per_rotation: int = 3,
                         limit: int = 24) -> list[Transform]:
    """The alignments model 0 -> model 1 under which at least `lo` voxels of
    R0 land in R1: for each of the 24 rotations the `per_rotation` best
    translations (overlap counted for every translation at once by FFT
    correlation), the `limit` best overall, largest overlap first."""
    from scipy.signal import correlate
    V0 = np.argwhere(R0)
    if not len(V0) or not R1.any():
        return []
    R1f = R1.astype(float)
    found = []
    for r, rot in enumerate(ROTATIONS):
        P = V0 @ rot.T
        o = -P.min(0)
        P = P + o
        A = np.zeros(tuple(P.max(0) + 1))
        A[tuple(P.T)] = 1.0
        C = np.rint(correlate(R1f, A, mode="full", method="fft")).astype(np.int64)
        best = np.argsort(-C, axis=None, kind="stable")[:per_rotation]
        for flat in best:
            kk = np.array(np.unravel_index(flat, C.shape))
            cnt = int(C[tuple(kk)])
            if cnt < lo:
                continue
            t = o + kk - (np.array(A.shape) - 1)
            found.append((-cnt, r, int(flat), Transform(rot.astype(np.int64), t.astype(np.int64))))
    found.sort(key=lambda c: c[:3])
    return [c[3] for c in found[:limit]]
