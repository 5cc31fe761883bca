"""Iterate piece construction (paper section 5.4): a construction tree.

Each node is a state after i pieces; expanding it dissects candidates for
P_{i+1} from K seed pairs (x up to four transforms), co-expands, co-cleans
and stabilizes them, keeps the valid ones (size in [0.6 M, 1.4 M], deleted
noticeability below alpha = 0.05 M, no blocking voxel set of an earlier
piece emptied; plus connectivity, removability and - our addition - an exact
generalized-interlocking check of the intermediate assembly) and ranks them
by F = 1.0 F1 + 0.5 F2 - 2.5 F3 (eq. 6). At most K children are kept and
visited depth-first, best first; a node without valid children backtracks to
the next sibling of its parent. After n = m - 1 pieces the last piece R_n is
the set of corresponding voxels of R_n^1 and R_n^2 (the largest overlap),
the rest is deleted, and it is checked like the others.
"""
from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from dissect.core.blocking import blocking_graphs, gi_fast, removable
from .cocleaning import coclean, deleted_notice
from .coexpanding import Build, coexpand
from .coseeding import candidates, column_tables, orphan_seeds, orphan_transforms, pair_seeds, rank_pairs, region_seeds, room_share
from dissect.core.grid import ahead, is_connected, shift
from .alignments import candidate_transforms
from .metrics import accessibility, best_overlap, compactness, compatibility, seed_suitability
from .params import Params
from .stabilize import stabilize
from .state import DELETED, Inputs, PieceRecord, State, Transform, gather


class TimeLimit(Exception):
    def __init__(self, best: State | None):
        super().__init__("time limit")
        self.best = best


@dataclass
class Stats:
    nodes: int = 0
    candidates: int = 0
    accepted: int = 0
    backtracks: int = 0
    rejected: Counter = field(default_factory=Counter)
    final_attempts: int = 0
    endgame_attempts: int = 0
    exact_end_attempts: int = 0
    exact_end_conflicts: int = 0
    coblocking_structures: int = 0
    region_candidates: int = 0
    region_valid: int = 0
    seconds: Counter = field(default_factory=Counter)
    depth_nodes: Counter = field(default_factory=Counter)
    depth_valid: Counter = field(default_factory=Counter)

    def to_dict(self) -> dict:
        return {"nodes_expanded": self.nodes, "candidates_generated": self.candidates,
                "candidates_valid": self.accepted, "backtracks": self.backtracks,
                "rejected": dict(sorted(self.rejected.items())),
                "last_piece_attempts": self.final_attempts,
                "endgame_attempts": self.endgame_attempts,
                "exact_end_attempts": self.exact_end_attempts,
                "exact_end_conflicts": self.exact_end_conflicts,
                "coblocking_structures": self.coblocking_structures,
                "region_candidates": self.region_candidates,
                "region_valid": self.region_valid,
                "seconds_by_step": {k: round(v, 3) for k, v in sorted(self.seconds.items())},
                "nodes_by_depth": dict(sorted(self.depth_nodes.items())),
                "valid_by_depth": dict(sorted(self.depth_valid.items()))}


@dataclass
class Child:
    F: float
    state: State
    record: PieceRecord


class _Timer:
    def __init__(self, stats: Stats, key: str):
        self.stats, self.key = stats, key

    def __enter__(self):
        self.t = time.perf_counter()

    def __exit__(self, *a):
        self.stats.seconds[self.key] += time.perf_counter() - self.t


def node_metrics(state: State, inp: Inputs, params: Params):
    """Metrics of section 5.1 on the remaining volumes of a node. The overlap
    alignment is searched over all 24 rotations at the root; below it over
    the rotations snapped from the principal axes plus the parent's, unless
    params.realign is False (then the root's alignment is kept)."""
    R = (state.remain(0), state.remain(1))
    A = tuple(accessibility(r, params.access_alpha, params.access_j) for r in R)
    if state.align is None or params.realign:
        extra = [state.align.rot] if state.align is not None else None
        T, _ = best_overlap(R[0], R[1], all_rotations=state.align is None, radius=params.overlap_radius,
                            extra=extra)
        state.align = T
    T = state.align
    O = compatibility(R[0], R[1], T)
    C = tuple(compactness(R[k], inp.occ[k], inp.diag[k]) for k in (0, 1))
    return R, A, O, C, T


