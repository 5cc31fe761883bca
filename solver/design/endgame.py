"""The last few pieces by an exact search (our extension of section 5.4).

The construction tree makes one piece at a time and checks the last one
(5.4); on the paper's pairs it stalls a few pieces short, because the two
remaining volumes no longer match well enough for co-seeding and
co-expanding to find a common piece (docs/solver.md). When k pieces are left
(k <= params.exact_end) the rest of the problem is small (about k M voxels
per model), and it is stated here as one Boolean formula for a SAT solver
(CaDiCaL through python-sat, as interlock.exact):

- a[f][v, j]: voxel v of the remaining volume of model f belongs to new
  piece j (pieces n+1 .. n+k, removed in this order after P_1..P_n; the last
  one stays); a voxel in no new piece is deleted;
- t[j, c]: new piece j maps model 0 to model 1 by candidate transform c (the
  best alignments of the two remaining volumes, several per rotation), and
  then v in piece j of model 0 <-> T_c(v) in piece j of model 1, so the two
  copies of every piece are congruent;
- each piece face-connected (tree encoding of interlock_sat, on model 0:
  model 1 holds a congruent copy), lo..hi voxels (the paper's [0.6 M, 1.4 M]);
- a removal direction per new piece but the last, in model 0 and (rotated by
  T_c) model 1, with no voxel of a later piece on its rays;
- generalized interlocking (section 4) of *both whole forms*: the fixed
  pieces P_1..P_n are constants, the blocking edges to and between new
  pieces are literals, and each of the 15 union graphs must be strongly
  connected (reachability from the last piece; the fixed pieces' constant
  strongly connected parts are contracted first);
- with `hold` (default), every new piece on its own is blocked along all six
  directions (generalized interlocking alone lets one slide along one
  direction, held by friction; the drop tests shook such pieces loose);
- noticeable deletions (boundary voxels, weighted by N(v) in quarters) are
  counted by a totalizer; the first model is improved by tightening the
  bound while the conflict budget lasts.

A model of the formula is a finished puzzle: the two forms pass the exact
checks of `dissect verify` (re-checked on the result). Budgets are counted
in solver conflicts, never seconds, so a seed gives the same puzzle on any
machine; the clock only decides whether the run's time limit has passed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from dissect.core.blocking import DIR_PAIRS, blocking_graphs, gi_fast, removable
from dissect.core.grid import DIR_VECTORS, ROT_DIR, ROTATIONS, is_connected

from ..sat import CHUNK_CONFLICTS, SOLVER, ClauseBuilder, face_neighbours, spent_conflicts
from .alignments import candidate_transforms
from .state import DELETED, PieceRecord, State, Transform, gather

NOTICE_STEPS = 4  # N(v) is counted in quarters: a fully noticeable voxel weighs 4


BIG_FORMULA = 200_000  # clauses; see `finish`


class EndTimeLimit(Exception):
    """The run's deadline passed while the solver was working."""


@dataclass
class EndResult:
    state: State | None
    why: str  # "" on success, else why there is no puzzle
    conflicts: int = 0
    cost: int | None = None  # noticeable deletions of the model, in quarters of N


