"""Co-expanding (paper section 5.2): grow a piece from its seed pair in both
models at once, keeping P^2 = T(P^1) exactly.

Each step takes the face neighbours u1 of P^1 in R^1 whose image T(u1) is in
R^2, evaluates E(u1, u2) (eq. 5: accessibility x compatibility over the
columns U^1, U^2 that must leave with the piece, plus omega x the deletions
needed to keep the shapes equal x the noticeability of the far voxel) and
adds one, drawn with probability inversely proportional to E, together with
its column; until the piece has about 0.6 M voxels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from dissect.core.grid import FACE6

from .state import Columns, Transform, column_cost, columns, gather


@dataclass
class Build:
    """A piece under construction in both models (all grids bool)."""

    T: Transform
    dirs: tuple[int, int]
    r: list[np.ndarray]  # remaining volumes, shrinking as the piece grows
    p: list[np.ndarray]  # the piece in each model
    deleted: list[np.ndarray]  # voxels deleted while building this piece
    _near: np.ndarray | None = None  # cache: P^1 and its face neighbours

    @classmethod
    def start(
        cls, remain: tuple[np.ndarray, np.ndarray], T: Transform, dirs, seed0: np.ndarray
    ) -> "Build":
        b = cls(
            T,
            tuple(dirs),
            [remain[0].copy(), remain[1].copy()],
            [np.zeros(remain[0].shape, bool), np.zeros(remain[1].shape, bool)],
            [np.zeros(remain[0].shape, bool), np.zeros(remain[1].shape, bool)],
        )
        b.add_columns(columns(b.r[0], b.r[1], T, seed0[None, :], dirs[0]), np.array([0]))
        return b

    @property
    def size(self) -> int:
        return int(self.p[0].sum())

    def copy(self) -> "Build":
        return Build(
            self.T,
            self.dirs,
            [a.copy() for a in self.r],
            [a.copy() for a in self.p],
            [a.copy() for a in self.deleted],
        )

    def add_columns(self, col: Columns, rows: np.ndarray) -> list:
        """Add the columns `rows` of `col`: their runs join the piece, the voxels
        beyond the runs are deleted (a voxel taken by one column is never
        deleted by another). Returns the voxels that left each remaining
        volume, [(taken, deleted)] per model, so the step can be undone."""
        rows = np.asarray(rows)
        changed = []
        for k, pts, dl in ((0, col.pts0, col.del0), (1, col.pts1, col.del1)):
            take = pts[rows][col.take[rows]]
            gone = pts[rows][dl[rows]]
            tk = tuple(take.T)
            if len(gone):
                gone = gone[self.r[k][tuple(gone.T)]]
                if len(take) and len(gone):
                    tmask = np.zeros(self.r[k].shape, bool)
                    tmask[tk] = True
                    gone = gone[~tmask[tuple(gone.T)]]
                self.deleted[k][tuple(gone.T)] = True
                self.r[k][tuple(gone.T)] = False
            if len(take):
                take = take[self.r[k][tk]] if len(take) else take
                tk = tuple(take.T)
                self.p[k][tk] = True
                self.r[k][tk] = False
                self.deleted[k][tk] = False
                if k == 0:
                    self._grow_near(take)
            changed.append((take, gone))
        return changed

    def undo(self, changed: list) -> None:
        self._near = None  # recomputed on the next frontier()
        for k, (take, gone) in enumerate(changed):
            if len(take):
                tk = tuple(take.T)
                self.p[k][tk] = False
                self.r[k][tk] = True
            if len(gone):
                g = tuple(gone.T)
                self.deleted[k][g] = False
                self.r[k][g] = True

    def frontier(self) -> np.ndarray:
        """Face neighbours u1 of P^1 in R^1 whose image T(u1) lies in R^2."""
        if self._near is None:
            self._near = ndimage.binary_dilation(self.p[0], FACE6)
        cand = np.argwhere(self._near & self.r[0])
        if len(cand) == 0:
            return cand
        return cand[gather(self.r[1], self.T.fwd(cand), False)]

    def _grow_near(self, pts: np.ndarray) -> None:
        """Keep the cached neighbourhood of P^1 up to date after adding pts."""
        if self._near is None or len(pts) == 0:
            return
        from dissect.core.grid import DIR_VECTORS

        shape = np.array(self._near.shape)
        q = (pts[:, None, :] + np.vstack([np.zeros(3, int), DIR_VECTORS])[None]).reshape(-1, 3)
        q = q[np.all((q >= 0) & (q < shape), axis=1)]
        self._near[tuple(q.T)] = True


def _connected(r: np.ndarray) -> bool:
    return ndimage.label(r, FACE6)[1] <= 1


def keeps_connected(r: np.ndarray, removed: np.ndarray) -> bool:
    """Is r (already without `removed`) still face-connected, given that it
    was before? Each removed voxel is first tested locally: if its
    neighbours left in r are connected inside its 3x3x3 neighbourhood, any
    path through it can go around it. Only when that fails for some voxel is
    the whole grid labelled (scipy.ndimage.label)."""
    if len(removed) == 0:
        return True
    shape = np.array(r.shape)
    local_ok = True
    for v in removed:
        lo = np.maximum(v - 1, 0)
        hi = np.minimum(v + 2, shape)
        box = r[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
        c = v - lo
        present = []
        for d in range(3):
            for s in (-1, 1):
                q = c.copy()
                q[d] += s
                if 0 <= q[d] < box.shape[d] and box[tuple(q)]:
                    present.append(tuple(q))
        if len(present) > 1:
            lab, _ = ndimage.label(box, FACE6)
            if len({lab[q] for q in present}) > 1:
                local_ok = False
                break
    return True if local_ok else _connected(r)


def coexpand(
    build: Build,
    ao: tuple,
    notice: tuple,
    target: float,
    omega: float,
    rng: np.random.Generator,
    *,
    notice_budget: float = np.inf,
    guard: bool = False,
    allow: np.ndarray | None = None,
) -> int:
    """Grow `build` in place until it has >= target voxels (or cannot grow).

    Candidates whose deletions alone would take the piece's deleted
    noticeability past `notice_budget` are skipped: co-cleaning would discard
    the piece for it anyway (0.05 M), so drawing them only wastes the
    candidate. With `allow` (model-0 mask) the piece grows only inside it.
    Returns the number of growth steps."""
    steps = 0
    spent = float(notice[0][build.deleted[0]].sum() + notice[1][build.deleted[1]].sum())
    banned: set[tuple] = set()
    while build.size < target:
        cand = build.frontier()
        if allow is not None and len(cand):
            cand = cand[allow[tuple(cand.T)]]
        if banned and len(cand):
            cand = cand[[tuple(c) not in banned for c in cand.tolist()]]
        if len(cand) == 0:
            break
        col = columns(build.r[0], build.r[1], build.T, cand, build.dirs[0])
        cost = (gather(notice[0], col.pts0, 0.0) * col.del0).sum(1) + (
            gather(notice[1], col.pts1, 0.0) * col.del1
        ).sum(1)
        ok = spent + cost <= notice_budget
        if not ok.any():
            break
        E = column_cost(col, ao[0], ao[1], notice[0], notice[1], omega)
        w = np.where(ok, 1.0 / np.maximum(E, 1e-9), 0.0)
        i = int(rng.choice(len(w), p=w / w.sum()))
        changed = build.add_columns(col, np.array([i]))
        if guard and not all(
            keeps_connected(build.r[k], np.concatenate(changed[k])) for k in (0, 1)
        ):
            # our extension: a step that cuts a fragment off a remaining
            # volume is undone (co-cleaning would have to delete or absorb it)
            build.undo(changed)
            banned.add(tuple(cand[i].tolist()))
            continue
        spent += float(cost[i])
        steps += 1
    return steps
