"""Parameters of the designer, one small frozen dataclass per step of the paper
(Tang et al. 2019, 5.1-5.5). `Params()` is the paper as written; `Params.default()`
is what `dissect design` runs: the paper plus the extensions measured to help
(docs/solver.md, which also lists the options tried and removed).

Units: lengths in voxels (`_voxels`), times in seconds (`_s`); `_m` marks a
quantity in units of M, the average piece size in voxels (noticeability
budgets, piece sizes). Closed choices are `Literal`s checked at construction;
the run's own parameters and the shape's (`ShapeParams`) declare their
ranges with dissect.core.specs, checked at construction too and read by the
command line and the batch. `Params.to_dict()` is the flat `parameters` object of puzzle.json / report.json
(docs/puzzle-format.md), with the format's key names.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal, get_args

from dissect.core.errors import InputError
from dissect.core.specs import SEED, UP_AXIS, VOXEL_SIZE_MM, check, param

TransformRule = Literal["pca", "free", "identity"]
Method = Literal["plan", "paper"]
DEFAULT_METHOD: Method = "plan"  # what `dissect design` runs (Params.default)


def _check_choice(name: str, value, choices) -> None:
    if value not in get_args(choices):
        raise InputError(f"`{name}` {value!r}: use one of {', '.join(get_args(choices))}")


@dataclass(frozen=True)
class ShapeParams:
    """Section 3, the two (or more) voxel models: how finely the meshes are
    voxelized, which mesh axis points up in each (it becomes +z; "auto": from
    the file's format, else how the shape stands, solver/upaxis.py), and the
    voxel's edge
    written to puzzle.json (fab's and sim's default size)."""

    resolution: int = param(16, lo=4, hi=64, unit="voxels")  # along the larger model's longest side
    up_a: str = param("auto", spec=UP_AXIS)
    up_b: str = param("auto", spec=UP_AXIS)
    voxel_size_mm: float = param(8.0, spec=VOXEL_SIZE_MM)
    # the up axes of a third, fourth ... mesh (three or more forms), one per mesh
    up_more: tuple[str, ...] = ()

    def __post_init__(self):
        check(self)
        check_up_more(self.up_more)


def check_up_more(axes) -> None:
    """InputError unless every axis of `up_more` is an up axis (UP_AXIS)."""
    for ax in axes:
        if not UP_AXIS.accepts(ax):
            raise InputError(f"`up_more` {UP_AXIS.problem(ax)}")


@dataclass(frozen=True)
class MetricsParams:
    """5.1: accessibility A_j(v) and the overlap alignment behind compatibility O."""

    access_alpha: float = 0.1  # alpha of A_j(v)
    access_j: int = 3  # j of A_j(v)
    overlap_radius_voxels: int = (
        2  # small axis-aligned translations tried around the aligned centroids
    )
    realign: bool = True  # re-search the overlap alignment on each R_i


@dataclass(frozen=True)
class SeedingParams:
    """5.2 co-seeding: seed candidates, seed pairs and the piece transform T_i."""

    gamma_a: float = 3.0  # gamma_A of S(v)
    seed_candidates: int = 15  # L
    seed_pairs: int = 10  # K
    transform_rule: TransformRule = (
        "pca"  # "pca": the paper's snapped principal axes; "free": ranked
    )
    # rotations with room to grow; "identity": one shape (interlock)
    room_fraction: float = 1.0  # rule "free": room needed, as a fraction of the minimum piece size
    region_seeds: int = 0  # >0: when too few paired seeds give valid pieces, up to this many
    # seeds in common regions (coseeding.region_seeds)
    region_per_rotation: int = 4  # ... over the best translations per rotation (FFT overlap)
    pairs_per_seed: int = (
        0  # 0: as the paper (no limit); >0: at most this many pairs per seed voxel
    )

    def __post_init__(self):
        _check_choice("transform_rule", self.transform_rule, TransformRule)


@dataclass(frozen=True)
class ExpandingParams:
    """5.2 co-expanding: growing a piece in both models at once."""

    omega: float = 0.5  # omega of E(u1, u2)
    early_abort: float = 0.0  # drop pieces below early_abort x size_min_m x M after co-expanding
    guard_fragments: bool = False  # undo co-expansion steps that cut a fragment off R
    expand_fraction: float = 0.6  # co-expand until about 0.6 M voxels
    balance: bool = False  # grow towards the remaining volume / pieces left instead
    balance_fraction: float = 0.9  # ... times this


@dataclass(frozen=True)
class CleaningParams:
    """5.2 co-cleaning and the deletion budgets of co-expanding and co-cleaning."""

    notice_ramp: float = (
        0.0  # deletion budgets (also the validity one) grow to (1 + ramp) x for the last pieces
    )
    clean_notice_m: float = 0.05  # discard when deleted noticeability > 0.05 M


@dataclass(frozen=True)
class StabilizeParams:
    """5.3 stabilization: co-blocking structures for missing blocking directions."""

    blockee_pairs: int = 10  # N
    blockee_radius_voxels: int = 6  # BFS depth for blockee candidates
    stabilize_rounds: int = 4  # re-check after each co-blocking structure


@dataclass(frozen=True)
class TreeParams:
    """5.4 the construction tree: children per node, validity and ranking of a piece."""

    children: int = 10  # at most K candidates per level
    extra_batches: int = (
        0  # further batches of K seed pairs while fewer than min_children are valid
    )
    min_children: int = 3
    size_min_m: float = 0.6  # piece size in [0.6 M, 1.4 M]
    size_max_m: float = 1.4
    valid_notice_m: float = 0.05  # alpha: deleted noticeability per piece < 0.05 M
    rank_exact: bool = False  # F3 with the compatibility recomputed on each candidate's R_i
    w1: float = 1.0  # F = w1 F1 + w2 F2 - w3 F3
    w2: float = 0.5
    w3: float = 2.5
    exact_gi: bool = True  # also check each intermediate assembly exactly


@dataclass(frozen=True)
class LastParams:
    """5.4 the last pieces: the paper's last piece, and our two-piece and exact end games."""

    endgame: bool = False  # with two pieces left, find both by alignment (our extension)
    last_notice_m: float = 0.05  # deleted noticeability allowed for the last piece R_n
    last_alignments: int = 1  # alignments tried for the last piece
    trim_last: bool = False  # cut an oversized last piece down by deleting internal voxels
    exact_end: int = 0  # >1: once the subtree of a node with up to this many pieces left has
    # failed, solve the rest exactly (design.endgame)
    exact_end_notice_m: float = 1.5  # ... deleting at most this much noticeability
    exact_end_conflicts: int = 30000  # ... conflicts to find a first puzzle (deterministic budget)
    exact_end_improve: int = 100000  # ... further conflicts to delete less
    exact_end_transforms: int = 48  # ... candidate alignments per piece
    exact_end_voxels: int = 250  # ... only while each remaining volume has at most this many voxels
    exact_hold: bool = True  # ... each new piece alone blocked along all six directions


@dataclass(frozen=True)
class PostParams:
    """5.5 post-processing: adding deleted boundary voxels back."""

    post_tries: int = 10  # tries per deleted voxel
    post_depth: int = 3  # chained add-backs (Fig. 12 c-f)
    allow_added: bool = False  # add a voxel outside the other model's shape


@dataclass(frozen=True)
class PlanParams:
    """The planned design (design.plan, design.planned; our method): seed pairs from
    the common chunks, then the whole puzzle as one SAT formula, then improvement."""

    ball_radius_voxels: int = 0  # a piece stays within this BFS distance of its seeds
    # (0: ceil(1.5 M^(1/3)) + 1, at most BALL_RADIUS_MAX; each further plan tried adds one)
    rotations: int = 8  # rotations about its seed pair each piece may take
    plans: int = 3  # plans (new seeds, wider balls) tried before giving up
    first_conflicts: int = 400000  # conflicts for a first puzzle, per plan
    lns_steps: int = 300  # improvement steps: re-solve a few pieces, the rest fixed
    lns_pieces: int = 5  # ... pieces freed per step (one and its neighbours)
    lns_conflicts: int = 3000  # ... conflicts per step
    lns_patience: int = 50  # ... stop after this many steps without a gain
    # the steps climb the static check of both forms first (design.steadiness):
    # a step around a form's weakest group may add this share of the holes
    steady: bool = True
    steady_slack: float = 0.1

    def __post_init__(self):
        for name in ("rotations", "plans", "lns_pieces"):
            if getattr(self, name) < 1:
                raise InputError(f"`{name}` {getattr(self, name)}: must be at least 1")
        if not 0 <= self.steady_slack <= 1:
            raise InputError(f"`steady_slack` {self.steady_slack}: must be between 0 and 1")


GROUPS = (
    "metrics",
    "seeding",
    "expanding",
    "cleaning",
    "stabilize",
    "tree",
    "last",
    "post",
    "plan",
)


@dataclass(frozen=True)
class Params:
    """Every parameter of one design run: the run's own three, then one group per step."""

    pieces: int = param(10, lo=2)  # m
    seed: int = param(0, spec=SEED)
    time_limit_s: float = param(600.0, lo=0, lo_open=True, unit="s")
    # "plan": design.planned; "paper": the construction tree (5.1-5.4)
    method: Method = param("paper", choices=get_args(Method))
    metrics: MetricsParams = field(default_factory=MetricsParams)
    seeding: SeedingParams = field(default_factory=SeedingParams)
    expanding: ExpandingParams = field(default_factory=ExpandingParams)
    cleaning: CleaningParams = field(default_factory=CleaningParams)
    stabilize: StabilizeParams = field(default_factory=StabilizeParams)
    tree: TreeParams = field(default_factory=TreeParams)
    last: LastParams = field(default_factory=LastParams)
    post: PostParams = field(default_factory=PostParams)
    plan: PlanParams = field(default_factory=PlanParams)

    def __post_init__(self):
        check(self)

    @classmethod
    def default(cls, *, method: Method = DEFAULT_METHOD, **run) -> Params:
        """The settings `dissect design` uses: the planned design by default, and
        for `method="paper"` the paper's parameters plus the extensions measured
        to help (docs/solver.md). `run`: pieces, seed, time_limit_s (by default
        the fields' defaults)."""
        return cls(method=method, **run).but(**EXTENSIONS)

    def but(self, **changes) -> Params:
        """A copy with some parameters changed, named flat (`w3=10`,
        `time_limit_s=60`) whatever group they belong to."""
        top, grouped = {}, {}
        for name, value in changes.items():
            group = _GROUP_OF.get(name)
            if group is None:
                raise InputError(f"`{name}`: no such design parameter")
            if group == "":
                top[name] = value
            else:
                grouped.setdefault(group, {})[name] = value
        for group, kw in grouped.items():
            top[group] = dataclasses.replace(getattr(self, group), **kw)
        return dataclasses.replace(self, **top)

    def to_dict(self) -> dict:
        """The flat `parameters` object of puzzle.json and report.json."""
        flat = {
            "pieces": self.pieces,
            "seed": self.seed,
            "time_limit_s": self.time_limit_s,
            "method": self.method,
        }
        for group in GROUPS:
            flat.update(dataclasses.asdict(getattr(self, group)))
        return {FORMAT_KEYS.get(name, name): flat[name] for name in _FORMAT_ORDER}


# field name -> its key in puzzle.json's parameters (the format predates the units in the names)
FORMAT_KEYS = {
    "overlap_radius_voxels": "overlap_radius",
    "blockee_radius_voxels": "blockee_radius",
    "time_limit_s": "time_limit",
    "clean_notice_m": "clean_notice",
    "size_min_m": "size_min",
    "size_max_m": "size_max",
    "valid_notice_m": "valid_notice",
    "last_notice_m": "last_notice",
    "exact_end_notice_m": "exact_end_notice",
}
# the order of the keys in puzzle.json's parameters
_FORMAT_ORDER = (
    "pieces",
    "access_alpha",
    "access_j",
    "overlap_radius_voxels",
    "realign",
    "gamma_a",
    "seed_candidates",
    "seed_pairs",
    "transform_rule",
    "room_fraction",
    "region_seeds",
    "region_per_rotation",
    "pairs_per_seed",
    "omega",
    "early_abort",
    "guard_fragments",
    "expand_fraction",
    "balance",
    "balance_fraction",
    "notice_ramp",
    "clean_notice_m",
    "blockee_pairs",
    "blockee_radius_voxels",
    "stabilize_rounds",
    "children",
    "extra_batches",
    "min_children",
    "size_min_m",
    "size_max_m",
    "valid_notice_m",
    "rank_exact",
    "w1",
    "w2",
    "w3",
    "endgame",
    "last_notice_m",
    "last_alignments",
    "trim_last",
    "exact_end",
    "exact_end_notice_m",
    "exact_end_conflicts",
    "exact_end_improve",
    "exact_end_transforms",
    "exact_end_voxels",
    "exact_hold",
    "exact_gi",
    "post_tries",
    "post_depth",
    "allow_added",
    "seed",
    "time_limit_s",
    "method",
    "ball_radius_voxels",
    "rotations",
    "plans",
    "first_conflicts",
    "lns_steps",
    "lns_pieces",
    "lns_conflicts",
    "lns_patience",
    "steady",
    "steady_slack",
)
_GROUP_OF = {"pieces": "", "seed": "", "time_limit_s": "", "method": ""}
_GROUP_OF.update(
    {
        f.name: g
        for g in GROUPS
        for f in dataclasses.fields(Params.__dataclass_fields__[g].default_factory)
    }
)
assert sorted(_FORMAT_ORDER) == sorted(_GROUP_OF), "every parameter has its place in puzzle.json"

# Our extensions over the paper, switched on by `dissect design` (each is
# measured in docs/solver.md; Params() alone is the paper as written).
EXTENSIONS = dict(
    transform_rule="free",
    room_fraction=0.5,  # co-seeding: transforms with room to grow
    seed_candidates=30,
    pairs_per_seed=3,  # more, and more varied, seed pairs ...
    extra_batches=20,
    min_children=3,  # ... drawn only while too few are valid
    early_abort=1.0,
    guard_fragments=True,  # co-expanding: drop stalled pieces, keep R connected
    balance=True,
    balance_fraction=0.8,  # piece sizes follow the remaining volume
    rank_exact=True,  # F3 on each candidate's own R_i
    endgame=True,
    last_alignments=3,
    trim_last=True,
    last_notice_m=1.5,  # the last pieces
    notice_ramp=4.0,  # deletion budgets grow to 5x for the last pieces
    exact_end=4,  # a failed subtree with <= 4 pieces left is finished exactly
    region_seeds=10,  # seeds in common regions when paired seeds run dry
)
