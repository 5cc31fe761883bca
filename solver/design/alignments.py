"""Alignments of the two remaining volumes: candidate transforms ranked by their FFT overlap."""

from __future__ import annotations

import numpy as np

from dissect.core.grid import ROTATIONS

from .state import Transform


def candidate_transforms(
    R0: np.ndarray,
    R1: np.ndarray,
    lo: int,
    per_rotation: int = 3,
    limit: int = 24,
    rotations: np.ndarray = ROTATIONS,
) -> list[Transform]:
    """The alignments model 0 -> model 1 under which at least `lo` voxels of
    R0 land in R1: for each of the 24 rotations the `per_rotation` best
    translations (overlap counted for every translation at once by FFT
    correlation), the `limit` best overall, largest overlap first. `rotations`:
    those tried (a planar puzzle's 8: dissect.core.planar)."""
    from scipy.signal import correlate

    V0 = np.argwhere(R0)
    if not len(V0) or not R1.any():
        return []
    R1f = R1.astype(float)
    found = []
    for r, rot in enumerate(rotations):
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
