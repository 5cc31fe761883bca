"""Solver parameters; the defaults are the paper's (Tang et al. 2019, 5.1-5.5)."""
from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass
class Params:
    pieces: int = 10               # m
    # 5.1 metrics
    access_alpha: float = 0.1      # alpha of A_j(v)
    access_j: int = 3              # j of A_j(v)
    overlap_radius: int = 2        # small axis-aligned translations (voxels)
    realign: bool = True           # re-search the overlap alignment on each R_i
    # 5.2 co-seeding / co-expanding / co-cleaning
    gamma_a: float = 3.0           # gamma_A of S(v)
    seed_candidates: int = 15      # L
    seed_pairs: int = 10           # K
    transform_rule: str = "pca"    # "pca": the paper's snapped principal axes; "overlap": best local joint volume
    room_fraction: float = 1.0     # rule "free": room needed, as a fraction of the minimum piece size
    free_compat: bool = False      # rank room to grow by the incompatibility it consumes
    orphan_transforms: int = 0     # >0: also try pieces under the k best orphan-matching transforms
    skin_seeds: float = 0.0        # >0: this fraction of the L seed candidates come from outside the overlap (O < 1/2), their pairs first
    region_seeds: int = 0          # >0: when too few paired seeds give valid pieces, up to this many seeds in common regions
    region_per_rotation: int = 4   # ... over the best translations per rotation (FFT overlap)
    room_weight: float = 0.0       # >0: F -= this x the share of alignments with room for a piece (coseeding.room_share)
    region_batch: int = 0          # region seeds after this many batches of paired seeds (0: after all of them)
    pairs_per_seed: int = 0        # 0: as the paper (no limit); >0: at most this many pairs per seed voxel
    omega: float = 0.5             # omega of E(u1, u2)
    early_abort: float = 0.0       # drop pieces below early_abort x size_min x M after co-expanding
    guard_fragments: bool = False  # undo co-expansion steps that cut a fragment off R
    mismatch: float = 0.0          # >0: growth into the overlap of either model costs 1 + mismatch times more
    compact: float = 0.0           # >0: favour growth that touches the piece on more faces
    expand_fraction: float = 0.6   # co-expand until about 0.6 M voxels
    balance: bool = False          # grow towards the remaining volume / pieces left instead
    balance_fraction: float = 0.9  # ... times this
    notice_ramp: float = 0.0       # deletion budgets grow to (1 + ramp) x for the last pieces
    clean_notice: float = 0.05     # discard when deleted noticeability > 0.05 M
    # 5.3 stabilize
    model: str = "formal"          # "formal": the paper's model (4.3); "exact": smallest fix found by the exact test
    blockee_pairs: int = 10        # N
    blockee_radius: int = 6        # BFS depth for blockee candidates (voxels)
    stabilize_rounds: int = 4      # re-check after each co-blocking structure
    # 5.4 iterate
    beam: int = 0                  # >0: beam search of this width instead of depth-first backtracking
    children: int = 10             # at most K candidates per level
    extra_batches: int = 0         # further batches of K seed pairs while fewer than min_children are valid
    min_children: int = 3
    dead_batches: int = 0          # >0: stop drawing further batches after this many batches with no valid child
    restart_nodes: int = 0         # >0: after this many node expansions without a deeper state, jump halfway up the tree
    backjump: int = 0              # >0: a dead end (no valid children) abandons the remaining siblings on this many levels above it
    rest_bound: bool = False       # reject pieces that leave more than (pieces left) x 1.4 M voxels
    size_min: float = 0.6          # piece size in [0.6 M, 1.4 M]
    size_max: float = 1.4
    valid_notice: float = 0.05     # alpha: deleted noticeability per piece < 0.05 M
    rank_exact: bool = False       # F3 with the compatibility recomputed on each candidate's R_i
    w1: float = 1.0                # F = w1 F1 + w2 F2 - w3 F3
    w2: float = 0.5
    w3: float = 2.5
    endgame: bool = False          # with two pieces left, find both by alignment (our extension)
    last_notice: float = 0.05      # deleted noticeability allowed for the last piece R_n (x M)
    last_alignments: int = 1       # alignments tried for the last piece
    trim_last: bool = False        # cut an oversized last piece down by deleting internal voxels
    exact_end: int = 0             # >1: with up to this many pieces left, solve the rest exactly (solver.endgame_exact)
    exact_first: bool = False      # ... at the node itself (True) or once the tree below it has failed (False)
    exact_end_notice: float = 1.5  # ... deleting at most this x M of noticeability
    exact_end_conflicts: int = 30000    # ... conflicts to find a first puzzle (deterministic budget)
    exact_end_improve: int = 100000     # ... further conflicts to delete less
    exact_end_transforms: int = 48      # ... candidate alignments per piece
    exact_end_voxels: int = 250    # ... only while each remaining volume has at most this many voxels
    exact_end_total: int = 0       # ... at most this many conflicts over the whole run (0: no limit)
    exact_hold: bool = True        # ... each new piece alone blocked along all six directions
    exact_gi: bool = True          # also check each intermediate assembly exactly
    # 5.5 post-process
    post_tries: int = 10           # tries per deleted voxel
    post_depth: int = 3            # chained add-backs (Fig. 12 c-f)
    allow_added: bool = False      # add a voxel outside the other model's shape
    # run
    seed: int = 0
    time_limit: float = 600.0      # seconds

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def default(cls, **kw) -> "Params":
        """The settings `dissect design` uses: the paper's parameters plus the
        extensions measured to help (docs/solver.md)."""
        base = dict(EXTENSIONS)
        base.update(kw)
        return cls(**base)


# Our extensions over the paper, switched on by `dissect design` (each is
# measured in docs/solver.md; Params() alone is the paper as written).
EXTENSIONS = dict(
    transform_rule="free", room_fraction=0.5,       # co-seeding: transforms with room to grow
    seed_candidates=30, pairs_per_seed=3,           # more, and more varied, seed pairs ...
    extra_batches=20, min_children=3,               # ... drawn only while too few are valid
    early_abort=1.0, guard_fragments=True,          # co-expanding: drop stalled pieces, keep R connected
    balance=True, balance_fraction=0.8,             # piece sizes follow the remaining volume
    rank_exact=True,                                # F3 on each candidate's own R_i
    endgame=True, last_alignments=3, trim_last=True, last_notice=1.5,   # the last pieces
    notice_ramp=4.0,                                # deletion budgets grow to 5x for the last pieces
    exact_end=4,                                    # a failed subtree with <= 4 pieces left is finished exactly
    region_seeds=10,                                # seeds in common regions when paired seeds run dry
)
