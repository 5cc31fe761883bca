"""The paper's construction tree (dissect.solver.design.search) on ONE shape.

The solver designs pieces for two models at once. Given the same grid as both
models and the identity transform rule, co-seeding pairs every seed voxel with
itself, so each piece is the same in "both" models and the search becomes
the paper's iterative piece extraction on one shape, with its stabilization
(formal model, co-blocking) and exact generalized-interlocking checks of every
intermediate assembly. Nothing is forked: this module only sets parameters
and reads the result.

A dissection must not lose voxels, so every voxel gets noticeability 1 and
every deleted-noticeability budget (per piece, co-cleaning, last piece, and
no ramp towards the last pieces) is set below one voxel: any candidate piece
that would delete a voxel is discarded.
"""

from __future__ import annotations

import numpy as np

from dissect.core.progress import SearchProgress
from dissect.solver.design.params import Params
from dissect.solver.design.search import search
from dissect.solver.design.state import (
    DELETED,
    NoSolution,
    Stats,
    TimeLimit,
    initial_state,
    make_inputs,
)


class TreeFailure(Exception):
    """The tree found no puzzle: `reason` is "time" or "exhausted"; `partial`
    is the deepest partial construction (labels, remaining volume = m + 1)."""

    def __init__(self, reason: str, partial: np.ndarray | None, stats: dict):
        super().__init__(reason)
        self.reason, self.partial, self.stats = reason, partial, stats


def tree_params(m: int, voxels: int, lo: int, hi: int, seed: int, time_limit: float) -> Params:
    """Params.default with the identity transform, piece sizes lo..hi voxels
    (as fractions of M = voxels / m, half a voxel of slack against rounding)
    and no deletions allowed (budgets of half a voxel of noticeability 1)."""
    M = voxels / m
    none = 0.5 / M  # below one voxel of noticeability 1
    return Params.default(pieces=m, seed=seed, time_limit_s=time_limit).but(
        transform_rule="identity",
        size_min_m=(lo - 0.5) / M,
        size_max_m=(hi + 0.5) / M,
        valid_notice_m=none,
        clean_notice_m=none,
        last_notice_m=none,
        notice_ramp=0.0,
    )


def _labels(state, m: int) -> np.ndarray:
    lab = state.lab[0]
    g = np.where(lab > 0, lab, 0).astype(np.int32)
    g[lab == 0] = m + 1
    return g


def solve(
    occ: np.ndarray,
    m: int,
    lo: int,
    hi: int,
    seed: int = 0,
    time_limit: float = 600.0,
    progress: SearchProgress | None = None,
) -> tuple[np.ndarray, list[int], dict]:
    """Cut `occ` into m generalized-interlocking pieces of lo..hi voxels with
    the construction tree. Returns (labels 1..m, removal directions of pieces
    1..m-1, search statistics); raises TreeFailure. `progress(pieces_done,
    stats)` is the search's callback."""
    occ = occ.astype(bool)
    notice = occ.astype(float)
    inp = make_inputs(occ, occ, notice, notice, m)
    params = tree_params(m, int(occ.sum()), lo, hi, seed, time_limit)
    stats = Stats()
    try:
        state = search(inp, initial_state(inp), params, stats, progress)
    except (TimeLimit, NoSolution) as exc:
        reason = "time" if isinstance(exc, TimeLimit) else "exhausted"
        part = _labels(exc.best, m) if exc.best is not None else None
        raise TreeFailure(reason, part, stats.to_dict()) from None
    if (state.lab[0] == DELETED).any() or (state.lab[0] == 0).any():
        # the budgets above forbid deletions; a state with some is not a dissection
        raise TreeFailure("exhausted", _labels(state, m), stats.to_dict())
    labels = np.where(state.lab[0] > 0, state.lab[0], 0).astype(np.int32)
    dirs = [int(rec.dirs[0]) for rec in state.pieces[:-1]]
    return labels, dirs, dict(stats.to_dict(), parameters=params.to_dict())
