"""The planned design (our method, `method="plan"`, the default of `dissect design`).

The paper builds a piece at a time and fails a few pieces from the end (docs/solver.md).
Here the whole puzzle is one Boolean formula for a SAT solver (CaDiCaL through
python-sat), placed by a global plan (design.plan: seed pairs in common chunks):

- piece j has a seed pair (s0 in model 0, s1 in model 1) and may hold the voxels
  within BFS distance r of s0 in model 0 (x0[v, j]) and of s1 in model 1 (x1[w, j]);
  with three or more models (forms) a seed sk and voxels xk[w, j] in each model k,
  and the rotation and congruence below between model 0 and each model k;
- it takes one of `rotations` rotations R about its seed pair (the plan's chunk
  rotation first), T(p) = R (p - s0) + s1, and then x0[v, j] <-> x1[T(v), j]: the
  two copies of every piece are congruent (section 4's dissection);
- every voxel of model 0 other than the seed is in piece j only with a neighbour in
  piece j that is closer to s0: each piece is face-connected (and so its image);
  lo..hi voxels (the paper's [0.6 M, 1.4 M]);
- a voxel of either model is in at most one piece, else it is deleted; deleted
  noticeable voxels (N(v), section 5.1, counted in quarters; a voxel of the
  layer a 3D form stands on as FOOT_WEIGHT fully noticeable ones) are the cost;
- per form, its own removal order and directions (puzzle.json lets the forms come
  apart differently): a piece leaving along d has no voxel of a later piece on its
  rays; one piece stays;
- generalized interlocking (section 4) of both forms: for each of the 15 direction
  pairs the union of the blocking graphs is strongly connected (reachability from
  piece 1 in every pair; the pair with both directions reversed gives the way back);
- per 3D form whose reachable lowest layer allows it, its stance (solver.stance):
  along each of 16 horizontal directions some kept voxel of the lowest layer reaches
  far enough beyond the centre of mass that the table's sideways shake does not tip
  it. These clauses hang on one literal per form, which the first search assumes for
  1/STANCE_SHARE of its conflicts (dropped when refuted or when they run out) and every
  improvement step assumes while the puzzle stands: a wish with a way back.

A model is a puzzle; `solve` finds one within a conflict budget, then improves it
by large-neighbourhood steps: one piece and the pieces touching it (in either form)
are re-solved with every other piece fixed (solver assumptions) under a tighter
bound on the cost. Budgets are conflicts and steps, so a seed gives the same puzzle
on any machine; the clock only stops the run (a valid puzzle found before the
deadline is still returned, then marked in the report).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from dissect.core.grid import DIR_VECTORS, FACE6, ROTATIONS
from dissect.core.progress import SearchProgress
from dissect.solver.sat import CHUNK_CONFLICTS, ClauseBuilder, change_bound, sat_solver

from .plan import SeedPair
from .state import DELETED, EMPTY, Inputs, PieceRecord, State, Transform, gather

NOTICE_STEPS = 4  # N(v) in quarters: a fully noticeable voxel weighs 4
# The automatic ball radius grows with the piece size M but stops here: a ball of
# radius 6 holds 377 voxels inside a solid, over 3 times the largest piece (1.4 M)
# up to M = 85, and a wider one only grows the formula, so the first puzzle comes
# later and fewer improvement steps fit (duck-teapot, M = 85: 8.4 million clauses
# at radius 8 and no first puzzle in 600 s; bowl-bottle seed 1: 2.3 million at 7,
# 1.8 at 6, first puzzle 143 s -> 77 s; docs/solver.md, "The ball radius").
BALL_RADIUS_MAX = 6
# A deleted voxel of the layer a form stands on (its lowest, +z up) costs this many
# fully noticeable voxels, however little of it shows: deleting it narrows the
# footprint, and a form whose centre of mass passes its footprint's edge under
# 0.25 g sideways fails the static table shakes whatever the cut (docs/solver.md,
# "The footprint").
FOOT_WEIGHT = 4
# A voxel that no piece's ball reaches is deleted whatever the solver does; the
# piece whose seed is nearest to it gets a ball up to this much wider (voxels).
# The plan's seeds sit in the parts the shapes have in common, and a chair's or
# a stool's feet were out of every ball: the chair fell over on what was left
# (docs/solver.md, "Reach").
REACH_EXTRA = 2


def ball(occ: np.ndarray, seed, radius: int) -> np.ndarray:
    """BFS (face) distance from `seed` within `occ`, up to `radius`; -1 elsewhere."""
    dist = np.full(occ.shape, -1, dtype=np.int64)
    if not occ[tuple(seed)]:
        return dist
    dist[tuple(seed)] = 0
    front = np.array([seed], dtype=np.int64)
    dims = np.array(occ.shape)
    for k in range(1, radius + 1):
        q = (front[:, None, :] + DIR_VECTORS[None]).reshape(-1, 3)
        q = np.unique(q[np.all((q >= 0) & (q < dims), axis=1)], axis=0)
        q = q[occ[tuple(q.T)] & (dist[tuple(q.T)] < 0)]
        if not len(q):
            break
        dist[tuple(q.T)] = k
        front = q
    return dist


def seed_rotations(
    pair: SeedPair,
    d0: np.ndarray,
    d1: np.ndarray,
    count: int,
    k: int = 1,
    pool: np.ndarray = ROTATIONS,
) -> list[Transform]:
    """Rotations (of `pool`) about the seed pair: the plan's own first, then the
    others by how many voxels of the model-0 ball land in the model-k ball (d1:
    its distances)."""
    s0, s1 = np.asarray(pair.voxel0), np.asarray(pair.voxels[k])
    inside = np.argwhere(d0 >= 0)
    ranked = []
    for r, R in enumerate(pool):
        T = Transform(R.astype(np.int64), (s1 - R @ s0).astype(np.int64))
        hits = int(gather(d1 >= 0, T.fwd(inside), False).sum())
        ranked.append((not np.array_equal(R, pair.to(k).rot), -hits, r, T))
    ranked.sort(key=lambda c: c[:3])
    return [c[3] for c in ranked[:count]]


def reach_radii(occ, pairs: list[SeedPair], radius: int, extra: int) -> list[int]:
    """Each piece's ball radius (voxels): `radius`, or wider, up to radius + extra,
    for the piece whose seed is nearest (BFS within the form) to a voxel that no
    piece's ball of `radius` reaches in some form; such a voxel would be deleted
    whatever the solver does (a chair's feet, a stool's: the plan's seeds sit in
    the parts the shapes have in common)."""
    radii = [radius] * len(pairs)
    far = np.iinfo(np.int64).max
    for f, g in enumerate(occ):
        g = np.asarray(g, bool)
        d = np.stack([ball(g, p.voxels[f], radius + extra) for p in pairs])
        d = np.where(d >= 0, d, far)
        near = d.min(0)
        for pos in np.argwhere(g & (near > radius) & (near < far)):
            at = (slice(None),) + tuple(pos)
            j = int(np.argmin(d[at]))
            radii[j] = max(radii[j], int(near[tuple(pos)]))
    return radii


class PlanFormula(ClauseBuilder):
    """The formula of the module docstring; `planar` (dissect.core.planar): one voxel
    thick, +-x +-y only, their 6 pairs, 8 rotations (no static climb: it judges standing forms)."""

    def __init__(self, occ, notice, pairs: list[SeedPair], radius, rotations, lo, hi, planar=False):
        from dissect.core import planar as plane

        self.dirs, self.pairs = plane.directions(planar), plane.pairs(planar)
        self.pool = plane.rotations(planar)
        self.top = 0
        self.clauses = []
        self.occ = tuple(np.asarray(o, bool) for o in occ)
        self.n = n = len(self.occ)  # forms
        self.m = m = len(pairs)
        self.lo, self.hi = lo, hi
        self.vox, self.idx = [], []
        for g in self.occ:
            vox = np.argwhere(g)
            idx = np.full(g.shape, -1, dtype=np.int64)
            idx[tuple(vox.T)] = np.arange(len(vox))
            self.vox.append(vox)
            self.idx.append(idx)
        # lit[f][j]: {voxel index: literal}; cand[f][v]: [(piece, literal)]
        self.lit = [[{} for _ in range(m)] for _ in range(n)]
        self.cand = [[[] for _ in range(len(v))] for v in self.vox]
        self.options: list[list[list[Transform]]] = []  # [piece][model k - 1]: its rotations
        self.tvars: list[list[np.ndarray]] = []
        self.radii = reach_radii(self.occ, pairs, radius, REACH_EXTRA)
        for j, pair in enumerate(pairs):
            self._piece(j, pair, self.radii[j], rotations)
        self.cost: list[int] = []
        # (deletion literal, its weight in cost, [(piece, literal)] that can take the voxel)
        self.deletions: list[tuple[int, int, tuple[tuple[int, int], ...]]] = []
        self.D: list = [None] * n  # per form: direction literals (m, 7), set by _order
        self.B: list = [None] * n  # per form: "a leaves before b" literals (m, m)
        self.planar = planar
        for f in range(n):
            self._exclusive(f, notice[f])
        # per form: (activation literal, [literals of a kept foot, per direction]) or None
        self.stance = [None if planar else self._stance(f) for f in range(n)]
        for f in range(n):
            self._order(f)
            self._removal(f)
            self._interlocking(f)

    # -- pieces
    def _piece(self, j: int, pair: SeedPair, radius: int, rotations: int):
        d = [ball(self.occ[f], s, radius) for f, s in enumerate(pair.voxels[: self.n])]
        pts = [np.argwhere(d[f] >= 0) for f in range(self.n)]
        for f in range(self.n):
            ids = self.idx[f][tuple(pts[f].T)]
            lits = self.new(len(ids))
            for v, lit in zip(ids.tolist(), lits.tolist()):
                self.lit[f][j][v] = lit
                self.cand[f][v].append((j, lit))
        self.options.append([])
        self.tvars.append([])
        for k in range(1, self.n):  # model 0 and model k: one rotation, congruent copies
            Ts = seed_rotations(pair, d[0], d[k], rotations, k, self.pool)
            tv = self.new(len(Ts))
            self.add(tv)
            for a in range(len(tv)):
                for b in range(a + 1, len(tv)):
                    self.add([-tv[a], -tv[b]])
            for c, T in enumerate(Ts):  # x0[v] <-> xk[T v] under rotation c
                for f, g, mapped in ((0, k, T.fwd(pts[0])), (k, 0, T.inv(pts[k]))):
                    other = self.lit[g][j]
                    there = gather(self.idx[g], mapped, -1)
                    for v, w in zip(self.idx[f][tuple(pts[f].T)].tolist(), there.tolist()):
                        lw = other.get(w) if w >= 0 else None
                        self.add([-tv[c], -self.lit[f][j][v]] + ([lw] if lw else []))
            self.options[j].append(Ts)
            self.tvars[j].append(tv)
        # connected: the seed, and every other voxel has a neighbour closer to it
        own = self.lit[0][j]
        s = int(self.idx[0][tuple(pair.voxel0)])
        self.add([own[s]])
        dims = np.array(self.occ[0].shape)
        for p in pts[0]:
            v = int(self.idx[0][tuple(p)])
            if v == s:
                continue
            q = p + DIR_VECTORS
            q = q[np.all((q >= 0) & (q < dims), axis=1)]
            closer = q[(d[0][tuple(q.T)] >= 0) & (d[0][tuple(q.T)] < d[0][tuple(p)])]
            self.add([-own[v]] + [own[int(self.idx[0][tuple(u)])] for u in closer])
        self._size(list(own.values()))

    def _size(self, lits: list[int]):
        from pysat.card import CardEnc, EncType

        for enc, bound in ((CardEnc.atleast, self.lo), (CardEnc.atmost, self.hi)):
            if enc is CardEnc.atmost and bound >= len(lits):
                continue
            cnf = enc(lits, bound=bound, top_id=self.top, encoding=EncType.seqcounter)
            self.top = max(self.top, cnf.nv)
            self.clauses.extend(cnf.clauses)

    def _exclusive(self, f: int, notice: np.ndarray):
        nt = notice[tuple(self.vox[f].T)]
        w = np.rint(nt * NOTICE_STEPS).astype(int)
        w[(nt > 0) & (w == 0)] = 1
        if not self.planar:  # the layer the form stands on (+z up)
            z = self.vox[f][:, 2]
            w[z == z.min()] = NOTICE_STEPS * FOOT_WEIGHT
        for v, c in enumerate(self.cand[f]):
            lits = [lit for _, lit in c]
            for a in range(len(lits)):
                for b in range(a + 1, len(lits)):
                    self.add([-lits[a], -lits[b]])
            if w[v] == 0:
                continue
            if not lits:  # no piece can reach it: deleted whatever happens, costs nothing to choose
                continue
            dl = int(self.new(1)[0])  # dl <-> v in no piece
            self.add([dl] + lits)
            for lit in lits:
                self.add([-dl, -lit])
            self.cost += [dl] * int(w[v])
            self.deletions.append((dl, int(w[v]), tuple(c)))

    def _stance(self, f: int):
        """Form f's stance clauses (the module docstring), switched on by a new
        literal; None when even every reachable voxel of its lowest layer kept
        would not give the stance (the T-rex on its two feet)."""
        from dissect.solver.stance import sideways_g, support_sets

        sets = support_sets(self.occ[f], sideways_g())
        rows = []
        for feet in sets:
            ids = self.idx[f][tuple(feet.T)].tolist() if len(feet) else []
            lits = [lit for v in ids for _, lit in self.cand[f][v]]
            if not lits:
                return None
            rows.append(lits)
        act = int(self.new(1)[0])
        for lits in rows:
            self.add([-act] + lits)
        return act, rows

    def stands(self, val: np.ndarray) -> list[int]:
        """The activation literals of the forms that stand in model `val`."""
        return [st[0] for st in self.stance if st and all(any(val[x] for x in r) for r in st[1])]

    # -- disassembly per form
    def _order(self, f: int):
        m = self.m
        D = self.new(m * 7).reshape(m, 7)  # a direction, or column 6: the piece that stays
        for j in range(m):
            self.add(D[j])
            for d in set(range(6)) - set(self.dirs):  # a planar piece never leaves along z
                self.add([-D[j, d]])
            for a in range(7):
                for b in range(a + 1, 7):
                    self.add([-D[j, a], -D[j, b]])
        stays = D[:, 6].tolist()
        self.add(stays)
        for a in range(m):
            for b in range(a + 1, m):
                self.add([-stays[a], -stays[b]])
        B = np.zeros((m, m), dtype=np.int64)  # B[a, b]: a leaves before b
        for a in range(m):
            for b in range(a + 1, m):
                B[a, b] = self.new(1)[0]
                B[b, a] = -B[a, b]
        for a in range(m):
            for b in range(m):
                if a == b:
                    continue
                self.add([-stays[a], B[b, a]])
                for c in range(m):
                    if c != a and c != b:
                        self.add([-B[a, b], -B[b, c], B[a, c]])
        self.D[f], self.B[f] = D, B

    def _removal(self, f: int):
        """A voxel of piece j leaving along d before piece j2 has no voxel of j2 on its ray."""
        cand, idx, vox, D, B = self.cand[f], self.idx[f], self.vox[f], self.D[f], self.B[f]
        dims = np.array(idx.shape)
        steps = np.arange(1, int(dims.max()) + 1)[:, None]
        for v in range(len(vox)):
            if not cand[v]:
                continue
            for d in self.dirs:
                ray = vox[v] + steps * DIR_VECTORS[d]
                ray = ray[np.all((ray >= 0) & (ray < dims), axis=1)]
                ahead = idx[tuple(ray.T)]
                for u in ahead[ahead >= 0].tolist():
                    for j2, l2 in cand[u]:
                        for j, lit in cand[v]:
                            if j != j2:
                                self.add([-lit, -D[j, d], -l2, -B[j, j2]])

    # -- generalized interlocking per form
    def _interlocking(self, f: int):
        m, cand, idx, vox = self.m, self.cand[f], self.idx[f], self.vox[f]
        dims = np.array(idx.shape)
        E = [{} for _ in range(3)]  # E[axis][(a, b)]: a voxel of a has its +axis neighbour in b
        for ax in range(3):
            q = vox.copy()
            q[:, ax] += 1
            ok = q[:, ax] < dims[ax]
            up = np.full(len(vox), -1)
            up[ok] = idx[tuple(q[ok].T)]
            contacts: dict = {}
            for v in np.flatnonzero(up >= 0).tolist():
                for a, la in cand[v]:
                    for b, lb in cand[up[v]]:
                        if a != b:
                            z = int(self.new(1)[0])
                            self.add([-z, la])
                            self.add([-z, lb])
                            contacts.setdefault((a, b), []).append(z)
            for key, zs in contacts.items():
                e = int(self.new(1)[0])
                self.add([-e] + zs)
                E[ax][key] = e

        def blocked(d, a, b):  # b blocks a along d
            key = (a, b) if d % 2 == 0 else (b, a)
            return E[d // 2].get(key, False)

        for d1, d2 in self.pairs:
            U = {}
            for a in range(m):
                for b in range(m):
                    lits = [x for x in (blocked(d1, a, b), blocked(d2, a, b)) if a != b and x]
                    if len(lits) == 1:
                        U[(a, b)] = lits[0]
                    elif lits:
                        u = int(self.new(1)[0])
                        self.add([-u] + lits)
                        U[(a, b)] = u
            for a in range(m):  # implied: every piece is held along d1 or d2
                self.add([U[(a, b)] for b in range(m) if (a, b) in U])
            self._reach(lambda i, j, U=U: U.get((i, j), False), list(range(m)), 0, list(range(m)))

    # -- reading a model
    def piece_literals(self, j: int) -> list[int]:
        return [lit for f in range(self.n) for lit in self.lit[f][j].values()]

    def decode(self, val: np.ndarray) -> State:
        """The state of model `val` (val[l] True for a true literal l)."""
        labs = []
        for f in range(self.n):
            g = np.where(self.occ[f], DELETED, EMPTY).astype(np.int16)
            for j in range(self.m):
                on = [v for v, lit in self.lit[f][j].items() if val[lit]]
                g[tuple(self.vox[f][on].T)] = j + 1
            labs.append(g)
        dirs = [
            [int(np.flatnonzero(val[self.D[f][j]])[0]) for j in range(self.m)]
            for f in range(self.n)
        ]
        orders = []
        for f in range(self.n):
            B = self.B[f]

            def before(a, b, B=B):
                return bool(val[B[a, b]]) if B[a, b] > 0 else not val[-B[a, b]]

            seq = sorted(
                range(self.m), key=lambda a: sum(before(b, a) for b in range(self.m) if b != a)
            )
            orders.append([(j + 1, dirs[f][j]) for j in seq[:-1]])
        pieces = []
        for j in range(self.m):
            Ts = [
                o[int(np.flatnonzero(val[tv])[0])] for o, tv in zip(self.options[j], self.tvars[j])
            ]
            way = tuple(dirs[f][j] % 6 for f in range(self.n))
            pieces.append(PieceRecord(j + 1, Ts[0], way, more=tuple(Ts[1:])))
        return State(labs, pieces, orders=tuple(orders))


@dataclass
class SolveStats:
    variables: int = 0
    clauses: int = 0
    build_s: float = 0.0
    first_s: float = 0.0
    improve_s: float = 0.0
    conflicts: int = 0
    first_cost: int | None = None
    cost: int | None = None
    steps: int = 0
    improved: int = 0
    stopped_by_deadline: bool = False
    outcome: str = ""
    judged: int = 0  # candidates judged by the static check
    steadiness: dict = field(default_factory=dict)  # first and final Judgement, trajectory
    trajectory: list = field(default_factory=list)  # (step, cost) after each improvement
    # per form, the first search's stance wish: "kept" (the first puzzle has
    # it), "refuted" (no puzzle has), "budget" (its conflicts ran out first),
    # "unreachable" (no voxels for it within reach, or a 2D form)
    stance: list = field(default_factory=list)
    stance_conflicts: int = 0  # conflicts when the wish was kept or dropped
    standing: list = field(default_factory=list)  # forms whose final puzzle has the stance

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class PlanProgress:
    """What the planned design passes its `progress(depth, info)` callback: a note on
    its phase and the work so far over every plan tried (solver conflicts and
    improvement steps, the deterministic budgets: `work_steps` counts them as the
    seed portfolio does)."""

    note: str
    conflicts: int
    steps: int

    def __str__(self) -> str:
        return self.note


# the first search wishes for the forms' stance for this fraction (1/STANCE_SHARE)
# of its conflict budget, then goes on without it (docs/solver.md, "Stance")
STANCE_SHARE = 16
# An improvement step may add this many cost units (quarters of a fully
# noticeable voxel) of deletions beyond its net allowance, if it undoes more:
# the bound on the step's change of cost (solver.sat.change_bound) takes about
# (weight of its gains and losses) x (allowance + TRADE) clauses
# (docs/solver.md, "The improvement step's bound")
TRADE = 64
CONFLICTS_PER_STEP = 100  # a search step of the portfolio's "first" rule (design.portfolio)


def work_steps(conflicts: int, steps: int) -> int:
    """The planned design's work in search steps: conflicts // 100 + improvement steps."""
    return int(conflicts) // CONFLICTS_PER_STEP + int(steps)