def blocked_directions(lab: np.ndarray, n: int) -> np.ndarray:
    """(n+1, 6) bool: piece j is blocked along d by any material (pieces,
    remaining volume) in the label grid (deleted/empty are not material)."""
    solid = lab >= 0
    out = np.zeros((n + 1, 6), bool)
    for d in range(6):
        nb = shift(solid, d, fill=False)
        ids = lab[(lab > 0) & nb]
        out[np.unique(ids), d] = True
    return out


def validate(state: State, build: Build, inp: Inputs, params: Params) -> tuple[bool, str]:
    """Validity of a candidate P_i (section 5.4), in both models."""
    M = inp.M
    i = state.n + 1
    size = build.size
    if size < params.size_min * M:
        return False, "too small"
    if size > params.size_max * M:
        return False, "too large"
    if deleted_notice(build, inp.notice) >= params.valid_notice * M * ramp(state, inp, params):
        return False, "deleted noticeability"
    left = inp.m - i
    for k in (0, 1):
        if not is_connected(build.p[k]):
            return False, "piece not connected"
        rest = int(build.r[k].sum())
        if rest < left * params.size_min * M:
            return False, "remaining volume too small"
        if params.rest_bound and rest > left * params.size_max * M:
            return False, "remaining volume too large"
        if not is_connected(build.r[k]):
            return False, "remaining volume disconnected"
        # piece leaves along d_i without touching R_i
        lab = np.where(build.r[k], 2, 0) + np.where(build.p[k], 1, 0)
        if not removable(lab, 1, build.dirs[k], [1, 2]):
            return False, "piece blocked along its direction"
        # the blocking of earlier pieces survives this step's deletions
        if state.n and build.deleted[k].any():
            before = blocked_directions(state.lab[k], state.n)
            after_lab = state.lab[k].copy()
            after_lab[build.deleted[k]] = DELETED
            after = blocked_directions(after_lab, state.n)
            if (before[1:] & ~after[1:]).any():
                return False, "blocking voxels deleted"
        if params.exact_gi:
            from .stabilize import assembly_labels
            g, ii, r = assembly_labels(state, build, k)
            G = blocking_graphs(g, r)
            if not gi_fast(G, range(1, r + 1)):
                return False, "intermediate assembly not generalized interlocking"
    return True, ""


def apply_build(state: State, build: Build, partners=(0, 0)) -> tuple[State, PieceRecord]:
    i = state.n + 1
    child = state.copy()
    for k in (0, 1):
        child.lab[k][build.p[k]] = i
        child.lab[k][build.deleted[k]] = DELETED
    rec = PieceRecord(i, build.T, build.dirs, partners)
    child.pieces.append(rec)
    return child, rec


def rank(child: State, build: Build, inp: Inputs, O: tuple, params: Params, align=None) -> float:
    """F = w1 F1 + w2 F2 - w3 F3 (eq. 6). With params.rank_exact the
    compatibility in F3 is recomputed on R_i under the node's alignment, so a
    piece that takes voxels whose counterparts stay behind (orphaning them)
    ranks lower; otherwise the node's O restricted to R_i is used."""
    F1 = deleted_notice(build, inp.notice)
    R = (child.remain(0), child.remain(1))
    F2 = abs(int(R[0].sum()) - int(R[1].sum()))
    if params.rank_exact and align is not None and R[0].any() and R[1].any():
        O = compatibility(R[0], R[1], align)
    F3 = 0.0
    for k in (0, 1):
        if R[k].any():
            A = accessibility(R[k], params.access_alpha, params.access_j)
            F3 += float((A * O[k])[R[k]].sum() / R[k].sum())
    F = params.w1 * F1 + params.w2 * F2 - params.w3 * F3
    if params.room_weight > 0 and inp.m - child.n >= 2:
        # our extension: prefer pieces that leave room for further pieces in
        # both remaining volumes (coseeding.room_share)
        F -= params.room_weight * room_share(R, inp.notice, min_piece(inp, params), params.region_per_rotation)
    return F


