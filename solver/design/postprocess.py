"""Post-process the puzzle pieces (paper section 5.5): add deleted boundary
voxels back while keeping dissection and interlocking.

Deleted voxels on the boundary of an input model are ranked by the depth of
the hole they leave - the longest run of deleted voxels from them along the
six axis directions, in either form - then by noticeability. A ranked voxel
v of form k joins a randomly chosen neighbouring piece P_j; its counterpart
in the other form, T_j(v), is
  - simply added to P_j when it was deleted there;
  - taken from the piece P_j' that holds it, whose own counterpart back in
    form k is then deleted (and, if that is a boundary voxel, added back the
    same way, up to `post_depth` links, Fig. 12 c-f);
  - refused when it lies outside the other input shape (no exterior voxels
    are added unless allow_added).
After each change the pieces must stay face-connected and within the size
bounds, every piece must still leave along its direction in the disassembly
order, and every form must stay generalized interlocking; otherwise the change
is undone. Each voxel gets up to `post_tries` attempts; passes repeat until a
pass restores nothing (N_after / N_before = 1).
With three or more forms (the planned design) "the other form" is every other
form: the counterpart is added (or taken) in each, and a piece P_j' that loses
its voxel in one of them loses its counterparts in all the rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.blocking import blocking_graphs, gi_fast
from dissect.core.grid import DIR_VECTORS, ahead, is_connected
from dissect.core.planar import PLANAR_PAIRS

from .params import PostParams
from .state import DELETED, EMPTY, Inputs, State


@dataclass
class PostStats:
    deleted_boundary_before: tuple[int, ...]
    deleted_boundary_after: tuple[int, ...]
    added_back: int
    attempts: int
    passes: int


def deleted_boundary(state: State, inp: Inputs, k: int) -> np.ndarray:
    return (state.lab[k] == DELETED) & inp.boundary[k]


def hole_depth(state: State, k: int, voxels: np.ndarray) -> np.ndarray:
    """Longest run of deleted voxels starting at each voxel along the six directions."""
    lab = state.lab[k]
    dims = np.array(lab.shape)
    best = np.zeros(len(voxels), int)
    for v in DIR_VECTORS:
        run = np.zeros(len(voxels), int)
        alive = np.ones(len(voxels), bool)
        for step in range(1, int(dims.max()) + 1):
            p = voxels + step * v
            ok = np.all((p >= 0) & (p < dims), axis=1)
            val = np.full(len(voxels), EMPTY)
            val[ok] = lab[tuple(p[ok].T)]
            alive &= val == DELETED
            if not alive.any():
                break
            run += alive
        best = np.maximum(best, run)
    return best


class FormChecks:
    """Validation of a whole puzzle state (every form)."""

    def __init__(self, state: State, inp: Inputs, size_m: tuple[float, float]):
        self.inp, self.size_m = inp, size_m
        self.m = len(state.pieces)
        self.ids = [p.id for p in state.pieces]
        self.forms = len(state.lab)
        self.steps = [state.steps(k) for k in range(self.forms)]  # per form, last stays
        self.pairs = PLANAR_PAIRS if inp.planar else None  # None: the 15 pairs

    def ok(self, state: State, touched: set[int]) -> bool:
        M = self.inp.M
        for k in range(self.forms):
            lab = state.lab[k]
            for pid in touched:
                mask = lab == pid
                n = int(mask.sum())
                if n < self.size_m[0] * M or n > self.size_m[1] * M or not is_connected(mask):
                    return False
            g = np.where(lab > 0, lab, 0)
            if not gi_fast(blocking_graphs(g, self.m), range(1, self.m + 1), self.pairs):
                return False
            present = np.isin(g, self.ids)
            for pid, d in self.steps[k]:
                own = g == pid
                present &= ~own
                if ahead(present, d)[own].any():
                    return False
        return True


def _add_back(
    state: State,
    inp: Inputs,
    k: int,
    v: np.ndarray,
    rng,
    depth: int,
    allow_added: bool,
    touched: set[int],
) -> bool:
    """Try to restore deleted voxel v of form k (in place). False if impossible."""
    lab = state.lab[k]
    nbrs = []
    for dv in DIR_VECTORS:
        q = v + dv
        if np.all(q >= 0) and np.all(q < lab.shape) and lab[tuple(q)] > 0:
            nbrs.append(int(lab[tuple(q)]))
    if not nbrs:
        return False
    j = int(sorted(set(nbrs))[rng.integers(len(set(nbrs)))])
    rec = state.pieces[j - 1]
    there = []  # the counterpart of v in every other form, and what holds it now
    for k2 in range(len(state.lab)):
        if k2 == k:
            continue
        w = rec.move(k, k2, v)
        other = state.lab[k2]
        if not (np.all(w >= 0) and np.all(w < other.shape)):
            return False
        cur = int(other[tuple(w)])
        if cur == EMPTY and not allow_added:
            return False
        there.append((k2, w, cur))
    lab[tuple(v)] = j
    touched.add(j)
    lost = []  # voxels deleted from the pieces that lose a voxel to j
    for k2, w, cur in there:
        state.lab[k2][tuple(w)] = j
        if cur in (EMPTY, DELETED, 0):
            continue
        # taken from piece j' in form k2; its counterparts in the other forms are deleted
        jp = cur
        touched.add(jp)
        recp = state.pieces[jp - 1]
        for k3 in range(len(state.lab)):
            u = recp.move(k2, k3, w)
            if k3 != k2 and state.lab[k3][tuple(u)] == jp:  # not given to j just now
                state.lab[k3][tuple(u)] = DELETED
                lost.append((k3, u))
    # then the chain (Fig. 12 c-f): only once every form is consistent again
    for k3, u in lost:
        if inp.boundary[k3][tuple(u)] and depth > 0 and state.lab[k3][tuple(u)] == DELETED:
            _add_back(state, inp, k3, u, rng, depth - 1, allow_added, touched)
    return True


def _hole_score(state: State, inp: Inputs) -> float:
    """Total noticeability of deleted boundary voxels over every form."""
    n = len(state.lab)
    return float(sum(inp.notice[k][deleted_boundary(state, inp, k)].sum() for k in range(n)))


def postprocess(
    state: State,
    inp: Inputs,
    params: PostParams,
    rng: np.random.Generator,
    *,
    size_m: tuple[float, float],
    deadline=None,
    keep=None,
) -> tuple[State, PostStats]:
    """Returns the improved state and statistics (N_before / N_after per form).
    size_m: the pieces' size bounds in units of M (the tree's size_min_m, size_max_m).
    keep(state) -> bool, when given, must also hold after a change (the planned
    design keeps its steady forms steady: design.steadiness)."""
    import time

    checks = FormChecks(state, inp, size_m)
    score = _hole_score(state, inp)
    forms = range(len(state.lab))
    before = tuple(int(deleted_boundary(state, inp, k).sum()) for k in forms)
    added, attempts, passes = 0, 0, 0
    while True:
        passes += 1
        n_before = sum(int(deleted_boundary(state, inp, k).sum()) for k in forms)
        cands = []
        for k in forms:
            vox = np.argwhere(deleted_boundary(state, inp, k))
            if len(vox) == 0:
                continue
            depth = np.maximum(hole_depth(state, k, vox), 0)
            notice = inp.notice[k][tuple(vox.T)]
            for v, dep, nt in zip(vox, depth, notice):
                cands.append((-int(dep), -float(nt), k, tuple(int(c) for c in v)))
        cands.sort()
        for _, _, k, v in cands:
            if state.lab[k][v] != DELETED:
                continue
            for _ in range(params.post_tries):
                if deadline is not None and time.monotonic() > deadline:
                    break
                attempts += 1
                trial = state.copy()
                touched: set[int] = set()
                if not _add_back(
                    trial, inp, k, np.array(v), rng, params.post_depth, params.allow_added, touched
                ):
                    continue
                # a chain may swap one hole for another: keep only real gains
                new_score = _hole_score(trial, inp)
                if (
                    new_score < score - 1e-9
                    and checks.ok(trial, touched)
                    and (keep is None or keep(trial))
                ):
                    state, score = trial, new_score
                    added += 1
                    break
        n_after = sum(int(deleted_boundary(state, inp, k).sum()) for k in forms)
        if n_after >= n_before or (deadline is not None and time.monotonic() > deadline):
            break
    after = tuple(int(deleted_boundary(state, inp, k).sum()) for k in forms)
    return state, PostStats(before, after, added, attempts, passes)