class Deadline(Exception):
    """The run's time limit passed before a first puzzle was found."""


def solve(
    f: PlanFormula,
    *,
    first_conflicts: int,
    lns_steps: int,
    lns_pieces: int,
    lns_conflicts: int,
    patience: int,
    rng: np.random.Generator,
    deadline: float,
    stats: SolveStats,
    progress: Callable[[int, str], None] | None = None,
    steady: Steadiness | None = None,
) -> State | None:
    """A first model within `first_conflicts`, then up to `lns_steps` improvement
    steps, stopping after `patience` steps without a gain (see the module
    docstring). None when the formula is unsatisfiable or the budget ran out;
    raises Deadline when the clock stops the first search. progress(depth, note),
    when given, follows the work (`stats` is up to date): after each chunk of the
    first search (depth 0), then after each improvement step (depth f.m).

    With `steady` (a Steadiness: judge(state) -> steadiness.Judgement and
    weak(state, k) -> piece ids, and the holes a step may add), the steps climb
    the static check first: while a form is not steady, every other step
    re-solves the pieces around its weakest group, allowed `slack` more
    noticeable deletions, and is kept when the check's deficit falls (or stays
    and the holes shrink). When no step has been kept for `patience` steps
    (where the climb used to stop), the steps turn to the holes, with a
    patience of their own: a step with fewer deletions is kept even if an
    unsteady form's deficit rises. Either way a steady form is never traded
    for fewer holes."""
    s = sat_solver(f.clauses)
    try:
        # prefer voxels in pieces: first models then delete little
        s.set_phases([lit for j in range(f.m) for lit in f.piece_literals(j)])
        t0 = time.perf_counter()
        val = None
        # the stance of the forms that can have it: wished for, with a way back
        wish = [st[0] for st in f.stance if st]
        form_of = {st[0]: k for k, st in enumerate(f.stance) if st}
        stats.stance = ["unreachable" if st is None else "wished" for st in f.stance]
        while stats.conflicts < first_conflicts:
            if time.monotonic() > deadline:
                raise Deadline()
            if wish and stats.conflicts >= first_conflicts // STANCE_SHARE:
                for a in wish:
                    stats.stance[form_of[a]] = "budget"
                wish = []
                stats.stance_conflicts = stats.conflicts
            s.conf_budget(CHUNK_CONFLICTS)
            res = s.solve_limited(assumptions=wish)
            stats.conflicts = int(s.accum_stats().get("conflicts", 0))
            if progress and res is None:
                progress(0, f"solving, {stats.conflicts} conflicts")
            if res is False:
                core = set(s.get_core() or []) & set(wish)
                if not core:
                    stats.outcome = "unsatisfiable"
                    return None
                for a in core:  # no puzzle has these forms standing: go on without
                    stats.stance[form_of[a]] = "refuted"
                wish = [a for a in wish if a not in core]
                if not wish:
                    stats.stance_conflicts = stats.conflicts
                continue
            if res:
                val = _values(s.get_model(), f.top)
                for a in wish:
                    stats.stance[form_of[a]] = "kept"
                if wish:
                    stats.stance_conflicts = stats.conflicts
                break
        stats.first_s = time.perf_counter() - t0
        if val is None:
            stats.outcome = "conflict budget"
            return None
        cost = int(val[f.cost].sum()) if f.cost else 0
        stats.first_cost = stats.cost = cost
        state = f.decode(val)
        verdict = steady.judge(state) if steady else None
        if verdict is not None:
            stats.steadiness["first"] = verdict.to_dict()
        if progress:
            progress(
                f.m,
                f"first puzzle, deletion cost {cost / NOTICE_STEPS:.1f}" + _says(verdict),
            )
        t1 = time.perf_counter()
        top = f.top  # variables past the formula's: each step's bound
        last_gain = 0
        turned = False  # the climb has stalled: the steps work on the holes
        for step in range(lns_steps):
            unsteady = verdict is not None and verdict.deficit > 0
            # the climb stalls on pairs whose weak groups no neighbourhood
            # repairs (bunny-cube: 50 steps, none kept, 40 % of the boundary
            # lost); where the climb used to stop, the holes get their own patience
            if unsteady and not turned and step - last_gain >= patience:
                turned, last_gain = True, step
            climbing = unsteady and not turned
            if step - last_gain >= patience or not f.cost or (cost == 0 and not unsteady):
                break
            if time.monotonic() > deadline:
                stats.stopped_by_deadline = True
                break
            stats.steps = step + 1
            if climbing and step % 2 == 0:
                # around the group the fit holds worst, in the form that fails most
                k = int(np.argmax(verdict.failing))
                weak = steady.weak(state, k)
                centre = int(weak[int(rng.integers(len(weak)))]) - 1
                bound = cost + max(2, int(steady.slack * cost))
            else:
                centre, bound = _centre(state, f.m, rng), cost - 1
            free = _neighbourhood(state, centre, lns_pieces, rng)
            fixed = [
                lit if val[lit] else -lit
                for j in range(f.m)
                if j + 1 not in free
                for lit in f.piece_literals(j)
            ]
            # only the free pieces change the cost: they may delete voxels they
            # hold (gains) and take deleted ones (losses); bound the difference
            gains, losses = [], []
            for dl, w, can in f.deletions:
                if val[dl]:
                    if any(j + 1 in free for j, _ in can):
                        losses.append((-dl, w))
                elif any(j + 1 in free and val[lit] for j, lit in can):
                    gains.append((dl, w))
            delta = bound - cost
            top += 1
            act = top
            bound_clauses, top = change_bound(gains, losses, delta, max(delta, 0) + TRADE, act, top)
            s.append_formula(bound_clauses)
            s.conf_budget(lns_conflicts)
            # a form that stands keeps standing
            found = bound >= 0 and s.solve_limited(assumptions=fixed + [act] + f.stands(val))
            model = s.get_model() if found else None
            s.add_clause([-act])  # this step's bound, satisfied for good
            if found:
                v2 = _values(model, f.top)
                c2 = int(v2[f.cost].sum())
                s2 = f.decode(v2)
                better = c2 < cost
                if verdict is not None:
                    # None: the weakest fits rule it out
                    j2 = steady.judge(s2, verdict, climbing)
                    stats.judged += 1
                    better = (
                        j2 is not None
                        and j2.keeps(verdict)
                        and (
                            j2.deficit < verdict.deficit - 1e-9
                            or (
                                c2 < cost and (j2.deficit <= verdict.deficit + 1e-9 or not climbing)
                            )
                        )
                    )
                if better:
                    val, cost, state = v2, c2, s2
                    if verdict is not None:
                        verdict = j2
                        stats.steadiness.setdefault("trajectory", []).append(
                            (step + 1, round(verdict.deficit, 3), list(verdict.failing))
                        )
                    stats.improved += 1
                    last_gain = step + 1
                    stats.trajectory.append((step + 1, cost))
            if progress:
                stats.conflicts = int(s.accum_stats().get("conflicts", 0))
                progress(
                    f.m,
                    f"improving {step + 1}/{lns_steps}, deletion cost "
                    f"{cost / NOTICE_STEPS:.1f}" + _says(verdict),
                )
        stats.cost = cost
        stats.standing = [form_of[a] for a in f.stands(val)]
        if verdict is not None:
            stats.steadiness["final"] = verdict.to_dict()
        stats.conflicts = int(s.accum_stats().get("conflicts", 0))
        stats.improve_s = time.perf_counter() - t1
        stats.outcome = "puzzle"
        return state
    finally:
        s.delete()