def min_piece(inp: Inputs, params: Params) -> int:
    """The smallest valid piece, in voxels: ceil(0.6 M) (section 5.4)."""
    return int(np.ceil(params.size_min * inp.M))


def ramp(state: State, inp: Inputs, params: Params) -> float:
    """Factor on the deletion budgets (0.05 M) for the piece about to be made:
    1 for the paper; with notice_ramp r it grows linearly to 1 + r for the
    last pieces, whose remaining volumes leave least choice (post-processing
    then adds back what it can)."""
    return 1.0 + params.notice_ramp * state.n / max(1, inp.m - 1)


def expand_target(state: State, inp: Inputs, params: Params) -> float:
    """Co-expansion stops at about expand_fraction x M (section 5.2). With
    params.balance the M used is the remaining volume over the pieces still
    to make, so that pieces that came out small (our co-cleaning and
    co-blocking add less than the paper's) are made up by the next ones and
    the last piece is not left too large."""
    if not params.balance:
        return params.expand_fraction * inp.M
    left = inp.m - state.n
    Mi = 0.5 * (state.remain(0).sum() + state.remain(1).sum()) / left
    return float(np.clip(params.balance_fraction * Mi, params.size_min * inp.M, params.size_max * inp.M))


def expand(state: State, inp: Inputs, params: Params, rng: np.random.Generator, stats: Stats,
           deadline: float) -> list[Child]:
    """Candidates for the next piece, valid ones ranked by F (at most K)."""
    stats.nodes += 1
    with _Timer(stats, "metrics"):
        R, A, O, C, _ = node_metrics(state, inp, params)
        ao = (A[0] * O[0], A[1] * O[1])
        S = tuple(seed_suitability(R[k], O[k], A[k], params.gamma_a) for k in (0, 1))
        size = max(4, int(round(inp.M)))
    with _Timer(stats, "coseeding"):
        K = params.seed_pairs
        tables = column_tables(R, inp.notice) if params.transform_rule == "free" else None
        if params.skin_seeds > 0:
            c0, c1, pairs = _skin_pairs(R, S, C, O, params, size, K * (1 + params.extra_batches))
        else:
            c0 = candidates(R[0], S[0], C[0], params.seed_candidates, size)
            c1 = candidates(R[1], S[1], C[1], params.seed_candidates, size)
            pairs = rank_pairs(c0, c1, K * (1 + params.extra_batches), params.pairs_per_seed)
    stats.depth_nodes[state.n] += 1
    out: list[Child] = []
    seen = set()
    cap = int(np.ceil(params.room_fraction * params.size_min * inp.M))

    def attempt(seeds) -> int:
        """Try each seed as a candidate piece; the valid ones join `out`."""
        valid = 0
        for seed in seeds:
            if time.monotonic() > deadline:
                raise TimeLimit(None)
            child = _candidate(state, inp, params, rng, stats, R, ao, O, seed, seen)
            if child is not None:
                out.append(child)
                valid += 1
        return valid

    if params.orphan_transforms > 0 and state.align is not None:
        # our extension: pieces that carry voxels without a counterpart in one
        # shape onto voxels without one in the other, found by correlating the
        # two orphan sets over all rigid axis transforms
        with _Timer(stats, "orphans"):
            from .alignments import orphan_sets
            X = orphan_sets(R, state.align)
            tabs = tables if tables is not None else column_tables(R, inp.notice)
            found = orphan_transforms(X[0], X[1], params.orphan_transforms, cap)
        for rank, (T, cnt) in enumerate(found):
            with _Timer(stats, "orphans"):
                seeds = orphan_seeds(R, X, S[0], T, cnt, -1 - rank, tabs, cap)
            attempt(seeds)
    region_done = params.region_seeds <= 0

    def region() -> None:
        """Our extension: seeds inside the largest common regions of the two
        remaining volumes over all alignments (coseeding.region_seeds), when
        the paired seeds gave too few valid pieces."""
        nonlocal region_done
        region_done = True
        if len(out) >= params.min_children:
            return
        with _Timer(stats, "coseeding"):
            # room for a whole piece, since co-expansion stays inside the region
            room = min_piece(inp, params)
            Ts = candidate_transforms(R[0], R[1], room, params.region_per_rotation, 24 * params.region_per_rotation)
            tabs = tables if tables is not None else column_tables(R, inp.notice)
            rs = region_seeds(R, tabs, S[0], room, params.region_seeds, Ts)
        stats.region_candidates += len(rs)
        stats.region_valid += attempt(rs)

    memo: dict = {}
    for batch in range(1 + params.extra_batches):
        # batch 0 is the paper's K seed pairs; further batches (our extension,
        # only while too few candidates are valid) take the next-ranked pairs,
        # and once those run out, the best pairs again with fresh random draws
        if not pairs:
            break
        lo = (batch * K) % len(pairs)
        for rank in range(lo, min(lo + K, len(pairs))):
            score, i, j = pairs[rank]
            with _Timer(stats, "coseeding"):
                # rule "free" is deterministic: a pair drawn again in a later
                # batch (fresh co-expansion draws) reuses its seeds
                seeds = memo.get(rank) if params.transform_rule == "free" else None
                if seeds is None:
                    seeds = pair_seeds(c0[i], c1[j], score, rank, rng, params.transform_rule, R, tables,
                                       O if params.free_compat else None, cap)
                    memo[rank] = seeds
            attempt(seeds)
        if not region_done and batch + 1 >= params.region_batch >= 1:
            region()
        if len(out) >= params.min_children:
            break
        if params.dead_batches > 0 and not out and batch + 1 >= params.dead_batches:
            break
    if not region_done:
        region()
    out.sort(key=lambda c: c.F)
    stats.depth_valid[state.n] += min(len(out), params.children)
    return out[: params.children]


