"""Exact search for an interlocking dissection of one voxel shape (SAT).

`dissect interlock` cuts one shape into m pieces. The greedy construction
tree (design.search) builds pieces one at a time and never revisits a cut;
when piece sizes must be equal (within one voxel) or every intermediate
assembly must interlock (recursive interlocking), it rarely gets there. This
module states the whole problem as one Boolean formula and hands it to a SAT
solver (CaDiCaL 1.9.5 through python-sat): a model of the formula is a
puzzle, and an unsatisfiable formula proves that no puzzle exists.

Pieces are numbered in disassembly order: piece 1 leaves first, piece m stays
(the puzzle format's order). Every puzzle that `dissect verify` accepts has
such an order, so fixing it loses nothing. Variables, for voxel v of the
shape and piece i (0-based below, ids are i + 1):

- x[v, i]: v belongs to piece i (exactly one i per voxel);
- y[v, i]: v belongs to a piece <= i (order encoding of the label);
- dir[i, d]: piece i (i < m - 1) leaves along direction d (exactly one);
- e[axis, a, b]: some voxel of piece a has its +axis neighbour in piece b
  (only "e implies such a voxel pair" is needed: every constraint below asks
  for blocking to exist, never for it to be absent), so the blocking graphs
  of dissect.core.blocking are G[+axis][a, b] = e[axis, a, b] and
  G[-axis][a, b] = e[axis, b, a];
- connectivity: each piece is a tree rooted at its lowest-numbered voxel,
  every other voxel having a face neighbour in the same piece one step
  closer to the root (distances in order encoding, at most size - 1);
- sizes: cardinality constraints (sequential counters) per piece.

Constraints:
- removal: a voxel of piece i leaving along d has only voxels of pieces <= i
  on its ray along d (pieces removed earlier, or piece i itself);
- generalized interlocking (paper section 4): for each of the 15 direction
  pairs the union G[d1] | G[d2] is strongly connected. Because
  reverse(G[d1] | G[d2]) = G[-d1] | G[-d2] and the 15 pairs are closed under
  negation, "every piece is reachable from piece m" in each union suffices;
  reachability is encoded in layers (a piece reached within k + 1 steps was
  reached within k steps or has a reached predecessor), m - 1 layers;
- recursive interlocking (Song et al. 2012): every intermediate assembly
  [i, ..., m] with three or more pieces is interlocking with key i (the test
  of dissect.core.blocking.interlocking_key: the only sets of its pieces that can
  move are {i} and all the others). By induction along the order this needs
  no reachability: for every d, piece i + 1 is blocked by piece i or a piece
  after i + 1, and the pieces after i + 1 together are blocked by piece i or
  i + 1 (see _recursive). Piece 1, the key of the whole puzzle, is blocked
  along every direction but its removal direction, so the puzzle is also
  generalized interlocking and passes `dissect verify`.

Connectivity is also checked on every model and any gap is closed by a cut
(the encoding is complete, so this is a safety net that costs nothing).

Determinism: the solver runs in chunks of a fixed number of conflicts and the
clock is read only between chunks, so a time limit decides whether a puzzle
is found, never which one. The seed numbers the voxels (a permutation drawn
by a numpy Generator), which changes the solver's path, so seeds give
different puzzles.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from dissect.core.blocking import (
    DIR_PAIRS,
    blocking_graphs,
    interlocking_key,
    is_generalized_interlocking,
)
from dissect.core.grid import DIR_VECTORS, FACE6
from dissect.core.progress import Progress

from ..sat import CHUNK_CONFLICTS, SOLVER, ClauseBuilder, spent_conflicts

PORTFOLIO = {"generalized": 1, "recursive": 1}


class ExactTimeLimit(Exception):
    """The time limit ran out before the solver decided the formula."""

    def __init__(self, stats: "ExactStats"):
        super().__init__("time limit")
        self.stats = stats


class ExactBudget(ExactTimeLimit):
    """The conflict budget ran out before the solver decided the formula."""


class Infeasible(Exception):
    """The formula is unsatisfiable: no puzzle with these requirements exists."""

    def __init__(self, stats: "ExactStats"):
        super().__init__("no such puzzle exists")
        self.stats = stats


@dataclass
class ExactStats:
    variables: int = 0
    clauses: int = 0
    conflicts: int = 0
    solver_calls: int = 0
    models: int = 0  # satisfying assignments examined (1 unless cuts were needed)
    cuts: int = 0  # connectivity cuts added (the encoding should make this 0)
    portfolio: int = 1  # solvers taking turns
    winner: int | None = None  # which of them found the puzzle
    seconds: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "solver": SOLVER,
            "variables": self.variables,
            "clauses": self.clauses,
            "conflicts": self.conflicts,
            "solver_calls": self.solver_calls,
            "models": self.models,
            "cuts": self.cuts,
            "portfolio": self.portfolio,
            "winner": self.winner,
            "seconds": {k: round(v, 3) for k, v in sorted(self.seconds.items())},
        }


class _Formula(ClauseBuilder):
    """Variables and clauses of one request; see the module docstring."""

    def __init__(
        self,
        occ: np.ndarray,
        m: int,
        lo: int,
        hi: int,
        model: str,
        first_dirs,
        order: np.ndarray | None = None,
    ):
        self.occ = occ
        self.vox = np.argwhere(occ)
        if order is not None:  # the seed's numbering of the voxels
            self.vox = self.vox[order]
        self.N = len(self.vox)
        self.idx = np.full(occ.shape, -1, dtype=np.int64)
        self.idx[tuple(self.vox.T)] = np.arange(self.N)
        self.m, self.lo, self.hi, self.model = m, lo, hi, model
        self.top = 0
        self.clauses: list[list[int]] = []
        self.nbrs = self._neighbours()
        self.x = self.new(self.N * m).reshape(self.N, m)
        self._partition()
        self._removal(first_dirs)
        self._connectivity()
        self._adjacency()
        self._sizes()
        self._blockers()
        if model == "recursive":
            self._recursive()
        else:
            self._generalized()

    # -- helpers
    def G(self, d: int, a: int, b: int) -> int:
        """Literal of G[d][a, b]: piece b blocks piece a along d."""
        ax = d // 2
        return int(self.e[ax, a, b] if d % 2 == 0 else self.e[ax, b, a])

    # -- constraints
    def _partition(self):
        m, x = self.m, self.x
        for v in range(self.N):
            self.add(x[v])
            for a in range(m):
                for b in range(a + 1, m):
                    self.add([-x[v, a], -x[v, b]])
        # y[v, i] <-> y[v, i-1] or x[v, i]
        self.y = self.new(self.N * (m - 1)).reshape(self.N, m - 1)
        y = self.y
        for v in range(self.N):
            for i in range(m - 1):
                self.add([-y[v, i], x[v, i]] + ([y[v, i - 1]] if i else []))
                self.add([-x[v, i], y[v, i]])
                if i:
                    self.add([-y[v, i - 1], y[v, i]])

    def _removal(self, first_dirs):
        m = self.m
        self.dir = self.new((m - 1) * 6).reshape(m - 1, 6)
        for i in range(m - 1):
            self.add(self.dir[i])
            for a in range(6):
                for b in range(a + 1, 6):
                    self.add([-self.dir[i, a], -self.dir[i, b]])
        # symmetry of the shape: piece 1's direction up to a rotation of the
        # shape, piece 2's up to a rotation that keeps piece 1's
        for d in range(6):
            if d not in first_dirs:
                self.add([-self.dir[0, d]])
        if m >= 3:
            for d, seconds in first_dirs.items():
                self.add([-self.dir[0, d]] + [self.dir[1, d2] for d2 in seconds])
        dims = np.array(self.occ.shape)
        for v in range(self.N):
            for d in range(6):
                k = np.arange(1, int(dims.max()) + 1)[:, None]
                ray = self.vox[v] + k * DIR_VECTORS[d]
                ray = ray[np.all((ray >= 0) & (ray < dims), axis=1)]
                ahead = self.idx[tuple(ray.T)]
                for u in ahead[ahead >= 0]:
                    for i in range(m - 1):
                        self.add([-self.x[v, i], -self.dir[i, d], self.y[u, i]])

    def _blockers(self):
        """Implied by removal, stated for propagation: a piece leaving along d
        is not blocked along d by a piece that leaves after it."""
        for a in range(self.m - 1):
            for d in range(6):
                for b in range(a + 1, self.m):
                    self.add([-self.dir[a, d], -self.G(d, a, b)])

    def _adjacency(self):
        m, x = self.m, self.x
        dims = np.array(self.occ.shape)
        self.e = np.zeros((3, m, m), dtype=np.int64)
        for ax in range(3):
            q = self.vox.copy()
            q[:, ax] += 1
            ok = q[:, ax] < dims[ax]
            w = np.full(self.N, -1)
            w[ok] = self.idx[tuple(q[ok].T)]
            pairs = [(v, int(w[v])) for v in range(self.N) if w[v] >= 0]
            for a in range(m):
                for b in range(m):
                    if a == b:
                        continue
                    e = self.new(1)[0]
                    self.e[ax, a, b] = e
                    z = self.new(len(pairs))
                    for zz, (v, u) in zip(z, pairs):
                        self.add([-zz, x[v, a]])
                        self.add([-zz, x[u, b]])
                    self.add([-e] + z.tolist())

    def _blocked_except(self, a: int, others: list[int], pairs) -> None:
        """Piece a is blocked by `others` along at least one direction of each pair."""
        for d1, d2 in pairs:
            self.add([self.G(d, a, b) for d in (d1, d2) for b in others])

    def _generalized(self):
        m = self.m
        nodes = list(range(m))
        for d1, d2 in DIR_PAIRS:
            union = {}

            def edge(i, j, d1=d1, d2=d2, union=union):
                if (i, j) not in union:
                    u = self.new(1)[0]
                    self.add([-u, self.G(d1, i, j), self.G(d2, i, j)])
                    union[(i, j)] = u
                return int(union[(i, j)])

            self._reach(edge, nodes, m - 1, nodes)
        # implied (every piece is held along five directions), stated for propagation
        for a in nodes:
            self._blocked_except(a, [b for b in nodes if b != a], DIR_PAIRS)

    def _recursive(self):
        """Recursive interlocking, stage by stage (see the module docstring).

        Assume the assembly [i+1 .. m] is interlocking with key i+1. A set S
        closed in G[d] over [i .. m] minus the key i is closed over [i+1 .. m],
        so it is empty, {i+1}, the rest R = [i+2 .. m], or all of them. With
        K = i and N = i+1, [i .. m] is interlocking with key i exactly when
        none of {N}, {R}, {K, N}, {K, R} is closed in any G[d]; as
        G[-d] = G[d] reversed, {K, N} closed in G[d] is {R} closed in G[-d]
        and {K, R} is {N}, so for every d: N is blocked by K or R, and R is
        blocked by K or N. By induction from [m-2, m-1, m] (any sub-assembly
        of two pieces qualifies) this is the whole condition: 12 clauses a
        stage instead of reachability."""
        m = self.m
        if m < 3:
            self._generalized()
            return
        for st in range(m - 2):
            K, N, R = st, st + 1, list(range(st + 2, m))
            for d in range(6):
                self.add([self.G(d, N, b) for b in [K] + R])
                self.add([self.G(d, a, b) for a in R for b in (K, N)])
        # the puzzle's key moves along its removal direction only, so the
        # puzzle is also generalized interlocking (later keys as Song et al.)
        self._blocked_except(0, list(range(1, m)), DIR_PAIRS)


def shape_symmetries(occ: np.ndarray) -> list[np.ndarray]:
    """The proper axis rotations that map the (cropped) shape onto itself."""
    from dissect.core.grid import ROTATIONS

    pts = np.argwhere(occ)
    key = set(map(tuple, (pts - pts.min(0)).tolist()))
    out = []
    for R in ROTATIONS:
        q = pts @ R.T
        q = q - q.min(0)
        if set(map(tuple, q.tolist())) == key:
            out.append(R)
    return out


_PREFER = (4, 0, 2, 5, 1, 3)  # +z first: on a cube the key lifts out upwards


def _orbit_representatives(group: list[np.ndarray]) -> list[int]:
    from dissect.core.grid import rotate_direction

    seen, out = set(), []
    for d in _PREFER:
        if d not in seen:
            seen |= {rotate_direction(R, d) for R in group}
            out.append(d)
    return sorted(out)


def first_directions(occ: np.ndarray) -> dict[int, list[int]]:
    """Removal directions pieces 1 and 2 may take, up to the shape's symmetry:
    {d1: [d2, ...]} with d1 one direction per orbit of the six under the
    rotations that preserve the shape, and d2 one per orbit under those of
    them that also fix d1. Any puzzle can be rotated into one of these."""
    from dissect.core.grid import rotate_direction

    syms = shape_symmetries(occ)
    out = {}
    for d1 in _orbit_representatives(syms):
        stab = [R for R in syms if rotate_direction(R, d1) == d1]
        out[d1] = _orbit_representatives(stab)
    return out


def _disconnected_cuts(f: _Formula, lab: np.ndarray) -> list[list[int]]:
    """Cuts for pieces that are not face-connected: a piece holding voxel v of
    component C and a voxel w outside C also holds a neighbour of C."""
    cuts = []
    for i in range(f.m):
        comp, n = ndimage.label(lab == i + 1, FACE6)
        if n <= 1:
            continue
        for c in range(1, n + 1):
            C = set(f.idx[comp == c].tolist())
            rim = sorted({u for v in C for u in f.nbrs[v] if u not in C})
            v0 = min(C)
            for w in f.idx[(lab == i + 1) & (comp != c)].tolist():
                cuts.append([-int(f.x[v0, i]), -int(f.x[w, i])] + [int(f.x[u, i]) for u in rim])
    return cuts


def check_labels(lab: np.ndarray, dirs: list[int], m: int, model: str) -> str:
    """Independent check of a model's puzzle (empty string when it is fine)."""
    from dissect.core.blocking import removable

    nodes = list(range(1, m + 1))
    G = blocking_graphs(lab, m)
    if not is_generalized_interlocking(G, nodes):
        return "not generalized interlocking"
    left = list(nodes)
    for i, d in enumerate(dirs):
        if not removable(lab, i + 1, d, left):
            return f"piece {i + 1} is blocked along its direction"
        if model == "recursive" and len(left) >= 3 and interlocking_key(G, left) != i + 1:
            return f"the assembly of pieces {left[0]}..{m} is not interlocking with key {i + 1}"
        left.remove(i + 1)
    return ""


