"""`dissect interlock`: cut ONE shape into m interlocking pieces.

Two models of interlocking (docs/interlock.md):
- "generalized" (Tang et al. 2019, section 4): every nonempty proper subset
  of the pieces moves along at most one axis direction (`dissect verify`'s
  rule 3);
- "recursive" (Song et al. 2012): along the disassembly order every
  intermediate assembly of three or more pieces is interlocking with a single
  key, the piece removed next (dissect.core.blocking.interlocking_key), and that
  key moves along its removal direction only.

Two methods: the paper's construction tree (interlock.tree, which
runs design.search unchanged) and an exact SAT formulation
(interlock.exact). `auto` picks the one measured to be better for the
request (docs/interlock.md, docs/benchmarks.md).

Piece ids are 1..m in disassembly order (piece 1 leaves first, piece m
stays). Voxel units; +z up.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from dissect.core.errors import InputError
from dissect.core.grid import DIR_NAMES
from dissect.core.progress import Progress
from dissect.core.puzzle import Puzzle
from dissect.solver.design.designer import MIN_PIECE_VOXELS

from .request import Request

# Above this many voxels `auto` uses the tree for generalized interlocking
# without --equal: measured on 5^3 (m = 8) and 6^3 (m = 10) cubes, the tree
# finds puzzles in 20-30 s where the exact search found none in 90 s (its
# formula grows with voxels x piece size and voxels x pieces^2).
EXACT_AUTO_MAX_VOXELS = 64
EQUAL_FIRST_CONFLICTS = 200_000  # exact search without --equal: equal sizes first (about 30 s)


@dataclass
class Result:
    labels: np.ndarray | None  # (nx, ny, nz) int32, ids 1..m, 0 outside; None on failure
    directions: list[int]  # removal direction index of pieces 1..m-1
    method: str  # the method that ran ("exact" or "tree")
    report: dict
    failure: str = ""  # "" | "time" | "infeasible" | "exhausted"
    partial: np.ndarray | None = None  # tree only: deepest partial labels (remaining = m + 1)
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)


def size_bounds(voxels: int, m: int, equal: bool) -> tuple[int, int]:
    """Allowed piece sizes (voxels). `equal`: all within one voxel, i.e.
    floor(V/m) .. ceil(V/m). Otherwise the solver's default band
    [0.6 M, 1.4 M] with M = V/m (design.params)."""
    from dissect.solver.design.params import Params

    q, r = divmod(voxels, m)
    if equal:
        return q, q + (1 if r else 0)
    p = Params().tree
    M = voxels / m
    return max(1, math.ceil(p.size_min_m * M - 1e-9)), max(1, math.floor(p.size_max_m * M + 1e-9))


def check_request(voxels: int, req: Request) -> None:
    """Bad requests exit 2 with one line (InputError)."""
    m = req.pieces
    if voxels / m < MIN_PIECE_VOXELS:
        raise InputError(
            f"`pieces` {m} is too many for {voxels} voxels (at most {voxels // MIN_PIECE_VOXELS}, "
            f"{MIN_PIECE_VOXELS} voxels a piece); use a larger shape or fewer pieces"
        )


def choose_method(voxels: int, req: Request) -> str:
    """The method `auto` runs: exact for recursive interlocking, for `equal`
    and for small shapes (where it is measured to win); the tree otherwise."""
    if req.method != "auto":
        return req.method
    if req.model == "recursive" or req.equal or voxels <= EXACT_AUTO_MAX_VOXELS:
        return "exact"
    return "tree"


def interlock(occ: np.ndarray, req: Request, progress: Progress | None = None) -> Result:
    """Cut the bool grid `occ` (+z up) into req.pieces pieces. Never raises
    for a search that fails: the Result says why (`failure`).
    `progress(pieces placed or None, req.pieces, note)` is called now and then."""
    from . import exact as interlock_sat
    from . import tree as interlock_tree

    occ = np.asarray(occ, dtype=bool)
    voxels = int(occ.sum())
    check_request(voxels, req)
    from dissect.core.grid import is_connected

    if not is_connected(occ):
        raise InputError(
            "the shape is not one face-connected piece of material; it cannot be an interlocking assembly"
        )
    lo, hi = size_bounds(voxels, req.pieces, req.equal)
    method = choose_method(voxels, req)
    report = {
        "request": req.to_dict(),
        "method": method,
        "voxels": voxels,
        "piece_size_bounds": [lo, hi],
        "dims": list(occ.shape),
    }
    t0 = time.perf_counter()
    if method == "exact":
        try:
            labels, dirs, stats = _exact(occ, req, lo, hi, voxels, progress, report)
        except (interlock_sat.ExactTimeLimit, interlock_sat.Infeasible) as exc:
            report["search"] = exc.stats.to_dict()
            why = "time" if isinstance(exc, interlock_sat.ExactTimeLimit) else "infeasible"
            return Result(None, [], method, report, why, seconds=time.perf_counter() - t0)
        report["search"] = stats.to_dict()
    else:

        def on_node(depth, stats):
            if progress:
                progress(
                    depth,
                    req.pieces,
                    f"backtracks {stats.backtracks} candidates {stats.candidates}",
                )

        try:
            labels, dirs, stats = interlock_tree.solve(
                occ, req.pieces, lo, hi, req.seed, req.time_limit_s, on_node
            )
        except interlock_tree.TreeFailure as exc:
            report["search"] = exc.stats
            return Result(
                None,
                [],
                method,
                report,
                exc.reason,
                partial=exc.partial,
                seconds=time.perf_counter() - t0,
            )
        report["search"] = stats
    seconds = time.perf_counter() - t0
    report["seconds"] = round(seconds, 3)
    return Result(labels, dirs, method, report, seconds=seconds)


def _exact(occ, req: Request, lo: int, hi: int, voxels: int, progress, report: dict):
    """The exact search. Without --equal it first tries equal sizes (a subset
    of the allowed band whose formula is smaller and, measured on the 4^3
    cube, solved several times faster) for EQUAL_FIRST_CONFLICTS conflicts,
    then the whole band in the time left. The switch depends on conflicts,
    not on the clock, so the result does not depend on the time limit."""
    from . import exact as interlock_sat

    t0 = time.perf_counter()
    if not req.equal:
        qlo, qhi = size_bounds(voxels, req.pieces, True)
        try:
            out = interlock_sat.solve(
                occ,
                req.pieces,
                qlo,
                qhi,
                req.model,
                req.seed,
                req.time_limit_s,
                progress,
                max_conflicts=EQUAL_FIRST_CONFLICTS,
            )
            report["stage"] = "equal sizes first"
            return out
        except interlock_sat.ExactBudget as exc:
            report["equal_first"] = exc.stats.to_dict()
        except interlock_sat.Infeasible as exc:
            report["equal_first"] = dict(exc.stats.to_dict(), infeasible=True)
        report["stage"] = "whole size band"
    left = req.time_limit_s - (time.perf_counter() - t0)
    if left <= 0:
        from .exact import ExactStats, ExactTimeLimit

        raise ExactTimeLimit(ExactStats())
    return interlock_sat.solve(occ, req.pieces, lo, hi, req.model, req.seed, left, progress)


def to_puzzle(
    shape, labels: np.ndarray, dirs: list[int], voxel_size_mm: float, meta: dict
) -> Puzzle:
    """The one-form puzzle (dissect.core.puzzle.Puzzle) of a result: pieces in form-0
    coordinates, the disassembly list in id order (piece m stays)."""
    from dissect.core.puzzle import from_label_grids

    steps = [(i + 1, DIR_NAMES[d]) for i, d in enumerate(dirs)]
    puzzle = from_label_grids(
        [labels],
        [shape.name],
        voxel_size_mm=voxel_size_mm,
        originals=[shape.occupancy],
        disassembly=[steps],
        meta=meta,
    )
    puzzle.forms[0].source = dict(shape.source)
    return puzzle


def failure_message(res: Result, req: Request) -> str:
    """One line saying why no puzzle was written and what to try."""
    what = f"{req.pieces} {req.model} interlocking pieces" + (" of equal size" if req.equal else "")
    if res.failure == "time":
        return (
            f"no puzzle of {what} within `time_limit_s` {req.time_limit_s:g} s ({res.method} search); "
            "try a longer `time_limit_s`, another `seed`, fewer `pieces` or without `equal`"
        )
    if res.failure == "infeasible":
        return (
            f"no puzzle of {what} exists for this shape: the exact search proved it "
            "(every cut was ruled out); use fewer `pieces`, drop `equal` or try `model` generalized"
        )
    return (
        f"no puzzle of {what}: the construction tree was exhausted; try another `seed`, "
        "`method` exact or fewer `pieces`"
    )


def summary(report: dict) -> dict:
    """The interlocking part of a `dissect verify` report, for report.json."""
    fr = report["forms"][0]
    return {
        "valid": report["valid"],
        "reasons": report["reasons"][:10],
        "generalized_interlocking": fr["generalized_interlocking"],
        "conventional_interlocking": fr["conventional_interlocking"],
        "recursive_interlocking": fr["recursive_interlocking"],
        "piece_sizes": report["piece_sizes"],
    }


def piece_sizes(labels: np.ndarray) -> list[int]:
    return np.bincount(labels.ravel())[1:].astype(int).tolist()