def _skin_pairs(R, S, C, O, params: Params, size: int, n: int):
    """Seed candidates and pairs with the non-overlap skins first (our
    extension): a fraction params.skin_seeds of the L candidates of each model
    are the best S(v) among voxels outside the overlap (O < 1/2); pairs of two
    such candidates come first (by eq. 4), then the paper's pairs among all
    candidates. A piece seeded there carries voxels without a counterpart in
    one shape onto voxels without one in the other, while the deletion
    budgets of the early pieces are unspent."""
    L = params.seed_candidates
    ns = max(1, int(round(params.skin_seeds * L)))
    cs, ca = [], []
    for k in (0, 1):
        skin = S[k] * (O[k] < 0.5)
        a = candidates(R[k], skin, C[k], ns, size)
        b = candidates(R[k], S[k], C[k], L, size)
        have = {tuple(c.voxel) for c in a}
        cs.append(len(a))
        ca.append(a + [c for c in b if tuple(c.voxel) not in have][: max(0, L - len(a))])
    first = rank_pairs(ca[0][:cs[0]], ca[1][:cs[1]], n, params.pairs_per_seed)
    rest = rank_pairs(ca[0], ca[1], n, params.pairs_per_seed)
    got = {(i, j) for _, i, j in first}
    pairs = first + [p for p in rest if (p[1], p[2]) not in got]
    return ca[0], ca[1], pairs[:n]


def _candidate(state, inp, params, rng, stats, R, ao, O, seed, seen) -> Child | None:
    """Dissect (co-expand, co-clean), stabilize and validate one candidate."""
    stats.candidates += 1
    with _Timer(stats, "coexpanding"):
        build = Build.start(R, seed.T, seed.dirs, seed.voxels[0])
        coexpand(build, ao, inp.notice, expand_target(state, inp, params), params.omega, rng,
                 params.clean_notice * inp.M * ramp(state, inp, params), params.compact, params.guard_fragments, O,
                 params.mismatch, seed.region)
    if build.size < params.size_min * inp.M * params.early_abort:
        # our extension: a piece that stalled far below the minimum size is
        # dropped before the (costlier) cleaning and stabilization
        stats.rejected["co-expanding: stalled"] += 1
        return None
    with _Timer(stats, "cocleaning"):
        ok, why = coclean(build, inp.notice, params.size_max * inp.M,
                          params.clean_notice * inp.M * ramp(state, inp, params))
    if not ok:
        stats.rejected["co-cleaning: " + why] += 1
        return None
    key = (build.p[0].tobytes(), build.T.key())
    if key in seen:
        stats.rejected["duplicate"] += 1
        return None
    seen.add(key)
    with _Timer(stats, "stabilize"):
        build, res = stabilize(state, build, ao, inp.notice, params, rng)
    stats.coblocking_structures += res.structures
    if not res.ok:
        stats.rejected["stabilize: " + res.reason] += 1
        return None
    with _Timer(stats, "validate"):
        ok, why = validate(state, build, inp, params)
    if not ok:
        stats.rejected["validity: " + why] += 1
        return None
    stats.accepted += 1
    partners = (res.options[0].partner, res.options[1].partner)
    child, rec = apply_build(state, build, partners)
    return Child(rank(child, build, inp, O, params, state.align), child, rec)


