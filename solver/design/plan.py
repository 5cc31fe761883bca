"""A global plan of the dissection (our extension, `method="plan"`).

The paper grows one piece at a time and cannot see whether the two remaining
volumes can still be cut into common pieces (docs/solver.md: they drift apart).
The plan looks at the whole of both shapes first:

- common chunks: for the two remaining volumes, the best alignments (all 24
  rotations, best translations by FFT overlap: `alignments.candidate_transforms`),
  and under each the largest face-connected set of voxels of model 0 whose image
  lies in model 1 (the same shape in both forms by construction); the largest
  is taken from both and the search repeats until no chunk of `lo` voxels is
  left;
- pieces per chunk: the m pieces are shared out in proportion to chunk size
  (largest remainder, at least one each);
- seed pairs: in each chunk, its pieces' seed voxels are spread by k-means over
  the chunk's voxels (model 0) and mapped into model 1 by the chunk's transform.

The seed pairs and transforms are where `planned.py` places the pieces; the
chunks themselves are not kept (rigid chunk layouts cannot be taken apart:
../shared/research/chunk-first.md).
Coordinates are voxel indices of each model's grid, +z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.grid import ROTATIONS, largest_component

from .alignments import candidate_transforms
from .state import Transform, gather


@dataclass(frozen=True)
class Chunk:
    """A set of model-0 voxels (bool grid) whose image under `transform` lies in model 1."""

    transform: Transform
    mask0: np.ndarray

    @property
    def size(self) -> int:
        return int(self.mask0.sum())


@dataclass(frozen=True)
class SeedPair:
    """Where one piece starts: voxel0 in model 0, voxel1 = transform(voxel0) in model 1."""

    voxel0: tuple[int, int, int]
    voxel1: tuple[int, int, int]
    transform: Transform
    chunk: int


@dataclass(frozen=True)
class Plan:
    chunks: list[Chunk]
    pieces_per_chunk: list[int]  # aligned with chunks (0 for chunks beyond m)
    seeds: list[SeedPair]
    leftover: tuple[int, int]  # voxels of each model in no chunk


def common_chunks(
    occ0: np.ndarray,
    occ1: np.ndarray,
    lo: int,
    *,
    per_rotation: int = 2,
    limit: int = 48,
    rotations: np.ndarray = ROTATIONS,
) -> tuple[list[Chunk], np.ndarray, np.ndarray]:
    """Greedy largest common chunks of at least `lo` voxels; returns the chunks
    (largest first) and the voxels of each model left in no chunk. `rotations`:
    the alignments' rotations (a planar puzzle's 8)."""
    r0, r1 = occ0.astype(bool).copy(), occ1.astype(bool).copy()
    chunks: list[Chunk] = []
    while True:
        best, best_t, best_n = None, None, 0
        v0 = np.argwhere(r0)
        for T in candidate_transforms(
            r0, r1, lo, per_rotation=per_rotation, limit=limit, rotations=rotations
        ):
            hit = gather(r1, T.fwd(v0), False)
            if int(hit.sum()) <= best_n:  # the component cannot beat the best
                continue
            overlap = np.zeros(r0.shape, bool)
            overlap[tuple(v0[hit].T)] = True
            comp = largest_component(overlap)
            n = int(comp.sum())
            if n > best_n:
                best, best_t, best_n = comp, T, n
        if best is None or best_n < lo:
            return chunks, r0, r1
        chunks.append(Chunk(best_t, best))
        r0 &= ~best
        r1[tuple(best_t.fwd(np.argwhere(best)).T)] = False


def share_pieces(sizes: list[int], m: int) -> list[int]:
    """m pieces over chunks of these sizes, in proportion (largest remainder),
    at least one per chunk; only the m largest chunks get pieces."""
    sizes = np.asarray(sizes, dtype=float)
    out = np.zeros(len(sizes), dtype=int)
    if not len(sizes):
        return out.tolist()
    take = np.argsort(-sizes, kind="stable")[:m]
    q = sizes[take] / sizes[take].sum() * m
    n = np.maximum(1, np.floor(q)).astype(int)
    while n.sum() > m:
        i = int(np.argmax(np.where(n > 1, n - q, -np.inf)))
        n[i] -= 1
    while n.sum() < m:
        n[int(np.argmax(q - n))] += 1
    out[take] = n
    return out.tolist()


def spread_seeds(mask: np.ndarray, k: int, rng: np.random.Generator, iterations: int = 8):
    """k distinct voxels of `mask` spread over it: farthest-point start, then
    k-means (Lloyd) on the voxel centres, each centre snapped to a voxel."""
    pts = np.argwhere(mask).astype(float)
    centres = [pts[int(rng.integers(len(pts)))]]
    for _ in range(k - 1):
        d = np.min([((pts - c) ** 2).sum(1) for c in centres], axis=0)
        centres.append(pts[int(np.argmax(d))])
    c = np.array(centres)
    for _ in range(iterations):
        near = np.argmin(((pts[:, None] - c[None]) ** 2).sum(2), axis=1)
        for i in range(k):
            if (near == i).any():
                c[i] = pts[near == i].mean(0)
    seeds = []
    free = pts.copy()
    for q in c:
        i = int(np.argmin(((free - q) ** 2).sum(1)))
        seeds.append(tuple(int(x) for x in free[i]))
        free = np.delete(free, i, axis=0)
    return seeds


def make_plan(
    occ0: np.ndarray,
    occ1: np.ndarray,
    m: int,
    lo: int,
    rng: np.random.Generator,
    rotations: np.ndarray = ROTATIONS,
) -> Plan:
    """The plan of the module docstring for m pieces of at least `lo` voxels
    (`rotations`: the chunks' rotations, a planar puzzle's 8)."""
    chunks, left0, left1 = common_chunks(occ0, occ1, lo, rotations=rotations)
    counts = share_pieces([c.size for c in chunks], m)
    seeds = []
    for ci, (chunk, k) in enumerate(zip(chunks, counts)):
        if k == 0:
            continue
        for s in spread_seeds(chunk.mask0, min(k, chunk.size), rng):
            s1 = chunk.transform.fwd(np.asarray(s)[None])[0]
            seeds.append(SeedPair(s, tuple(int(x) for x in s1), chunk.transform, ci))
    return Plan(chunks, counts, seeds, (int(left0.sum()), int(left1.sum())))