class EndFormula(ClauseBuilder):
    """The formula of the module docstring for a state with n fixed pieces."""

    def __init__(
        self,
        lab: list[np.ndarray],
        n_fixed: int,
        k: int,
        lo: int,
        hi: int,
        transforms: list[Transform],
        notice: tuple[np.ndarray, np.ndarray],
        hold: bool = True,
    ):
        self.top = 0
        self.clauses = []
        self.nf, self.k, self.Ts = n_fixed, k, transforms
        self.labs = lab
        self.vox, self.idx, self.X = [], [], []
        for g in lab:
            occ = g == 0
            vox = np.argwhere(occ)
            idx = np.full(g.shape, -1, dtype=np.int64)
            idx[tuple(vox.T)] = np.arange(len(vox))
            self.vox.append(vox)
            self.idx.append(idx)
            self.X.append(self.new(len(vox) * k).reshape(len(vox), k))
        # the shared encodings (connectivity, sizes) run on model 0
        self.N, self.m, self.x = len(self.vox[0]), k, self.X[0]
        self.lo, self.hi = lo, hi
        self.nbrs = face_neighbours(self.vox[0], self.idx[0])
        self.cost_lits: list[int] = []
        for f in (0, 1):
            self._partition(f, notice[f])
        self._transforms()
        self._connectivity()
        self._sizes()
        self.dirs = [self.new(max(0, k - 1) * 6).reshape(max(0, k - 1), 6) for _ in (0, 1)]
        self._directions()
        for f in (0, 1):
            self._removal(f)
        for f in (0, 1):
            self._adjacency(f)
            self._generalized(f)
            if hold:
                self._held(f)

    # -- helpers
    def _lookup(self, f: int, pts: np.ndarray) -> np.ndarray:
        """Voxel index in model f's remaining volume of each point, -1 if none."""
        return gather(self.idx[f], pts, -1)

    def _label_at(self, f: int, pts: np.ndarray) -> np.ndarray:
        return gather(self.labs[f], pts, -1).astype(np.int64)

    # -- constraints
    def _partition(self, f: int, notice: np.ndarray):
        X, k = self.X[f], self.k
        for v in range(len(X)):
            for a in range(k):
                for b in range(a + 1, k):
                    self.add([-X[v, a], -X[v, b]])
        w = np.rint(notice[tuple(self.vox[f].T)] * NOTICE_STEPS).astype(int)
        w[(notice[tuple(self.vox[f].T)] > 0) & (w == 0)] = 1
        for v in np.flatnonzero(w > 0):
            dl = int(self.new(1)[0])  # dl <- v in no new piece (deleted)
            self.add([dl] + X[v].tolist())
            self.cost_lits += [dl] * int(w[v])

    def _transforms(self):
        k, C = self.k, len(self.Ts)
        self.t = self.new(k * C).reshape(k, C)
        for j in range(k):
            self.add(self.t[j])
            for a in range(C):
                for b in range(a + 1, C):
                    self.add([-self.t[j, a], -self.t[j, b]])
        for c, T in enumerate(self.Ts):
            to1 = self._lookup(1, T.fwd(self.vox[0]))
            to0 = self._lookup(0, T.inv(self.vox[1]))
            for j in range(self.k):
                tl = int(self.t[j, c])
                for src, dst, Xs, Xd in (
                    (0, to1, self.X[0], self.X[1]),
                    (1, to0, self.X[1], self.X[0]),
                ):
                    for v in range(len(Xs)):
                        if dst[v] >= 0:
                            self.add([-tl, -Xs[v, j], Xd[dst[v], j]])
                        else:
                            self.add([-tl, -Xs[v, j]])

    def _directions(self):
        for f in (0, 1):
            D = self.dirs[f]
            for j in range(self.k - 1):
                self.add(D[j])
                for a in range(6):
                    for b in range(a + 1, 6):
                        self.add([-D[j, a], -D[j, b]])
        # model 1's direction is model 0's rotated by the piece's transform
        rot_index = [
            next(r for r, R in enumerate(ROTATIONS) if np.array_equal(R, T.rot)) for T in self.Ts
        ]
        for j in range(self.k - 1):
            for c, r in enumerate(rot_index):
                for d in range(6):
                    self.add([-self.t[j, c], -self.dirs[0][j, d], self.dirs[1][j, ROT_DIR[r, d]]])

    def _removal(self, f: int):
        """A voxel of new piece j leaving along d has no voxel of a later new
        piece on its ray (fixed pieces have left already; deleted voxels and
        the outside are empty)."""
        X, D, vox, k = self.X[f], self.dirs[f], self.vox[f], self.k
        dims = np.array(self.labs[f].shape)
        steps = np.arange(1, int(dims.max()) + 1)[:, None]
        for v in range(len(vox)):
            for d in range(6):
                ray = vox[v] + steps * DIR_VECTORS[d]
                ray = ray[np.all((ray >= 0) & (ray < dims), axis=1)]
                ahead = self.idx[f][tuple(ray.T)]
                for u in ahead[ahead >= 0]:
                    for j in range(k - 1):
                        for j2 in range(j + 1, k):
                            self.add([-X[v, j], -D[j, d], -X[u, j2]])

    def _adjacency(self, f: int):
        """E[ax][a][b] (nodes: fixed pieces 0..nf-1, new pieces nf..nf+k-1):
        True/False for two fixed pieces, else a literal that implies some
        voxel of a has its +ax neighbour in b."""
        nf, k, X, vox = self.nf, self.k, self.X[f], self.vox[f]
        n = nf + k
        lab = self.labs[f]
        Gc = blocking_graphs(np.where(lab > 0, lab, 0), nf)
        E = [[[False] * n for _ in range(n)] for _ in range(3)]
        for ax in range(3):
            for a in range(nf):
                for b in range(nf):
                    if a != b and Gc[2 * ax, a + 1, b + 1]:
                        E[ax][a][b] = True
            step = np.zeros(3, dtype=np.int64)
            step[ax] = 1
            below = self._label_at(f, vox - step)  # fixed piece under a remaining voxel
            above = self._label_at(f, vox + step)
            up = self._lookup(f, vox + step)  # remaining voxel above
            for p in range(1, nf + 1):
                us = np.flatnonzero(below == p)  # fixed p -> new j through these
                vs = np.flatnonzero(above == p)  # new j -> fixed p
                for j in range(k):
                    for lits, (a, b) in ((X[us, j], (p - 1, nf + j)), (X[vs, j], (nf + j, p - 1))):
                        if len(lits):
                            e = int(self.new(1)[0])
                            self.add([-e] + lits.tolist())
                            E[ax][a][b] = e
            pairs = [(v, int(up[v])) for v in range(len(vox)) if up[v] >= 0]
            for a in range(k):
                for b in range(k):
                    if a == b or not pairs:
                        continue
                    e = int(self.new(1)[0])
                    z = self.new(len(pairs))
                    for zz, (v, u) in zip(z, pairs):
                        self.add([-zz, X[v, a]])
                        self.add([-zz, X[u, b]])
                    self.add([-e] + z.tolist())
                    E[ax][nf + a][nf + b] = e
        self.E = E

    def G(self, d: int, a: int, b: int):
        """Piece b blocks piece a along d: literal or constant."""
        ax = d // 2
        return self.E[ax][a][b] if d % 2 == 0 else self.E[ax][b][a]

    def _union(self, d1: int, d2: int, a: int, b: int):
        g = [self.G(d1, a, b), self.G(d2, a, b)]
        if True in g:
            return True
        lits = [x for x in g if x is not False]
        if not lits:
            return False
        if len(lits) == 1:
            return lits[0]
        u = int(self.new(1)[0])
        self.add([-u] + lits)
        return u

    def _generalized(self, f: int):
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import connected_components

        nf, k = self.nf, self.k
        n = nf + k
        for d1, d2 in DIR_PAIRS:
            U = {(a, b): self._union(d1, d2, a, b) for a in range(n) for b in range(n) if a != b}
            # contract the fixed pieces' strongly connected parts (constant edges)
            const = np.zeros((max(nf, 1), max(nf, 1)), dtype=bool)
            for a in range(nf):
                for b in range(nf):
                    if a != b and U[(a, b)] is True:
                        const[a, b] = True
            ncomp, comp = connected_components(
                csr_matrix(const), directed=True, connection="strong"
            )
            groups = [list(np.flatnonzero(comp == c)) for c in range(ncomp)] if nf else []
            groups += [[nf + j] for j in range(k)]
            nodes = list(range(len(groups)))
            cache = {}

            def edge(i, j, groups=groups, U=U, cache=cache):
                if (i, j) not in cache:
                    lits = [U[(a, b)] for a in groups[i] for b in groups[j]]
                    if True in lits:
                        cache[(i, j)] = True
                    else:
                        lits = [x for x in lits if x is not False]
                        if not lits:
                            cache[(i, j)] = False
                        elif len(lits) == 1:
                            cache[(i, j)] = lits[0]
                        else:
                            u = int(self.new(1)[0])
                            self.add([-u] + lits)
                            cache[(i, j)] = u
                return cache[(i, j)]

            self._reach(edge, nodes, len(groups) - 1, nodes)
            # implied, for propagation: each new piece is held along d1 or d2
            for j in range(k):
                a = nf + j
                ors = [self.G(d, a, b) for d in (d1, d2) for b in range(n) if b != a]
                if True not in ors:
                    self.add([x for x in ors if x is not False])

    def _held(self, f: int):
        """Each new piece, alone, is blocked along all six directions (all but
        the key of the whole puzzle, when there are no fixed pieces):
        generalized interlocking lets a single piece slide along one
        direction, held by friction only, and the drop tests of `dissect sim`
        shake such pieces loose (docs/solver.md)."""
        n = self.nf + self.k
        for j in range(self.k):
            a = self.nf + j
            if a == 0:
                continue
            for d in range(6):
                ors = [self.G(d, a, b) for b in range(n) if b != a]
                if True not in ors:
                    self.add([x for x in ors if x is not False])