def _trim(q: np.ndarray, keep_first: np.ndarray, removable: np.ndarray, target: int) -> np.ndarray:
    """Remove voxels of `removable` from the connected set q (deepest, i.e.
    farthest from `keep_first`, first) while q stays face-connected, until
    |q| <= target. Used to cut the last piece down to size by deleting
    unnoticeable (internal) voxels only."""
    from scipy import ndimage
    q = q.copy()
    depth = ndimage.distance_transform_edt(~keep_first) if keep_first.any() else np.zeros(q.shape)
    order = np.argwhere(q & removable)
    order = order[np.argsort(-depth[tuple(order.T)], kind="stable")]
    for v in order:
        if q.sum() <= target:
            break
        q[tuple(v)] = False
        if not is_connected(q):
            q[tuple(v)] = True
    return q


def last_piece(state: State, inp: Inputs, params: Params, stats: Stats) -> State | None:
    """R_n from the corresponding voxels of R_n^1 and R_n^2 (section 5.4):
    the largest overlap of the two remaining volumes (the best few
    alignments are tried), everything else deleted. When the overlap is
    larger than 1.4 M, unnoticeable voxels away from the other pieces are
    deleted until it fits (our extension; the paper deletes interior voxels
    freely elsewhere, but has no rule for an oversized last piece)."""
    from .metrics import overlap_candidates
    from dissect.core.grid import FACE6
    from scipy import ndimage
    stats.final_attempts += 1
    R = (state.remain(0), state.remain(1))
    i = state.n + 1
    M = inp.M
    why = "size"
    for T, _ in overlap_candidates(R[0], R[1], params.last_alignments, params.overlap_radius + 1):
        V0 = np.argwhere(R[0])
        corr = gather(R[1], T.fwd(V0), False)
        q = np.zeros(R[0].shape, bool)
        q[tuple(V0[corr].T)] = True
        lab, n = ndimage.label(q, FACE6)
        if n > 1:
            sizes = np.bincount(lab.ravel())
            sizes[0] = 0
            q = lab == int(np.argmax(sizes))
        if params.trim_last and q.sum() > params.size_max * M:
            pts = np.argwhere(q)
            quiet = np.zeros(q.shape, bool)
            n1 = gather(inp.notice[1], T.fwd(pts), 1.0)
            quiet[tuple(pts[(inp.notice[0][tuple(pts.T)] == 0) & (n1 == 0)].T)] = True
            touching = ndimage.binary_dilation(state.lab[0] > 0, FACE6)
            q = _trim(q, touching & q, quiet & ~touching, int(params.size_max * M))
        size = int(q.sum())
        if size < params.size_min * M or size > params.size_max * M:
            why = "size"
            continue
        p1 = np.zeros(R[1].shape, bool)
        p1[tuple(T.fwd(np.argwhere(q)).T)] = True
        build = Build(T, (0, 0), [np.zeros_like(R[0]), np.zeros_like(R[1])], [q, p1],
                      [R[0] & ~q, R[1] & ~p1])
        if deleted_notice(build, inp.notice) >= params.last_notice * M:
            why = "deleted noticeability"
            continue
        if not is_connected(p1):
            why = "not connected"
            continue
        child = state.copy()
        ok = True
        for k in (0, 1):
            before = blocked_directions(state.lab[k], i)
            child.lab[k][build.p[k]] = i
            child.lab[k][build.deleted[k]] = DELETED
            after = blocked_directions(child.lab[k], i)
            if (before[1:i] & ~after[1:i]).any():
                why, ok = "blocking voxels deleted", False
                break
            g = np.where(child.lab[k] > 0, child.lab[k], 0)
            if not gi_fast(blocking_graphs(g, i), range(1, i + 1)):
                why, ok = "not generalized interlocking", False
                break
        if not ok:
            continue
        child.pieces.append(PieceRecord(i, T, (0, 0), (0, 0)))
        return child
    stats.rejected["last piece: " + why] += 1
    return None


