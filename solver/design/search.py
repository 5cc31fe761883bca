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
from dataclasses import dataclass

import numpy as np

from dissect.core.blocking import blocking_graphs, gi_fast, removable
from dissect.core.grid import ahead, is_connected, shift
from dissect.core.progress import SearchProgress

from .alignments import candidate_transforms
from .cocleaning import coclean, deleted_notice
from .coexpanding import Build, coexpand
from .coseeding import candidates, column_tables, pair_seeds, rank_pairs, region_seeds
from .metrics import accessibility, best_overlap, compactness, compatibility, seed_suitability
from .params import Params
from .stabilize import stabilize
from .state import (
    DELETED,
    Inputs,
    NoSolution,
    PieceRecord,
    State,
    Stats,
    TimeLimit,
    Transform,
    gather,
)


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
    params.metrics.realign is False (then the root's alignment is kept)."""
    mp = params.metrics
    R = (state.remain(0), state.remain(1))
    A = tuple(accessibility(r, mp.access_alpha, mp.access_j) for r in R)
    if state.align is None or mp.realign:
        extra = [state.align.rot] if state.align is not None else None
        T, _ = best_overlap(
            R[0],
            R[1],
            all_rotations=state.align is None,
            radius=mp.overlap_radius_voxels,
            extra=extra,
        )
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
    tp = params.tree
    M = inp.M
    i = state.n + 1
    size = build.size
    if size < tp.size_min_m * M:
        return False, "too small"
    if size > tp.size_max_m * M:
        return False, "too large"
    if deleted_notice(build, inp.notice) >= tp.valid_notice_m * M * ramp(state, inp, params):
        return False, "deleted noticeability"
    left = inp.m - i
    for k in (0, 1):
        if not is_connected(build.p[k]):
            return False, "piece not connected"
        rest = int(build.r[k].sum())
        if rest < left * tp.size_min_m * M:
            return False, "remaining volume too small"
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
        if tp.exact_gi:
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
    """F = w1 F1 + w2 F2 - w3 F3 (eq. 6). With params.tree.rank_exact the
    compatibility in F3 is recomputed on R_i under the node's alignment, so a
    piece that takes voxels whose counterparts stay behind (orphaning them)
    ranks lower; otherwise the node's O restricted to R_i is used."""
    tp, mp = params.tree, params.metrics
    F1 = deleted_notice(build, inp.notice)
    R = (child.remain(0), child.remain(1))
    F2 = abs(int(R[0].sum()) - int(R[1].sum()))
    if tp.rank_exact and align is not None and R[0].any() and R[1].any():
        O = compatibility(R[0], R[1], align)
    F3 = 0.0
    for k in (0, 1):
        if R[k].any():
            A = accessibility(R[k], mp.access_alpha, mp.access_j)
            F3 += float((A * O[k])[R[k]].sum() / R[k].sum())
    return tp.w1 * F1 + tp.w2 * F2 - tp.w3 * F3


def min_piece(inp: Inputs, params: Params) -> int:
    """The smallest valid piece, in voxels: ceil(0.6 M) (section 5.4)."""
    return int(np.ceil(params.tree.size_min_m * inp.M))


def ramp(state: State, inp: Inputs, params: Params) -> float:
    """Factor on the deletion budgets (0.05 M) for the piece about to be made:
    1 for the paper; with notice_ramp r it grows linearly to 1 + r for the
    last pieces, whose remaining volumes leave least choice (post-processing
    then adds back what it can)."""
    return 1.0 + params.cleaning.notice_ramp * state.n / max(1, inp.m - 1)


def expand_target(state: State, inp: Inputs, params: Params) -> float:
    """Co-expansion stops at about expand_fraction x M (section 5.2). With
    params.expanding.balance the M used is the remaining volume over the pieces still
    to make, so that pieces that came out small (our co-cleaning and
    co-blocking add less than the paper's) are made up by the next ones and
    the last piece is not left too large."""
    ep, tp = params.expanding, params.tree
    if not ep.balance:
        return ep.expand_fraction * inp.M
    left = inp.m - state.n
    Mi = 0.5 * (state.remain(0).sum() + state.remain(1).sum()) / left
    return float(np.clip(ep.balance_fraction * Mi, tp.size_min_m * inp.M, tp.size_max_m * inp.M))


def expand(
    state: State,
    inp: Inputs,
    params: Params,
    rng: np.random.Generator,
    stats: Stats,
    deadline: float,
) -> list[Child]:
    """Candidates for the next piece, valid ones ranked by F (at most K)."""
    sp, tp = params.seeding, params.tree
    stats.nodes += 1
    with _Timer(stats, "metrics"):
        R, A, O, C, _ = node_metrics(state, inp, params)
        ao = (A[0] * O[0], A[1] * O[1])
        S = tuple(seed_suitability(R[k], O[k], A[k], sp.gamma_a) for k in (0, 1))
        size = max(4, int(round(inp.M)))
    with _Timer(stats, "coseeding"):
        K = sp.seed_pairs
        tables = column_tables(R, inp.notice) if sp.transform_rule == "free" else None
        c0 = candidates(R[0], S[0], C[0], sp.seed_candidates, size)
        c1 = candidates(R[1], S[1], C[1], sp.seed_candidates, size)
        pairs = rank_pairs(c0, c1, K * (1 + tp.extra_batches), sp.pairs_per_seed)
    stats.depth_nodes[state.n] += 1
    out: list[Child] = []
    seen = set()
    cap = int(np.ceil(sp.room_fraction * tp.size_min_m * inp.M))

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

    def region() -> None:
        """Our extension: seeds inside the largest common regions of the two
        remaining volumes over all alignments (coseeding.region_seeds), when
        the paired seeds gave too few valid pieces."""
        if len(out) >= tp.min_children:
            return
        with _Timer(stats, "coseeding"):
            # room for a whole piece, since co-expansion stays inside the region
            room = min_piece(inp, params)
            Ts = candidate_transforms(
                R[0], R[1], room, sp.region_per_rotation, 24 * sp.region_per_rotation
            )
            tabs = tables if tables is not None else column_tables(R, inp.notice)
            rs = region_seeds(R, tabs, S[0], room, sp.region_seeds, Ts)
        stats.region_candidates += len(rs)
        stats.region_valid += attempt(rs)

    memo: dict = {}
    for batch in range(1 + tp.extra_batches):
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
                seeds = memo.get(rank) if sp.transform_rule == "free" else None
                if seeds is None:
                    seeds = pair_seeds(
                        c0[i], c1[j], score, rank, rng, sp.transform_rule, R, tables, cap=cap
                    )
                    memo[rank] = seeds
            attempt(seeds)
        if len(out) >= tp.min_children:
            break
    if sp.region_seeds > 0:
        region()
    out.sort(key=lambda c: c.F)
    stats.depth_valid[state.n] += min(len(out), tp.children)
    return out[: tp.children]


def _candidate(state, inp, params, rng, stats, R, ao, O, seed, seen) -> Child | None:
    """Dissect (co-expand, co-clean), stabilize and validate one candidate."""
    ep, tp = params.expanding, params.tree
    budget = params.cleaning.clean_notice_m * inp.M * ramp(state, inp, params)
    stats.candidates += 1
    with _Timer(stats, "coexpanding"):
        build = Build.start(R, seed.T, seed.dirs, seed.voxels[0])
        coexpand(
            build,
            ao,
            inp.notice,
            expand_target(state, inp, params),
            ep.omega,
            rng,
            notice_budget=budget,
            guard=ep.guard_fragments,
            allow=seed.region,
        )
    if build.size < tp.size_min_m * inp.M * ep.early_abort:
        # our extension: a piece that stalled far below the minimum size is
        # dropped before the (costlier) cleaning and stabilization
        stats.rejected["co-expanding: stalled"] += 1
        return None
    with _Timer(stats, "cocleaning"):
        ok, why = coclean(build, inp.notice, tp.size_max_m * inp.M, budget)
    if not ok:
        stats.rejected["co-cleaning: " + why] += 1
        return None
    key = (build.p[0].tobytes(), build.T.key())
    if key in seen:
        stats.rejected["duplicate"] += 1
        return None
    seen.add(key)
    with _Timer(stats, "stabilize"):
        build, res = stabilize(state, build, ao, inp.notice, params.stabilize, ep.omega, rng)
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
    from scipy import ndimage

    from dissect.core.grid import FACE6

    from .metrics import overlap_candidates

    lp, tp = params.last, params.tree
    stats.final_attempts += 1
    R = (state.remain(0), state.remain(1))
    i = state.n + 1
    M = inp.M
    why = "size"
    for T, _ in overlap_candidates(
        R[0], R[1], lp.last_alignments, params.metrics.overlap_radius_voxels + 1
    ):
        V0 = np.argwhere(R[0])
        corr = gather(R[1], T.fwd(V0), False)
        q = np.zeros(R[0].shape, bool)
        q[tuple(V0[corr].T)] = True
        lab, n = ndimage.label(q, FACE6)
        if n > 1:
            sizes = np.bincount(lab.ravel())
            sizes[0] = 0
            q = lab == int(np.argmax(sizes))
        if lp.trim_last and q.sum() > tp.size_max_m * M:
            pts = np.argwhere(q)
            quiet = np.zeros(q.shape, bool)
            n1 = gather(inp.notice[1], T.fwd(pts), 1.0)
            quiet[tuple(pts[(inp.notice[0][tuple(pts.T)] == 0) & (n1 == 0)].T)] = True
            touching = ndimage.binary_dilation(state.lab[0] > 0, FACE6)
            q = _trim(q, touching & q, quiet & ~touching, int(tp.size_max_m * M))
        size = int(q.sum())
        if size < tp.size_min_m * M or size > tp.size_max_m * M:
            why = "size"
            continue
        p1 = np.zeros(R[1].shape, bool)
        p1[tuple(T.fwd(np.argwhere(q)).T)] = True
        build = Build(
            T, (0, 0), [np.zeros_like(R[0]), np.zeros_like(R[1])], [q, p1], [R[0] & ~q, R[1] & ~p1]
        )
        if deleted_notice(build, inp.notice) >= lp.last_notice_m * M:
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

    lp, tp = params.last, params.tree
    radius = params.metrics.overlap_radius_voxels + 1
    stats.endgame_attempts += 1
    R = (state.remain(0), state.remain(1))
    M = inp.M
    lo, hi = tp.size_min_m * M, tp.size_max_m * M
    i, j = state.n + 1, state.n + 2
    for T_last, _ in overlap_candidates(R[0], R[1], lp.last_alignments, radius):
        q0 = _overlap_part(R[0], R[1], T_last)
        if not (lo <= q0.sum() <= hi + M):
            continue
        q1 = np.zeros(R[1].shape, bool)
        q1[tuple(T_last.fwd(np.argwhere(q0)).T)] = True
        A = (R[0] & ~q0, R[1] & ~q1)
        if not A[0].any() or not A[1].any():
            continue
        for T_n, _ in overlap_candidates(A[0], A[1], lp.last_alignments, radius):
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
                quiet[
                    tuple(
                        pts[
                            (inp.notice[0][tuple(pts.T)] == 0)
                            & (gather(inp.notice[1], T_last.fwd(pts), 1.0) == 0)
                        ].T
                    )
                ] = True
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
            if spent >= tp.valid_notice_m * M + lp.last_notice_m * M:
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
                    if (before[1:i] & ~after[1:i]).any() or not gi_fast(
                        blocking_graphs(g, j), range(1, j + 1)
                    ):
                        ok = False
                        break
                if ok:
                    child.pieces.append(PieceRecord(i, T_n, (d0, d1), (0, 0)))
                    child.pieces.append(PieceRecord(j, T_last, (0, 0), (0, 0)))
                    return child
    stats.rejected["end game: no two-piece split"] += 1
    return None


def _rng_for(params: Params, path) -> np.random.Generator:
    """The generator of the tree node at `path` (child indices from the root):
    a node's draws do not depend on the order nodes are visited in."""
    return np.random.default_rng(np.random.SeedSequence(params.seed, spawn_key=tuple(path)))


def exact_end(
    child: State,
    inp: Inputs,
    params: Params,
    stats: Stats,
    deadline: float,
    best: State | None = None,
) -> State | None:
    """The last m - n pieces by the exact search of design.endgame.
    Raises TimeLimit(best) when the deadline passes."""
    from .endgame import EndTimeLimit, finish

    lp = params.last
    k = inp.m - child.n
    if max(int(child.remain(0).sum()), int(child.remain(1).sum())) > lp.exact_end_voxels:
        # the formula grows with voxels x piece size; beyond this, one solver
        # chunk takes seconds and no first puzzle was found within budget
        stats.rejected["exact end game: remaining volume too large"] += 1
        return None
    stats.exact_end_attempts += 1
    t = time.perf_counter()
    try:
        r = finish(
            child,
            k,
            lo=min_piece(inp, params),
            hi=int(params.tree.size_max_m * inp.M),
            notice=inp.notice,
            budget=int(lp.exact_end_notice_m * inp.M * 4),
            max_conflicts=lp.exact_end_conflicts,
            improve_conflicts=lp.exact_end_improve,
            deadline=deadline,
            transforms=lp.exact_end_transforms,
            hold=lp.exact_hold,
        )
    except EndTimeLimit:
        raise TimeLimit(best)
    finally:
        stats.seconds["exact end game"] += time.perf_counter() - t
    stats.exact_end_conflicts += r.conflicts
    if r.state is None:
        stats.rejected[f"exact end game ({k} pieces): {r.why}"] += 1
    return r.state


def _exact_applies(state: State, inp: Inputs, params: Params) -> bool:
    return params.last.exact_end >= 2 and 2 <= inp.m - state.n <= params.last.exact_end


def _complete(child: State, inp: Inputs, params: Params, stats: Stats) -> State | None:
    """The whole puzzle from a state one piece short (the last piece, 5.4) or,
    with params.last.endgame, two pieces short; None when that fails or the
    state is not that deep."""
    if child.n == inp.m - 1:
        return last_piece(child, inp, params, stats)
    if params.last.endgame and child.n == inp.m - 2:
        return endgame(child, inp, params, stats)
    return None


def search(
    inp: Inputs, state: State, params: Params, stats: Stats, progress: SearchProgress | None = None
) -> State:
    """Depth-first search of the construction tree; returns a complete state
    (m pieces). Raises TimeLimit with the deepest partial state. `progress(pieces
    placed, stats)` is called at each node visited."""
    deadline = time.monotonic() + params.time_limit_s
    best = state
    # Each frame: (state, children list, next child index, path)
    try:
        root_children = expand(state, inp, params, _rng_for(params, [0]), stats, deadline)
    except TimeLimit:
        raise TimeLimit(best)
    stack = [(state, root_children, 0, [0])]
    while stack:
        node, kids, idx, path = stack.pop()
        if idx >= len(kids):
            if _exact_applies(node, inp, params):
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
        if progress:
            progress(child.n, stats)
        final = _complete(child, inp, params, stats)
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
        stack.append((child, grandkids, 0, cpath))
    raise NoSolution(best)