def _model_state(state: State, f: EndFormula, val: np.ndarray, inp_notice) -> State:
    child = state.copy()
    n0 = state.n
    tsel = [int(np.flatnonzero(val[f.t[j] - 1] > 0)[0]) for j in range(f.k)]
    for m in (0, 1):
        X = val[f.X[m] - 1] > 0
        g = child.lab[m]
        pts = f.vox[m]
        inpiece = X.any(1)
        g[tuple(pts[~inpiece].T)] = DELETED
        for j in range(f.k):
            g[tuple(pts[X[:, j]].T)] = n0 + 1 + j
        child.deleted_notice += float(inp_notice[m][tuple(pts[~inpiece].T)].sum())
    for j in range(f.k):
        if j < f.k - 1:
            dirs = tuple(int(np.flatnonzero(val[f.dirs[m][j] - 1] > 0)[0]) for m in (0, 1))
        else:
            dirs = (0, 0)
        child.pieces.append(PieceRecord(n0 + 1 + j, f.Ts[tsel[j]], dirs, (0, 0)))
    return child


def check_state(child: State, n_fixed: int) -> str:
    """Independent check of a finished state: pieces connected and congruent,
    the new pieces removable in order, both forms generalized interlocking."""
    n = child.n
    for rec in child.pieces[n_fixed:]:
        p0 = np.argwhere(child.lab[0] == rec.id)
        p1 = np.argwhere(child.lab[1] == rec.id)
        if len(p0) != len(p1) or not len(p0):
            return f"piece {rec.id} differs in size between the forms"
        if set(map(tuple, rec.T.fwd(p0).tolist())) != set(map(tuple, p1.tolist())):
            return f"piece {rec.id} is not congruent under its transform"
        if not is_connected(child.lab[0] == rec.id):
            return f"piece {rec.id} is not connected"
    for m in (0, 1):
        g = np.where(child.lab[m] > 0, child.lab[m], 0)
        if not gi_fast(blocking_graphs(g, n), range(1, n + 1)):
            return f"form {m} is not generalized interlocking"
        left = list(range(n_fixed + 1, n + 1))
        for rec in child.pieces[n_fixed:-1]:
            if not removable(g, rec.id, rec.dirs[m], left):
                return f"piece {rec.id} cannot leave form {m}"
            left.remove(rec.id)
    return ""