def _overlap_part(A0: np.ndarray, A1: np.ndarray, T: Transform) -> np.ndarray:
    """Largest face-connected component of A0 & T^-1(A1), in model-0 coordinates."""
    from scipy import ndimage
    from dissect.core.grid import FACE6
    V = np.argwhere(A0)
    q = np.zeros(A0.shape, bool)
    if len(V):
        q[tuple(V[gather(A1, T.fwd(V), False)].T)] = True
    lab, n = ndimage.label(q, FACE6)
    if n > 1:
        sizes = np.bincount(lab.ravel())
        sizes[0] = 0
        q = lab == int(np.argmax(sizes))
    return q


def endgame(state: State, inp: Inputs, params: Params, stats: Stats) -> State | None:
    """The last two pieces at once (our extension): with two pieces left, the
    last piece R_n is taken as the overlap of the remaining volumes under one
    of their best alignments, and P_n as the overlap of what is left of both
    under one of *its* best alignments; P_n must leave along a direction in
    both models, everything else is deleted (unnoticeable voxels only, within
    the alpha budget), and both forms must be generalized interlocking."""
    from .metrics import overlap_candidates
    stats.endgame_attempts += 1
    R = (state.remain(0), state.remain(1))
    M = inp.M
    lo, hi = params.size_min * M, params.size_max * M
    i, j = state.n + 1, state.n + 2
    for T_last, _ in overlap_candidates(R[0], R[1], params.last_alignments, params.overlap_radius + 1):
        q0 = _overlap_part(R[0], R[1], T_last)
        if not (lo <= q0.sum() <= hi + M):
            continue
        q1 = np.zeros(R[1].shape, bool)
        q1[tuple(T_last.fwd(np.argwhere(q0)).T)] = True
        A = (R[0] & ~q0, R[1] & ~q1)
        if not A[0].any() or not A[1].any():
            continue
        for T_n, _ in overlap_candidates(A[0], A[1], params.last_alignments, params.overlap_radius + 1):
            p0 = _overlap_part(A[0], A[1], T_n)
            if not (lo <= p0.sum() <= hi):
                continue
            p1 = np.zeros(R[1].shape, bool)
            p1[tuple(T_n.fwd(np.argwhere(p0)).T)] = True
            if not is_connected(p1):
                continue
            # R_n keeps only what fits the size bound; trim unnoticeable voxels
            qq0 = q0
            if q0.sum() > hi:
                pts = np.argwhere(q0)
                quiet = np.zeros(q0.shape, bool)
                quiet[tuple(pts[(inp.notice[0][tuple(pts.T)] == 0) &
                                (gather(inp.notice[1], T_last.fwd(pts), 1.0) == 0)].T)] = True
                from scipy import ndimage
                from dissect.core.grid import FACE6
                near = ndimage.binary_dilation((state.lab[0] > 0) | p0, FACE6)
                qq0 = _trim(q0, near & q0, quiet & ~near, int(hi))
                if qq0.sum() > hi:
                    continue
            qq1 = np.zeros(R[1].shape, bool)
            qq1[tuple(T_last.fwd(np.argwhere(qq0)).T)] = True
            dele = (R[0] & ~qq0 & ~p0, R[1] & ~qq1 & ~p1)
            spent = float(inp.notice[0][dele[0]].sum() + inp.notice[1][dele[1]].sum())
            if spent >= params.valid_notice * M + params.last_notice * M:
                continue
            for d0 in range(6):
                d1 = T_n.dir_fwd(d0)
                if any(ahead(qq, d)[pp].any() for qq, pp, d in ((qq0, p0, d0), (qq1, p1, d1))):
                    continue
                child = state.copy()
                ok = True
                for k, pp, qq, dl in ((0, p0, qq0, dele[0]), (1, p1, qq1, dele[1])):
                    before = blocked_directions(state.lab[k], j)
                    child.lab[k][pp] = i
                    child.lab[k][qq] = j
                    child.lab[k][dl] = DELETED
                    after = blocked_directions(child.lab[k], j)
                    g = np.where(child.lab[k] > 0, child.lab[k], 0)
                    if (before[1:i] & ~after[1:i]).any() or not gi_fast(blocking_graphs(g, j), range(1, j + 1)):
                        ok = False
                        break
                if ok:
                    child.pieces.append(PieceRecord(i, T_n, (d0, d1), (0, 0)))
                    child.pieces.append(PieceRecord(j, T_last, (0, 0), (0, 0)))
                    return child
    stats.rejected["end game: no two-piece split"] += 1
    return None