def _says(verdict) -> str:
    """The progress note's words for a Judgement: loads failing, weakest fits."""
    if verdict is None:
        return ""
    fits = " / ".join("-" if g is None else f"{g:.1f}" for g in verdict.weakest_g)
    fails = " / ".join(str(n) for n in verdict.failing)
    return f", static loads failing {fails}, weakest fit {fits} g"


@dataclass
class Steadiness:
    """What the improvement steps judge candidates by (see `solve`)."""

    judge: object  # (State, reference Judgement | None, bounded) -> Judgement | None
    weak: object  # (State, form k) -> piece ids of its weakest group
    slack: float  # a steadiness step may add this share of the noticeable deletions


def _values(model, top: int) -> np.ndarray:
    val = np.zeros(top + 1, dtype=bool)
    m = np.asarray(model[:top], dtype=np.int64)
    val[np.abs(m)] = m > 0
    return val


def _centre(state: State, m: int, rng: np.random.Generator) -> int:
    """The piece (index) a step re-solves around: mostly one next to a deleted
    voxel of either form (where the cost is), sometimes any piece."""
    from scipy import ndimage

    if rng.random() < 0.3:
        return int(rng.integers(m))
    near = []
    for g in state.lab:
        holes = ndimage.binary_dilation(g == DELETED, FACE6)
        near += [int(x) for x in np.unique(g[holes]) if x > 0]
    if not near:
        return int(rng.integers(m))
    return sorted(set(near))[int(rng.integers(len(set(near))))] - 1