def finish(
    state: State,
    k: int,
    *,
    lo: int,
    hi: int,
    notice,
    budget: int,
    max_conflicts: int,
    improve_conflicts: int,
    deadline: float,
    transforms: int = 24,
    hold: bool = True,
) -> EndResult:
    """The last k pieces of `state` (see the module docstring). `budget`:
    noticeable deletions allowed, in quarters of N (NOTICE_STEPS). Raises
    EndTimeLimit when `deadline` (time.monotonic()) passes."""
    from pysat.card import ITotalizer
    from pysat.solvers import Solver

    if time.monotonic() > deadline:
        raise EndTimeLimit()
    R = (state.remain(0), state.remain(1))
    Ts = candidate_transforms(R[0], R[1], lo, limit=transforms)
    if not Ts:
        return EndResult(None, "no alignment overlaps a piece's worth of voxels")
    f = EndFormula(state.lab, state.n, k, lo, hi, Ts, notice, hold)
    # The clock is read between solver calls (pysat cannot interrupt
    # CaDiCaL). Large formulas run about 2000 conflicts/s (torus-cube, 4
    # pieces left), so they get shorter calls to keep --time-limit within
    # about a second; the split depends on the formula only, so results stay
    # the same on any machine (the small pairs' formulas, <= 63k clauses,
    # keep the full chunk).
    chunk = CHUNK_CONFLICTS if len(f.clauses) <= BIG_FORMULA else CHUNK_CONFLICTS // 5
    tot = None
    if f.cost_lits:  # rhs[b] is true when more than b quarters are deleted
        tot = ITotalizer(lits=f.cost_lits, ubound=min(budget + 1, len(f.cost_lits)), top_id=f.top)
    s = Solver(name=SOLVER, bootstrap_with=f.clauses)
    try:
        if tot is not None:
            s.append_formula(tot.cnf.clauses)

        def bound(b):
            if tot is None or b >= len(f.cost_lits):
                return []
            return [-tot.rhs[b]]

        def run(limit, cap):
            """solve under `limit` quarters within `cap` more conflicts:
            (True, model) / (False, None) when unsatisfiable / (None, None)."""
            nonlocal used, calls
            start = used
            while True:
                if time.monotonic() > deadline:
                    raise EndTimeLimit()
                s.conf_budget(chunk)
                res = s.solve_limited(assumptions=bound(limit))
                calls += 1
                used = spent_conflicts(s, calls, chunk)
                if res is not None:
                    return res, (np.array(s.get_model()[: f.top], dtype=np.int64) if res else None)
                if used - start >= cap:
                    return None, None

        def cost_of(val):
            return int(sum(int(val[x - 1] > 0) for x in f.cost_lits))

        used, calls = 0, 0
        res, best = run(budget, max_conflicts)
        best_cost = cost_of(best) if best is not None else None
        if best is not None:
            # fewer noticeable deletions: bisect the bound, each probe with
            # an equal share of the improvement budget (an undecided probe
            # counts as infeasible, so the result depends on conflicts only)
            lo_b, probe = 0, max(chunk, improve_conflicts // 6)
            end = used + improve_conflicts
            while lo_b < best_cost and used < end:
                mid = (lo_b + best_cost - 1) // 2
                ok, val = run(mid, min(probe, end - used))
                if ok:
                    best, best_cost = val, cost_of(val)
                else:
                    lo_b = mid + 1
        if best is None:
            return EndResult(
                None, "no puzzle with these alignments" if res is False else "conflict budget", used
            )
        child = _model_state(state, f, best, notice)
        why = check_state(child, state.n)
        if why:  # would be a bug in the encoding; never hand out such a puzzle
            raise AssertionError(f"exact end game returned an invalid puzzle: {why}")
        return EndResult(child, "", used, best_cost)
    finally:
        s.delete()