def mismatch_count(state: State, params: Params) -> int:
    """Voxels of both remaining volumes outside their best overlap (searched
    around the state's alignment): what the remaining pieces must still
    carry from one shape to the other."""
    R = (state.remain(0), state.remain(1))
    extra = [state.align.rot] if state.align is not None else None
    _, ov = best_overlap(R[0], R[1], all_rotations=False, radius=params.overlap_radius, extra=extra)
    return int(R[0].sum() + R[1].sum() - 2 * ov)


def _rng_for(params: Params, path) -> np.random.Generator:
    """The generator of the tree node at `path` (child indices from the root):
    a node's draws do not depend on the order nodes are visited in."""
    return np.random.default_rng(np.random.SeedSequence(params.seed, spawn_key=tuple(path)))


def exact_end(child: State, inp: Inputs, params: Params, stats: Stats, deadline: float,
              best: State | None = None) -> State | None:
    """The last m - n pieces by the exact search of solver.endgame_exact.
    Raises TimeLimit(best) when the deadline passes."""
    from .endgame import EndTimeLimit, finish
    k = inp.m - child.n
    if max(int(child.remain(0).sum()), int(child.remain(1).sum())) > params.exact_end_voxels:
        # the formula grows with voxels x piece size; beyond this, one solver
        # chunk takes seconds and no first puzzle was found within budget
        stats.rejected["exact end game: remaining volume too large"] += 1
        return None
    if params.exact_end_total and stats.exact_end_conflicts >= params.exact_end_total:
        # the run's budget for exact end games is spent (counted in
        # conflicts, so the cut-off is the same on any machine)
        stats.rejected["exact end game: run budget spent"] += 1
        return None
    stats.exact_end_attempts += 1
    t = time.perf_counter()
    try:
        r = finish(child, k, min_piece(inp, params), int(params.size_max * inp.M), inp.notice,
                   int(params.exact_end_notice * inp.M * 4), params.exact_end_conflicts,
                   params.exact_end_improve, deadline, params.exact_end_transforms, params.exact_hold)
    except EndTimeLimit:
        raise TimeLimit(best)
    finally:
        stats.seconds["exact end game"] += time.perf_counter() - t
    stats.exact_end_conflicts += r.conflicts
    if r.state is None:
        stats.rejected[f"exact end game ({k} pieces): {r.why}"] += 1
    return r.state


def _exact_applies(state: State, inp: Inputs, params: Params) -> bool:
    return params.exact_end >= 2 and 2 <= inp.m - state.n <= params.exact_end


def _complete(child: State, inp: Inputs, params: Params, stats: Stats,
              deadline: float = float("inf"), best: State | None = None) -> State | None:
    """The whole puzzle from a state one piece short (the last piece, 5.4) or,
    with params.endgame, two pieces short, or with params.exact_end up to
    that many pieces short (solver.endgame_exact, tried first); None when that
    fails or the state is not that deep. Raises TimeLimit(best) when the
    deadline passes."""
    if params.exact_first and _exact_applies(child, inp, params):
        done = exact_end(child, inp, params, stats, deadline, best)
        if done is not None:
            return done
    if child.n == inp.m - 1:
        return last_piece(child, inp, params, stats)
    if params.endgame and child.n == inp.m - 2:
        return endgame(child, inp, params, stats)
    return None


