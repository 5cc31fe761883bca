"""Stabilize a piece (paper section 5.3) with the formal model (4.3).

For the dissected P_i, each model is checked against the formal model with
every earlier neighbouring piece as P_t and with R_i alone. When no option is
met in a model, the option with the fewest missing blocking directions of
R_i on P_i is chosen, and a co-blocking structure is added to P_i:

- blockee candidates: voxels of R_i near P_i (breadth-first, by face steps)
  whose neighbours along every missing direction are in R_i (those
  neighbours become the blocking voxels B_l); with no missing directions in a
  model, any nearby voxel;
- blockee pairs: candidates of model 1 whose image under T_i is a candidate
  in model 2; the N nearest (summed BFS distance) are tried;
- for each pair a shortest path from P_i to the blockee inside R_i of both
  models, avoiding the blocking voxels and the voxels below them along d_i
  (those would have to leave with the piece); every voxel on the path takes
  its column along d_i with it, and voxels without a counterpart in the
  other model are deleted;
- the structure with the least total E (eq. 5) is kept.
The check is repeated (the structure changes the blocking relations) a few
times before the candidate is given up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from dissect.core.blocking import blocking_graphs
from dissect.core.grid import DIR_VECTORS, FACE6, ahead, shift

from .coexpanding import Build
from .formal_model import Option, best_option
from .params import StabilizeParams
from .state import State, column_cost, columns, gather


@dataclass
class StabilizeResult:
    ok: bool
    options: tuple[Option | None, Option | None]
    structures: int = 0
    reason: str = ""


def assembly_labels(state: State, build: Build, k: int) -> tuple[np.ndarray, int, int]:
    """Labels of [P_1..P_{i-1}, P_i, R_i] in model k; returns (grid, i, r)."""
    i = state.n + 1
    r = i + 1
    g = np.where(state.lab[k] > 0, state.lab[k], 0).astype(np.int32)
    g[build.p[k]] = i
    g[build.r[k]] = r
    return g, i, r


def analyse(state: State, build: Build) -> tuple[Option, Option, list[np.ndarray]]:
    """Per model, the option of the paper's formal model (4.3) with the fewest
    missing blocking directions."""
    opts, graphs = [], []
    for k in (0, 1):
        g, i, r = assembly_labels(state, build, k)
        G = blocking_graphs(g, r)
        dirs = {p.id: p.dirs[k] for p in state.pieces}
        dirs[i] = build.dirs[k]
        opts.append(best_option(G, i, dirs, r))
        graphs.append(G)
    return opts[0], opts[1], graphs


def _bfs_distance(sources: np.ndarray, allowed: np.ndarray, limit: int) -> np.ndarray:
    """Face-step distance from `sources` through `allowed` (-1 unreached)."""
    dist = np.full(allowed.shape, -1, dtype=np.int32)
    front = sources.copy()
    dist[front] = 0
    seen = front.copy()
    for step in range(1, limit + 1):
        front = ndimage.binary_dilation(front, FACE6) & allowed & ~seen
        if not front.any():
            break
        dist[front] = step
        seen |= front
    return dist


def blockee_candidates(build: Build, k: int, missing, radius: int) -> tuple[np.ndarray, np.ndarray]:
    """Candidate blockees in model k: (count grid, BFS distance). count[v] is
    the number of missing directions along which v's neighbour is in R_i
    (those neighbours would block); -1 where v is not a nearby voxel of R_i."""
    r = build.r[k]
    dist = _bfs_distance(build.p[k], r | build.p[k], radius)
    near = (dist > 0) & r
    count = np.where(near, 0, -1)
    for d in missing:
        count += (near & shift(r, d, fill=False)).astype(int)
    return count, dist


def _path(dist: np.ndarray, target: np.ndarray, rng: np.random.Generator) -> list[np.ndarray]:
    """Walk back from target to distance 0 along decreasing distance."""
    path = [target]
    cur = target
    while dist[tuple(cur)] > 1:
        nxt = [cur + v for v in DIR_VECTORS]
        nxt = [
            q
            for q in nxt
            if np.all(q >= 0) and np.all(q < dist.shape) and dist[tuple(q)] == dist[tuple(cur)] - 1
        ]
        cur = nxt[int(rng.integers(len(nxt)))]
        path.append(cur)
    return path[::-1]


def coblocking(
    build: Build,
    missing: tuple,
    ao: tuple,
    notice: tuple,
    params: StabilizeParams,
    omega: float,
    rng,
) -> Build | None:
    """The least-E co-blocking structure for the missing directions of both
    models, applied to a copy of `build` (None when no structure is found)."""
    T = build.T
    radius = params.blockee_radius_voxels
    cnt0, dist0 = blockee_candidates(build, 0, missing[0], radius)
    cnt1, dist1 = blockee_candidates(build, 1, missing[1], radius)
    c0 = np.argwhere(cnt0 >= 0)
    if len(c0) == 0:
        return None
    c1 = T.fwd(c0)
    n1 = gather(cnt1, c1, -1)
    keep = n1 >= 0
    c0, c1, n0, n1 = c0[keep], c1[keep], cnt0[tuple(c0[keep].T)], n1[keep]
    # Blockee pairs: those covering every missing direction in both models
    # (the paper's candidates); when there are none, the pairs covering the
    # most, so that a later round covers the rest.
    cover = n0 + n1
    full = (n0 == len(missing[0])) & (n1 == len(missing[1]))
    if full.any():
        sel = full
    else:
        sel = cover == cover.max() if len(cover) and cover.max() > 0 else np.zeros(len(cover), bool)
    if not sel.any():
        return None
    c0, c1 = c0[sel], c1[sel]
    score = dist0[tuple(c0.T)] + gather(dist1, c1, 0)
    order = np.lexsort((np.arange(len(c0)), score))[: params.blockee_pairs]
    best, best_e = None, np.inf
    for idx in order:
        b0, b1 = c0[idx], c1[idx]
        forb = []
        for k, b, miss in ((0, b0, missing[0]), (1, b1, missing[1])):
            B = np.zeros(build.r[k].shape, bool)
            for d in miss:
                q = b + DIR_VECTORS[d]
                if np.all(q >= 0) and np.all(q < B.shape) and build.r[k][tuple(q)]:
                    B[tuple(q)] = True
            forb.append(B | ahead(B, build.dirs[k]))
        allowed = build.r[0] & ~forb[0]
        pts = np.argwhere(allowed)
        keep = gather(build.r[1] & ~forb[1], T.fwd(pts), False)
        allowed = np.zeros_like(allowed)
        allowed[tuple(pts[keep].T)] = True
        if not allowed[tuple(b0)]:
            continue
        dist = _bfs_distance(build.p[0], allowed | build.p[0], int(score[idx]) + radius)
        if dist[tuple(b0)] <= 0:
            continue
        path = np.array(_path(dist, b0, rng))
        col = columns(build.r[0], build.r[1], T, path, build.dirs[0])
        e = float(column_cost(col, ao[0], ao[1], notice[0], notice[1], omega).sum())
        if e < best_e:
            cand = build.copy()
            cand.add_columns(col, np.arange(len(path)))
            best, best_e = cand, e
    return best


def stabilize(
    state: State, build: Build, ao: tuple, notice: tuple, params: StabilizeParams, omega: float, rng
) -> tuple[Build, StabilizeResult]:
    """Make P_i satisfy the formal model in both models (section 5.3); omega
    weighs the structures' E (eq. 5) as in co-expanding."""
    added = 0
    for _ in range(params.stabilize_rounds):
        o0, o1, _ = analyse(state, build)
        if not o0.missing and not o1.missing:
            return build, StabilizeResult(True, (o0, o1), added)
        nxt = coblocking(build, (o0.missing, o1.missing), ao, notice, params, omega, rng)
        if nxt is None:
            return build, StabilizeResult(False, (o0, o1), added, "no co-blocking structure")
        build = nxt
        added += 1
    o0, o1, _ = analyse(state, build)
    ok = not o0.missing and not o1.missing
    return build, StabilizeResult(
        ok, (o0, o1), added, "" if ok else "still missing blocking directions"
    )
