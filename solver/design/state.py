"""The construction state shared by the solver's steps (sections 5.2-5.4).

Two models k = 0, 1 (the paper's M^1, M^2), or more (the planned design's
three or more forms), are voxel grids of their own dims.
Each has a label grid with codes
    EMPTY   (-1)  outside the voxelized input,
    DELETED (-2)  removed by the solver (a hole when on the boundary),
    0             the remaining volume R_i,
    1..i          extracted pieces P_1..P_i.
A piece P_j maps model 0 to model 1 by a proper axis rotation plus an integer
translation: p1 = rot @ p0 + t (Transform). Directions are indices into
grid.DIR_NAMES; piece j moves out of model k along dirs[k]. With three or
more models, `more` holds its maps model 0 -> model k for k >= 2.

Also the types every designer shares (the paper's construction tree in
design.search, the planned design, the seed portfolio, `dissect interlock`'s
tree): `make_inputs` (what does not change during a design), `Stats` (the
search statistics of report.json), and the two ways a design ends without a
puzzle, `TimeLimit` and `NoSolution`, each carrying the deepest state reached.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from dissect.core.grid import DIR_VECTORS, rotate_direction

EMPTY = -1
DELETED = -2


@dataclass(frozen=True)
class Transform:
    """Model-0 voxel coordinates -> model-1 voxel coordinates: p1 = rot @ p0 + t."""

    rot: np.ndarray
    t: np.ndarray

    def fwd(self, p: np.ndarray) -> np.ndarray:
        return np.asarray(p) @ self.rot.T + self.t

    def inv(self, q: np.ndarray) -> np.ndarray:
        return (np.asarray(q) - self.t) @ self.rot

    def dir_fwd(self, d: int) -> int:
        return rotate_direction(self.rot, d)

    def key(self) -> tuple:
        return tuple(self.rot.ravel().tolist()) + tuple(self.t.tolist())


@dataclass
class PieceRecord:
    id: int
    T: Transform
    dirs: tuple[int, ...]  # extraction direction in model 0, model 1 (, model 2, ...)
    partners: tuple[int, int] = (0, 0)  # P_t per model (0: immobilized by R_i only)
    more: tuple[Transform, ...] = ()  # model 0 -> model k for k = 2, 3, ... (three or more forms)

    def to(self, k: int) -> Transform | None:
        """The map model 0 -> model k (None for k = 0: the identity)."""
        return None if k == 0 else self.T if k == 1 else self.more[k - 2]

    def move(self, k: int, k2: int, p: np.ndarray) -> np.ndarray:
        """Voxel p of model k -> the same voxel of the piece in model k2."""
        a, b = self.to(k), self.to(k2)
        p0 = p if a is None else a.inv(p)
        return p0 if b is None else b.fwd(p0)


@dataclass
class Inputs:
    """What does not change during the search."""

    occ: tuple[np.ndarray, ...]  # original models (bool), two or more
    notice: tuple[np.ndarray, ...]  # N(v), section 5.1
    m: int  # number of pieces wanted
    M: float  # desired voxels per piece
    diag: tuple[float, ...]  # bounding-box diagonals (voxels)
    boundary: tuple[np.ndarray, ...]  # boundary voxels of the originals
    planar: bool = False  # a planar puzzle (dissect.core.planar): 4 directions, 8 rotations


def make_inputs(occ0, occ1, notice0, notice1, m: int, planar: bool = False, more=()) -> Inputs:
    """The Inputs of a design of `m` pieces from two occupancy grids and their
    noticeability N(v) (section 5.1), plus `more` (occupancy, noticeability)
    pairs of further forms; M is model 0's voxels per piece. `planar`: one
    voxel thick grids of a planar puzzle (boundary in the plane)."""
    from dissect.core.planar import boundary_of

    occ = tuple(o.astype(bool) for o in (occ0, occ1, *(o for o, _ in more)))
    M = float(occ[0].sum()) / m
    diag = tuple(float(np.linalg.norm(o.shape)) for o in occ)
    return Inputs(
        occ,
        tuple(n.astype(float) for n in (notice0, notice1, *(n for _, n in more))),
        m,
        M,
        diag,
        tuple(boundary_of(o, planar) for o in occ),
        planar,
    )


@dataclass
class State:
    lab: list[np.ndarray]  # two int16 label grids
    pieces: list[PieceRecord] = field(default_factory=list)
    deleted_notice: float = 0.0  # total N of deleted boundary voxels so far
    align: Transform | None = None  # overlap alignment of R^1, R^2 (metrics, 5.1)
    # removal steps (piece id, direction) per form when the forms come apart in
    # different orders (the planned design); None: P_1 .. P_{n-1} in both
    orders: tuple[list[tuple[int, int]], ...] | None = None

    def remain(self, k: int) -> np.ndarray:
        return self.lab[k] == 0

    def steps(self, k: int) -> list[tuple[int, int]]:
        """The disassembly of form k: (piece id, direction) for all pieces but the last."""
        if self.orders is not None:
            return list(self.orders[k])
        return [(p.id, p.dirs[k]) for p in self.pieces[:-1]]

    def copy(self) -> "State":
        return State(
            [g.copy() for g in self.lab],
            list(self.pieces),
            self.deleted_notice,
            self.align,
            self.orders,
        )

    @property
    def n(self) -> int:
        return len(self.pieces)


class TimeLimit(Exception):
    """The design's time ran out; `best` is the deepest state reached (or None)."""

    def __init__(self, best: State | None):
        super().__init__("time limit")
        self.best = best