def beam_search(inp: Inputs, state: State, params: Params, stats: Stats, progress=None) -> State:
    """Beam search of the construction tree (our extension): each level keeps
    the `beam` best children of all states of the level above, ranked by the
    voxels still to carry between the shapes (mismatch_count), then by F.
    Depth-first search compares only siblings; this compares whole partial
    designs, so branches whose remaining volumes drift apart are dropped."""
    deadline = time.monotonic() + params.time_limit
    best = state
    level = [(state, (0,))]
    while level:
        kids = []
        for node, path in level:
            try:
                children = expand(node, inp, params, _rng_for(params, path), stats, deadline)
            except TimeLimit:
                raise TimeLimit(best)
            for idx, c in enumerate(children):
                kids.append((c, path + (idx,)))
        if not kids:
            break
        scored = []
        for c, path in kids:
            child = c.state
            final = _complete(child, inp, params, stats, deadline, best)
            if final is not None:
                return final
            if child.n == inp.m - 1:
                continue
            scored.append((mismatch_count(child, params), c.F, path, child))
        scored.sort(key=lambda s: (s[0], s[1], s[2]))
        level = [(st, path) for _, _, path, st in scored[: params.beam]]
        stats.backtracks += max(0, len(scored) - params.beam)
        if level and level[0][0].n > best.n:
            best = level[0][0]
            if progress:
                progress(best.n, stats)
        if time.monotonic() > deadline:
            raise TimeLimit(best)
    raise NoSolution(best)


def search(inp: Inputs, state: State, params: Params, stats: Stats, progress=None) -> State:
    """Depth-first search of the construction tree; returns a complete state
    (m pieces). Raises TimeLimit with the deepest partial state."""
    if params.beam > 0:
        return beam_search(inp, state, params, stats, progress)
    deadline = time.monotonic() + params.time_limit
    best = state
    # Each frame: (state, children list, next child index, path)
    try:
        root_children = expand(state, inp, params, _rng_for(params, [0]), stats, deadline)
    except TimeLimit:
        raise TimeLimit(best)
    stack = [(state, root_children, 0, [0])]
    since = 0
    while stack:
        if params.restart_nodes > 0 and since >= params.restart_nodes and len(stack) > 1:
            # our extension: a subtree that has not produced a deeper state in
            # restart_nodes expansions is abandoned up to half its depth
            del stack[max(1, len(stack) // 2):]
            stats.backtracks += 1
            since = 0
        node, kids, idx, path = stack.pop()
        if idx >= len(kids):
            if not params.exact_first and _exact_applies(node, inp, params):
                # the subtree below this node failed: finish it exactly
                # instead (the tree's own puzzles, found first, delete less)
                final = exact_end(node, inp, params, stats, deadline, best)
                if final is not None:
                    return final
            stats.backtracks += 1
            continue
        stack.append((node, kids, idx + 1, path))
        child = kids[idx].state
        cpath = path + [idx]
        if child.n > best.n:
            best = child
            since = 0
        if progress:
            progress(child.n, stats)
        final = _complete(child, inp, params, stats, deadline, best)
        if final is not None:
            return final
        if child.n == inp.m - 1:
            continue
        if time.monotonic() > deadline:
            raise TimeLimit(best)
        try:
            grandkids = expand(child, inp, params, _rng_for(params, cpath), stats, deadline)
        except TimeLimit:
            raise TimeLimit(best)
        since += 1
        if not grandkids and params.backjump > 0:
            # our extension: a dead end abandons the remaining siblings on
            # `backjump` levels above it (they differ from it by a piece or
            # two and mostly fail alike); the root frame is kept
            for _ in range(params.backjump):
                if len(stack) > 1:
                    stack.pop()
                    stats.backtracks += 1
            continue
        stack.append((child, grandkids, 0, cpath))
    raise NoSolution(best)


class NoSolution(Exception):
    def __init__(self, best: State | None):
        super().__init__("search exhausted")
        self.best = best


def make_inputs(occ0, occ1, notice0, notice1, m: int) -> Inputs:
    from dissect.core.grid import boundary
    occ = (occ0.astype(bool), occ1.astype(bool))
    M = float(occ[0].sum()) / m
    diag = tuple(float(np.linalg.norm(o.shape)) for o in occ)
    return Inputs(occ, (notice0.astype(float), notice1.astype(float)), m, M, diag,
                  (boundary(occ[0]), boundary(occ[1])))