def _neighbourhood(state: State, j: int, k: int, rng: np.random.Generator) -> set[int]:
    """Piece j+1 and up to k-1 of the pieces within two voxels of it in either form (ids)."""
    from scipy import ndimage

    near = set()
    for g in state.lab:
        around = ndimage.binary_dilation(g == j + 1, FACE6, iterations=2)
        near |= {int(x) for x in np.unique(g[around]) if x > 0 and x != j + 1}
    others = sorted(near)
    rng.shuffle(others)
    return {j + 1, *others[: k - 1]}


def ball_radius(M: float) -> int:
    """The automatic ball radius (voxels) for pieces of M voxels: ceil(1.5 M^(1/3)) + 1,
    at most BALL_RADIUS_MAX."""
    return min(int(np.ceil(1.5 * M ** (1 / 3))) + 1, BALL_RADIUS_MAX)


def design(
    inp: Inputs, params, progress: SearchProgress | None = None, voxel_mm: float = 8.0
) -> tuple[State, dict]:
    """The planned design of `inp` (state.Inputs) under `params` (Params):
    up to `params.plan.plans` plans, each with new seeds and a ball one voxel
    wider, until one formula has a model. Returns the state and the report's
    `plan` section; raises state.TimeLimit / state.NoSolution (no partial).
    progress(depth, PlanProgress) follows the phases and the work. voxel_mm:
    the printed voxel edge, which the static check of the improvement steps
    needs (a fit holds a piece by area, against its volume)."""
    from dissect.core.planar import rotations
    from dissect.core.protocol import Protocol

    from . import steadiness
    from .plan import make_plan
    from .state import NoSolution, TimeLimit

    pp = params.plan
    steady = None
    if pp.steady and inp.planar:  # the fit's hold in the plane (design.planar_steady)
        from .planar_steady import steadiness as planar_steadiness

        steady = planar_steadiness(voxel_mm, pp.steady_slack)
    elif pp.steady:
        proto = Protocol()
        steady = Steadiness(
            judge=lambda state, ref=None, bounded=True: steadiness.judge(
                state, voxel_mm, proto, ref, bounded
            ),
            weak=lambda state, k: steadiness.weak_pieces(
                steadiness.labels_of(state, k), voxel_mm, proto
            ),
            slack=pp.steady_slack,
        )
    deadline = time.monotonic() + params.time_limit_s
    lo = int(np.ceil(params.tree.size_min_m * inp.M))
    hi = int(np.floor(params.tree.size_max_m * inp.M))
    radius = pp.ball_radius_voxels or ball_radius(inp.M)
    attempts = []
    spent = [0, 0]  # conflicts and improvement steps of the plans tried before

    def tell(depth, note, stats=None):
        if progress:
            c, k = (stats.conflicts, stats.steps) if stats is not None else (0, 0)
            progress(depth, PlanProgress(note, spent[0] + c, spent[1] + k))

    for attempt in range(pp.plans):
        t0 = time.perf_counter()
        rng = np.random.default_rng(np.random.SeedSequence(params.seed, spawn_key=(3, attempt)))
        plan = make_plan(
            inp.occ[0],
            inp.occ[1],
            inp.m,
            lo,
            rng,
            more=inp.occ[2:],
            rotations=rotations(inp.planar),
        )
        row = {
            "attempt": attempt + 1,
            "ball_radius_voxels": radius + attempt,
            "chunks": [c.size for c in plan.chunks],
            "pieces_per_chunk": plan.pieces_per_chunk,
            "leftover_voxels": list(plan.leftover),
            "plan_s": round(time.perf_counter() - t0, 3),
        }
        attempts.append(row)
        if len(plan.seeds) < inp.m:
            row["outcome"] = f"only {len(plan.seeds)} seed pairs"
            row["why"] = (
                f"the common chunks of the two shapes gave {len(plan.seeds)} seed pairs for "
                f"{inp.m} pieces"
            )
            continue
        tell(0, f"plan {attempt + 1}: {len(plan.chunks)} common chunks, building the formula")
        stats = SolveStats()
        t1 = time.perf_counter()
        r = radius + attempt
        f = PlanFormula(inp.occ, inp.notice, plan.seeds, r, pp.rotations, lo, hi, inp.planar)
        stats.variables, stats.clauses = f.top, len(f.clauses)
        row["widened_balls"] = sum(q > r for q in f.radii)
        row["unreachable_voxels"] = [sum(not c for c in cf) for cf in f.cand]
        stats.build_s = time.perf_counter() - t1
        tell(0, f"plan {attempt + 1}: solving ({stats.clauses} clauses)")
        try:
            state = solve(
                f,
                first_conflicts=pp.first_conflicts,
                lns_steps=pp.lns_steps,
                lns_pieces=pp.lns_pieces,
                lns_conflicts=pp.lns_conflicts,
                patience=pp.lns_patience,
                rng=np.random.default_rng(
                    np.random.SeedSequence(params.seed, spawn_key=(4, attempt))
                ),
                deadline=deadline,
                stats=stats,
                progress=lambda depth, note: tell(depth, f"plan {attempt + 1}: {note}", stats),
                steady=steady,
            )
        except Deadline:
            row.update(stats.to_dict(), outcome="time limit")
            row["why"] = (
                f"the time limit ran out in the first search, after {stats.conflicts} conflicts "
                f"of {pp.first_conflicts} ({stats.clauses} clauses)"
            )
            raise _failed(TimeLimit(None), attempts) from None
        row.update(
            {k: (round(v, 3) if isinstance(v, float) else v) for k, v in stats.to_dict().items()}
        )
        spent[0] += stats.conflicts
        spent[1] += stats.steps
        if state is not None:
            return state, {"attempts": attempts}
        row["why"] = {
            "unsatisfiable": f"no puzzle exists for this plan: the solver proved it after "
            f"{stats.conflicts} conflicts ({stats.clauses} clauses)",
            "conflict budget": f"no puzzle found within the budget of {pp.first_conflicts} "
            f"conflicts ({stats.clauses} clauses)",
        }.get(stats.outcome, stats.outcome)
        if time.monotonic() > deadline:
            raise _failed(TimeLimit(None), attempts)
    raise _failed(NoSolution(None), attempts)


def _failed(exc: Exception, attempts: list) -> Exception:
    """The search's exception carrying the report's `plan` section: every plan
    tried, its formula, conflicts and why it gave no puzzle (report.json)."""
    exc.plan = {"attempts": attempts}
    return exc


def failure_summary(plan: dict) -> str:
    """One line of why the plans gave no puzzle, for the error message."""
    rows = plan.get("attempts") or []
    parts = [f"plan {r['attempt']}: {r.get('why', r.get('outcome', '?'))}" for r in rows]
    return "; ".join(parts)