@dataclass
class Stats:
    """What a construction search did (report.json's `search`, by `to_dict`);
    `seconds` are wall-clock seconds per step."""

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
        return {
            "nodes_expanded": self.nodes,
            "candidates_generated": self.candidates,
            "candidates_valid": self.accepted,
            "backtracks": self.backtracks,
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
            "valid_by_depth": dict(sorted(self.depth_valid.items())),
        }


class NoSolution(Exception):
    """Every branch failed without a puzzle; `best` is the deepest state reached."""

    def __init__(self, best: State | None):
        super().__init__("search exhausted")
        self.best = best


def initial_state(inp: Inputs) -> State:
    lab = [np.where(o, 0, EMPTY).astype(np.int16) for o in inp.occ]
    return State(lab)


def gather(grid: np.ndarray, pts: np.ndarray, fill=0):
    """grid[pts] with `fill` where pts lies outside the grid. pts: (..., 3) int."""
    pts = np.asarray(pts)
    dims = np.array(grid.shape)
    inside = np.all((pts >= 0) & (pts < dims), axis=-1)
    out = np.full(pts.shape[:-1], fill, dtype=grid.dtype)
    q = pts[inside]
    out[inside] = grid[q[:, 0], q[:, 1], q[:, 2]]
    return out


def inside(grid_shape, pts: np.ndarray) -> np.ndarray:
    return np.all((pts >= 0) & (pts < np.array(grid_shape)), axis=-1)


@dataclass
class Columns:
    """Columns of voxels that must leave together with a piece (section 5.2).

    For start voxels c in model 0 (with T(c) in model 1), column position k
    is c + k*d0 in model 0 and T(c) + k*d1 in model 1 (d1 = T d0, so the
    columns correspond voxel by voxel). a[k]/b[k]: the position is in the
    remaining volume of model 0/1. The piece takes the run k < L where both
    are; every remaining voxel further along (k >= L) in either model would
    block the piece and is deleted (the paper's ||U2|| - ||U1|| deletions)."""

    pts0: np.ndarray  # (n, K, 3)
    pts1: np.ndarray  # (n, K, 3)
    take: np.ndarray  # (n, K) bool: becomes part of the piece
    del0: np.ndarray  # (n, K) bool: deleted from model 0
    del1: np.ndarray  # (n, K) bool: deleted from model 1
    a: np.ndarray
    b: np.ndarray


def columns(r0: np.ndarray, r1: np.ndarray, T: Transform, starts: np.ndarray, d0: int) -> Columns:
    starts = np.asarray(starts, dtype=np.int64).reshape(-1, 3)
    d1 = T.dir_fwd(d0)
    K = int(max(max(r0.shape), max(r1.shape))) + 1
    k = np.arange(K)
    pts0 = starts[:, None, :] + k[None, :, None] * DIR_VECTORS[d0]
    pts1 = T.fwd(starts)[:, None, :] + k[None, :, None] * DIR_VECTORS[d1]
    a = gather(r0, pts0, False)
    b = gather(r1, pts1, False)
    both = a & b
    L = np.where(both.all(1), K, np.argmin(both, axis=1))
    take = k[None, :] < L[:, None]
    return Columns(pts0, pts1, take, a & ~take, b & ~take, a, b)


def column_cost(
    col: Columns, ao0: np.ndarray, ao1: np.ndarray, n0: np.ndarray, n1: np.ndarray, omega: float
) -> np.ndarray:
    """E(u1, u2) of eq. (5) per column: sum of A(u)O(u) over the remaining
    voxels of both columns (U^1, U^2), plus omega * (number deleted) * N(u')
    where u' is the far end of the column that loses voxels."""
    e = (gather(ao0, col.pts0, 0.0) * col.a).sum(1) + (gather(ao1, col.pts1, 0.0) * col.b).sum(1)
    for dl, present, pts, notice in (
        (col.del0, col.a, col.pts0, n0),
        (col.del1, col.b, col.pts1, n1),
    ):
        cnt = dl.sum(1)
        has = cnt > 0
        if has.any():
            K = present.shape[1]
            far = K - 1 - np.argmax(present[:, ::-1], axis=1)
            far_pts = pts[np.arange(len(far)), far]
            e = e + omega * cnt * gather(notice, far_pts, 0.0) * has
    return e
