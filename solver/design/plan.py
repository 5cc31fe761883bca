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

With three or more shapes a chunk is a set of model-0 voxels whose image under
its own transform lies in every other model (`common_chunks_n`), and a seed
pair holds a voxel of every model.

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
    """A set of model-0 voxels (bool grid) whose image under `transform` lies in model 1
    (and under more[k - 2] in model k, for three or more models)."""

    transform: Transform
    mask0: np.ndarray
    more: tuple[Transform, ...] = ()

    @property
    def size(self) -> int:
        return int(self.mask0.sum())


@dataclass(frozen=True)
class SeedPair:
    """Where one piece starts: voxel0 in model 0, voxel1 = transform(voxel0) in model 1
    (and more[k - 2] = (voxel, transform) in model k, for three or more models)."""

    voxel0: tuple[int, int, int]
    voxel1: tuple[int, int, int]
    transform: Transform
    chunk: int
    more: tuple[tuple[tuple[int, int, int], Transform], ...] = ()

    @property
    def voxels(self) -> tuple:
        """The seed voxel in each model."""
        return (self.voxel0, self.voxel1, *(v for v, _ in self.more))

    def to(self, k: int) -> Transform:
        """The chunk's map model 0 -> model k (k >= 1)."""
        return self.transform if k == 1 else self.more[k - 2][1]


@dataclass(frozen=True)
class Plan:
    chunks: list[Chunk]
    pieces_per_chunk: list[int]  # aligned with chunks (0 for chunks beyond m)
    seeds: list[SeedPair]
    leftover: tuple[int, ...]  # voxels of each model in no chunk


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


def common_chunks_n(
    occs, lo: int, *, per_rotation: int = 2, limit: int = 48, rotations: np.ndarray = ROTATIONS
) -> tuple[list[Chunk], list[np.ndarray]]:
    """common_chunks for three or more models: the candidate alignments of model 0
    with each other model, combined model by model (a beam of the `limit` combinations
    with the most model-0 voxels landing in every model so far), and under the best
    combination the largest face-connected set of model-0 voxels landing in all."""
    r = [o.astype(bool).copy() for o in occs]
    chunks: list[Chunk] = []
    while True:
        v0 = np.argwhere(r[0])
        beam = [((), np.ones(len(v0), bool))]
        for k in range(1, len(r)):
            cands = candidate_transforms(
                r[0], r[k], lo, per_rotation=per_rotation, limit=limit, rotations=rotations
            )
            hits = [gather(r[k], T.fwd(v0), False) for T in cands]
            grown = [(ts + (T,), hit & h) for ts, hit in beam for T, h in zip(cands, hits)]
            grown.sort(key=lambda c: -int(c[1].sum()))  # stable: ties keep the ranking
            beam = grown[:limit]
        best, best_ts, best_n = None, None, 0
        for ts, hit in beam:
            if int(hit.sum()) <= best_n:  # sorted: no later combination can beat the best
                break
            overlap = np.zeros(r[0].shape, bool)
            overlap[tuple(v0[hit].T)] = True
            comp = largest_component(overlap)
            if int(comp.sum()) > best_n:
                best, best_ts, best_n = comp, ts, int(comp.sum())
        if best is None or best_n < lo:
            return chunks, r
        chunks.append(Chunk(best_ts[0], best, tuple(best_ts[1:])))
        r[0] &= ~best
        for k, T in enumerate(best_ts, start=1):
            r[k][tuple(T.fwd(np.argwhere(best)).T)] = False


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
    more=(),
    rotations: np.ndarray = ROTATIONS,
) -> Plan:
    """The plan of the module docstring for m pieces of at least `lo` voxels
    (`more`: the occupancy grids of a third, fourth ... model; `rotations`: the
    chunks' rotations, a planar puzzle's 8)."""
    if more:
        chunks, left = common_chunks_n((occ0, occ1, *more), lo, rotations=rotations)
    else:
        chunks, *left = common_chunks(occ0, occ1, lo, rotations=rotations)
    counts = share_pieces([c.size for c in chunks], m)
    seeds = []

    def image(T, s):
        return tuple(int(x) for x in T.fwd(np.asarray(s)[None])[0])

    for ci, (chunk, k) in enumerate(zip(chunks, counts)):
        if k == 0:
            continue
        for s in spread_seeds(chunk.mask0, min(k, chunk.size), rng):
            extra = tuple((image(T, s), T) for T in chunk.more)
            seeds.append(SeedPair(s, image(chunk.transform, s), chunk.transform, ci, extra))
    return Plan(chunks, counts, seeds, tuple(int(g.sum()) for g in left))