def solve(
    occ: np.ndarray,
    m: int,
    lo: int,
    hi: int,
    model: str = "generalized",
    seed: int = 0,
    time_limit: float = 600.0,
    progress: Progress | None = None,
    portfolio: int | None = None,
    max_conflicts: int | None = None,
) -> tuple[np.ndarray, list[int], ExactStats]:
    """Cut `occ` (bool grid, +z up) into m face-connected pieces of lo..hi
    voxels, generalized or recursive interlocking, disassembled in id order.

    Returns (labels int32 grid with ids 1..m, removal direction index of
    pieces 1..m-1, stats). Raises ExactTimeLimit after `time_limit` seconds,
    Infeasible when no such puzzle exists, ExactBudget after about
    `max_conflicts` conflicts (a deterministic limit). `progress(None, m,
    "exact search: N conflicts")` is called between solver chunks.

    `portfolio` solvers (default PORTFOLIO[model]), each on the formula
    with its own seeded voxel numbering, take turns of CHUNK_CONFLICTS
    conflicts; the first to decide wins. Run times of one numbering are
    heavy-tailed, so a few in turn beat one alone (docs/interlock.md)."""
    try:
        from pysat.solvers import Solver
    except ModuleNotFoundError:
        from dissect.core.errors import RunFailure

        raise RunFailure(
            "the exact search needs python-sat (pip install python-sat), or use `method` tree"
        )

    stats = ExactStats()
    t0 = time.perf_counter()
    P = max(1, portfolio or PORTFOLIO.get(model, 1))
    stats.portfolio = P
    seqs = np.random.SeedSequence(seed).spawn(P) if P > 1 else [np.random.SeedSequence(seed)]
    first = first_directions(occ)
    formulas, solvers = [], []
    try:
        for ss in seqs:
            order = np.random.default_rng(ss).permutation(int(occ.sum()))
            f = _Formula(occ, m, lo, hi, model, first, order)
            formulas.append(f)
            solvers.append(Solver(name=SOLVER, bootstrap_with=f.clauses))
        stats.variables, stats.clauses = formulas[0].top, len(formulas[0].clauses)
        stats.seconds["encode"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        conflicts = [0] * P
        turn = 0
        while True:
            if time.perf_counter() - t0 > time_limit:
                stats.seconds["solve"] = time.perf_counter() - t1
                raise ExactTimeLimit(stats)
            j = turn % P
            turn += 1
            f, s = formulas[j], solvers[j]
            s.conf_budget(CHUNK_CONFLICTS)
            res = s.solve_limited()
            stats.solver_calls += 1
            conflicts[j] = spent_conflicts(s, turn // P + 1)
            stats.conflicts = sum(conflicts)
            if progress:
                progress(None, m, f"exact search: {stats.conflicts} conflicts")
            if res is None:
                if max_conflicts is not None and stats.conflicts >= max_conflicts:
                    stats.seconds["solve"] = time.perf_counter() - t1
                    raise ExactBudget(stats)
                continue
            if res is False:
                stats.seconds["solve"] = time.perf_counter() - t1
                raise Infeasible(stats)
            stats.models += 1
            val = np.array(s.get_model()[: f.top], dtype=np.int64)
            xs = val[f.x - 1] > 0
            lab = np.zeros(occ.shape, dtype=np.int32)
            lab[tuple(f.vox.T)] = xs.argmax(1) + 1
            cuts = _disconnected_cuts(f, lab)
            if cuts:
                stats.cuts += len(cuts)
                for c in cuts:
                    s.add_clause(c)
                continue
            dirs = [int(np.flatnonzero(val[f.dir[i] - 1] > 0)[0]) for i in range(m - 1)]
            stats.seconds["solve"] = time.perf_counter() - t1
            stats.winner = j
            why = check_labels(lab, dirs, m, model)
            if why:  # would be a bug in the encoding; never hand out such a puzzle
                raise AssertionError(f"exact search returned an invalid puzzle: {why}")
            return lab, dirs, stats
    finally:
        for s in solvers:
            s.delete()
