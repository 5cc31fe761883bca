"""Co-seeding (paper section 5.2, step 1-3): corresponding seed voxels, their
extraction directions and the piece transform T_i.

1. Seed candidates: the L boundary voxels of each remaining volume with the
   highest S(v) = 1 / (O(v) A(v)^gamma_A)  (eq. 3), among those that can be
   taken straight out along some axis direction (nothing of R ahead of them).
2. Seed pairs: for every candidate pair, S(v1, v2) = C(v1) C(v2) / dist(F1, F2)
   (eq. 4), F = eigenvalues of the covariance of the local shape around the
   seed (the ~M voxels of R nearest to it, grown face by face); the K best.
3. Piece transform: the principal axes of the two local shapes aligned and
   snapped to the nearest proper axis rotation, once per sign ambiguity of
   the eigenvectors (up to four T_i). A transform is kept only when it maps an
   extraction direction of v1 onto one of v2 (the columns above voxels of the
   piece must correspond), d1 being drawn at random among those.
   (`pair_seeds` rule "free" is our measured alternative, see its docstring.)
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from dissect.core.grid import DIR_VECTORS, FACE6, ROT_DIR, ROTATIONS, ahead, boundary

from .metrics import principal_axes
from .state import Transform


@dataclass
class SeedCandidate:
    voxel: np.ndarray  # (3,)
    free: list[int]  # directions along which it can be taken straight out
    eigvals: np.ndarray  # F = [l1, l2, l3]
    axes: np.ndarray  # principal axes (columns)
    C: float  # compactness


@dataclass
class Seed:
    voxels: tuple[np.ndarray, np.ndarray]
    dirs: tuple[int, int]
    T: Transform
    score: float  # S(v1, v2)
    variant: int  # which sign ambiguity (0..3)
    rank: int = 0  # rank of the seed pair by S(v1, v2)
    region: np.ndarray | None = None  # region seeds: co-expansion stays inside this mask (model 0)


def clear_directions(R: np.ndarray) -> np.ndarray:
    """(6, nx, ny, nz) bool: voxel can translate to infinity along d within R."""
    return np.stack([~ahead(R, d) for d in range(6)])


def local_shape(R: np.ndarray, v: np.ndarray, size: int):
    """Eigenvalues/axes of the ~size voxels of R nearest to v (face-grown)."""
    ball = np.zeros(R.shape, bool)
    ball[tuple(v)] = True
    for _ in range(64):
        if ball.sum() >= size:
            break
        grown = ndimage.binary_dilation(ball, FACE6) & R
        if grown.sum() == ball.sum():
            break
        ball = grown
    _, w, E = principal_axes(np.argwhere(ball).astype(float))
    return w, E


def candidates(
    R: np.ndarray, S: np.ndarray, C: np.ndarray, L: int, size: int
) -> list[SeedCandidate]:
    clear = clear_directions(R)
    idx = np.argwhere(S > 0)
    if len(idx) == 0:
        return []
    vals = S[tuple(idx.T)]
    order = np.lexsort((np.arange(len(idx)), -vals))
    out = []
    for i in order:
        v = idx[i]
        free = [d for d in range(6) if clear[d][tuple(v)]]
        if not free:
            continue
        w, E = local_shape(R, v, size)
        out.append(SeedCandidate(v, free, w, E, float(C[tuple(v)])))
        if len(out) >= L:
            break
    return out


def _sign_variants(E0: np.ndarray, E1: np.ndarray) -> list[np.ndarray]:
    """Snapped rotations for the four sign choices of the first two axes of E1
    (the third follows by the right-hand rule), in a fixed order."""
    B = E0.copy()
    B[:, 2] = np.cross(B[:, 0], B[:, 1])
    out = []
    for s0, s1 in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        A = E1.copy()
        A[:, 0] *= s0
        A[:, 1] *= s1
        A[:, 2] = np.cross(A[:, 0], A[:, 1])
        scores = np.einsum("kij,ij->k", ROTATIONS, A @ B.T)
        out.append(ROTATIONS[int(np.argmax(scores))])
    return out


def rank_pairs(
    cands0: list[SeedCandidate], cands1: list[SeedCandidate], K: int, per_seed: int = 0
) -> list[tuple[float, int, int]]:
    """The K best seed pairs by S(v1, v2) = C(v1) C(v2) / dist(F1, F2), eq. (4),
    as (score, index in cands0, index in cands1).

    per_seed > 0 limits how many pairs may share one seed voxel (our
    extension): when compactness is flat (the first piece) eq. (4) is decided
    by the local shape distance alone and all K pairs tend to share one seed."""
    scored = []
    for i, a in enumerate(cands0):
        for j, b in enumerate(cands1):
            dist = float(np.linalg.norm(a.eigvals - b.eigvals))
            scored.append((a.C * b.C / max(dist, 1e-3), i, j))
    scored.sort(key=lambda s: (-s[0], s[1], s[2]))
    if per_seed <= 0:
        return scored[:K]
    used0, used1, picked = Counter(), Counter(), []
    for sc in scored:
        if used0[sc[1]] < per_seed and used1[sc[2]] < per_seed:
            picked.append(sc)
            used0[sc[1]] += 1
            used1[sc[2]] += 1
            if len(picked) == K:
                break
    return picked


def pair_seeds(
    a: SeedCandidate,
    b: SeedCandidate,
    score: float,
    rank: int,
    rng: np.random.Generator,
    rule: str = "pca",
    R: tuple | None = None,
    tables: ColumnTables | None = None,
    *,
    cap: int = 0,
    per_pair: int = 4,
    radius: int = 3,
) -> list[Seed]:
    """The transforms T_i (and extraction directions) tried for one seed pair.

    rule "pca" (the paper, 5.2 step 3): the rotations snapped from the local
    principal axes, one per sign ambiguity; d1 drawn at random among the
    directions that T maps onto a direction v2 can be taken out along.
    rule "free" (our extension): all 24 rotations and every consistent
    direction, first ranked by the run of corresponding voxels straight below
    the seeds and the local joint volume, then the 8 best checked for room to
    grow without a noticeable deletion (`free_region`); those with room for a
    whole piece are kept, in that order.
    rule "identity": one shape cut into interlocking pieces (`dissect
    interlock`), every piece keeps its place."""

    def seed(rot, d0, variant):
        t = b.voxel - rot @ a.voxel
        return Seed(
            (a.voxel, b.voxel),
            (int(d0), int(ROT_DIR[_rot_index(rot), d0])),
            Transform(rot.astype(np.int64), t.astype(np.int64)),
            score,
            variant,
            rank,
        )

    if rule == "identity":
        return [seed(ROTATIONS[0], d0, v) for v, d0 in enumerate(a.free[:per_pair])]
    if rule == "free":
        out = []
        for rot, d0 in _viable_ranked(a, b, R, radius)[:8]:
            T = Transform(rot.astype(np.int64), (b.voxel - rot @ a.voxel).astype(np.int64))
            if free_region(R, tables, T, d0, a.voxel, radius + 1, cap) >= cap:
                out.append((rot, d0))
        return [seed(rot, d0, v) for v, (rot, d0) in enumerate(out[:per_pair])]
    out, used = [], set()
    for variant, rot in enumerate(_sign_variants(a.axes, b.axes)):
        key = tuple(rot.ravel())
        if key in used:
            continue
        used.add(key)
        ok = [d0 for d0 in a.free if ROT_DIR[_rot_index(rot), d0] in b.free]
        if ok:
            out.append(seed(rot, ok[rng.integers(len(ok))], variant))
    if not out:
        # No snapped transform maps a free direction of v1 onto one of v2:
        # take the best-aligned rotation that does, about a random d2.
        d0 = int(a.free[rng.integers(len(a.free))])
        d1 = int(b.free[rng.integers(len(b.free))])
        cand = [r for r in ROTATIONS if ROT_DIR[_rot_index(r), d0] == d1]
        cand.sort(key=lambda r: -np.abs(np.einsum("ij,ij->j", r @ a.axes, b.axes)).sum())
        out.append(seed(cand[0], d0, 4))
    return out


def _box_points(c, radius, shape):
    lo = np.maximum(c - radius, 0)
    hi = np.minimum(c + radius + 1, shape)
    g = np.stack(np.meshgrid(*[np.arange(lo[i], hi[i]) for i in range(3)], indexing="ij"), -1)
    return g.reshape(-1, 3)


@dataclass
class ColumnTables:
    """Per model k and direction d: run[k][d][p] = number of consecutive
    remaining voxels from p along d (0 if p is not remaining), and
    tail[k][d][p] = total noticeability of the remaining voxels at p and
    beyond along d. With these, the noticeability a column of section 5.2
    would delete is two lookups (see `column_deletion`)."""

    run: list
    tail: list


def _run_and_tail(R: np.ndarray, N: np.ndarray, d: int):
    ax, sgn = d // 2, 1 if d % 2 == 0 else -1
    r = np.moveaxis(R, ax, 0)
    w = np.moveaxis(N * R, ax, 0)
    if sgn < 0:
        r, w = r[::-1], w[::-1]
    run = np.zeros(r.shape, np.int32)
    acc = np.zeros(r.shape[1:], np.int32)
    for i in range(r.shape[0] - 1, -1, -1):
        acc = np.where(r[i], acc + 1, 0)
        run[i] = acc
    tail = np.flip(np.cumsum(np.flip(w, 0), 0), 0)
    if sgn < 0:
        run, tail = run[::-1], tail[::-1]
    return np.moveaxis(run, 0, ax), np.moveaxis(tail, 0, ax)


def column_tables(R: tuple, notice: tuple) -> ColumnTables:
    runs, tails = [], []
    for k in (0, 1):
        rt = [_run_and_tail(R[k], notice[k], d) for d in range(6)]
        runs.append([a for a, _ in rt])
        tails.append([b for _, b in rt])
    return ColumnTables(runs, tails)


def column_deletion(tab: ColumnTables, T: Transform, d0: int, pts: np.ndarray) -> np.ndarray:
    """Noticeability deleted if the column of each point (model-0 coords)
    joined a piece with transform T and direction d0: the run where both
    models are remaining joins the piece, everything remaining beyond it in
    either model is deleted (the same rule as state.columns)."""
    from .state import gather

    d1 = T.dir_fwd(d0)
    q = T.fwd(pts)
    L = np.minimum(gather(tab.run[0][d0], pts, 0), gather(tab.run[1][d1], q, 0))[:, None]
    return gather(tab.tail[0][d0], pts + L * DIR_VECTORS[d0], 0.0) + gather(
        tab.tail[1][d1], q + L * DIR_VECTORS[d1], 0.0
    )


def deletes_nothing(tab: ColumnTables, T: Transform, d0: int, pts: np.ndarray) -> np.ndarray:
    """Mask of the points whose columns (`column_deletion`) delete nothing
    noticeable: the room rule shared by `free_region` and `common_regions`."""
    return column_deletion(tab, T, d0, pts) <= 1e-9


def free_region(
    R: tuple, tab: ColumnTables, T: Transform, d0: int, seed: np.ndarray, radius: int, cap: int
) -> int:
    """Room to grow: the face-connected region around `seed` that a piece with
    transform T and direction d0 could take without deleting a noticeable
    voxel (positions p of R0 with T(p) in R1 whose columns, section 5.2,
    delete nothing noticeable). Returns its size, up to `cap`."""
    from .state import gather

    R0, R1 = R
    pts = _box_points(seed, radius, R0.shape)
    pts = pts[R0[tuple(pts.T)]]
    pts = pts[gather(R1, T.fwd(pts), False)]
    if len(pts) == 0:
        return 0
    ok = pts[deletes_nothing(tab, T, d0, pts)]
    lo = seed - radius
    grid = np.zeros((2 * radius + 1,) * 3, bool)
    grid[tuple((ok - lo).T)] = True
    c = tuple(seed - lo)
    if not grid[c]:
        return 0
    lab, _ = ndimage.label(grid, FACE6)
    return min(cap, int((lab == lab[c]).sum()))


def _viable_ranked(a: SeedCandidate, b: SeedCandidate, R: tuple, radius: int, depth: int = 3):
    """(rotation, d1) pairs by how well a piece can grow from this seed pair:
    first the run of corresponding remaining voxels straight below the seeds
    (against the extraction direction: growth there never forces a deletion),
    then the local joint volume. Only pairs whose seeds have such a voxel.
    All 24 rotations and directions are evaluated at once."""
    from .state import gather

    R0, R1 = R
    box = _box_points(a.voxel, radius, R0.shape)
    box = box[R0[tuple(box.T)]]
    t = b.voxel[None, :] - np.einsum("rij,j->ri", ROTATIONS, a.voxel)  # (24, 3)
    mapped = np.einsum("rij,nj->rni", ROTATIONS, box) + t[:, None, :]  # (24, n, 3)
    joint = gather(R1, mapped, False).sum(1)  # (24,)
    k = np.arange(1, depth + 1)
    below0 = gather(R0, a.voxel - k[None, :, None] * DIR_VECTORS[:, None, :], False)  # (6, depth)
    below1 = gather(R1, b.voxel - k[None, :, None] * DIR_VECTORS[:, None, :], False)
    free0 = np.array(a.free)
    d1 = ROT_DIR[:, free0]  # (24, f)
    ok = np.isin(d1, b.free)
    both = below0[free0][None, :, :] & below1[d1]  # (24, f, depth)
    inward = np.where(both.all(2), depth, np.argmin(both, axis=2))
    ok &= inward > 0
    if not ok.any():
        return []
    pca = [_rot_index(r) for r in _sign_variants(a.axes, b.axes)]
    pca_rank = np.full(len(ROTATIONS), 4)
    for i, r in enumerate(pca):
        pca_rank[r] = min(pca_rank[r], i)
    rr, ff = np.nonzero(ok)
    keys = np.lexsort((free0[ff], rr, pca_rank[rr], -joint[rr], -inward[rr, ff]))
    return [(ROTATIONS[rr[i]], int(free0[ff[i]])) for i in keys]


def _dir_index(v: np.ndarray) -> int:
    return int(np.flatnonzero((DIR_VECTORS == v).all(1))[0])


def _rot_index(rot: np.ndarray) -> int:
    return int(np.flatnonzero((ROTATIONS == rot).all((1, 2)))[0])


def common_regions(R: tuple, tab: ColumnTables, cap: int, transforms: list[Transform]):
    """Room for a whole piece (our extension to 5.2): for each alignment T
    (model 0 -> model 1) and extraction direction d0, the voxels p of R0 with
    T(p) in R1 whose columns (section 5.2) delete nothing noticeable in either
    model; yields (index of T, d0, component mask) for each face-connected
    component of at least `cap` voxels."""
    from .state import gather

    R0, R1 = R
    P0 = np.argwhere(R0)
    if not len(P0) or cap <= 0:
        return
    for ti, T in enumerate(transforms):
        pts = P0[gather(R1, T.fwd(P0), False)]
        if len(pts) < cap:
            continue
        for d0 in range(6):
            ok = pts[deletes_nothing(tab, T, d0, pts)]
            if len(ok) < cap:
                continue
            grid = np.zeros(R0.shape, bool)
            grid[tuple(ok.T)] = True
            lab, n = ndimage.label(grid, FACE6)
            sizes = np.bincount(lab.ravel(), minlength=n + 1)
            for c in np.flatnonzero(sizes[1:] >= cap) + 1:
                yield ti, d0, lab == c


def region_seeds(
    R: tuple,
    tab: ColumnTables,
    S0: np.ndarray,
    cap: int,
    count: int,
    transforms: list[Transform],
    rank0: int = 0,
) -> list[Seed]:
    """Seeds inside common regions (our extension to 5.2): one seed per
    component of `common_regions`, its boundary voxel of R0 with the highest
    S(v) (eq. 3, hard voxels first); the `count` components with the highest
    such S(v) are returned, each with its component as the region that
    co-expansion keeps to (so the piece deletes nothing noticeable). The
    alignments are e.g. the largest overlaps found by FFT
    (`gridops.candidate_transforms`).

    The paper pairs seed voxels first and takes T from the pair, which late
    in the construction misses most such regions: on a sofa-chair state with
    6 pieces left, 741 of 5760 (T, d) have a component of >= 0.6 M voxels."""
    R0 = R[0]
    bnd = boundary(R0)
    opts = []
    for ti, d0, comp in common_regions(R, tab, cap, transforms):
        edge = comp & bnd
        if not edge.any():
            continue
        score = np.where(edge, S0, -np.inf)
        v = np.array(np.unravel_index(int(np.argmax(score)), R0.shape))
        opts.append((-float(score[tuple(v)]), ti, d0, v, comp))
    opts.sort(key=lambda o: o[:3])
    out = []
    for rank, (negs, ti, d0, v, comp) in enumerate(opts[:count]):
        T = transforms[ti]
        out.append(
            Seed(
                (v, T.fwd(v[None])[0]),
                (int(d0), int(T.dir_fwd(d0))),
                T,
                -negs,
                5,
                rank0 + rank,
                comp,
            )
        )
    return out
