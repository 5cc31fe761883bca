"""The SAT toolkit shared by the exact searches (interlock.exact, design.endgame):
clause building, face-neighbour lists, the solver's name and its conflict counts."""

from __future__ import annotations

import numpy as np

from dissect.core.grid import DIR_VECTORS

SOLVER = "cadical195"
CHUNK_CONFLICTS = 5000  # conflicts per solver call between clock readings
# CaDiCaL's `--sat` configuration (its config.cpp: stable mode only, less
# elimination and subsumption effort), for formulas expected to have a model:
# the planned design's first puzzle, sofa-chair seed 0, in 4235 conflicts and
# 17 s against 36753 and 46 s with the defaults (docs/solver.md, "The first
# puzzle's solver")
SAT_CONFIG = {"stabilizeonly": 1, "elimreleff": 10, "subsumereleff": 60}


def sat_solver(clauses):
    """A CaDiCaL solver (pysat) in the SAT_CONFIG configuration, holding `clauses`."""
    from pysat.solvers import Solver

    s = Solver(name=SOLVER)
    s.solver.configure(SAT_CONFIG)
    s.append_formula(clauses)
    return s


def face_neighbours(vox: np.ndarray, idx: np.ndarray) -> list[list[int]]:
    """Face neighbours of each voxel vox[v], as indices into vox; idx is the
    grid of those indices (-1 elsewhere)."""
    out = []
    dims = np.array(idx.shape)
    for p in vox:
        q = p + DIR_VECTORS
        ok = np.all((q >= 0) & (q < dims), axis=1)
        j = idx[tuple(q[ok].T)]
        out.append(sorted(int(u) for u in j if u >= 0))
    return out


class ClauseBuilder:
    """Variable numbering and the encodings shared by the exact searches (`dissect.solver.interlock.exact` and
    `dissect.solver.design.endgame`). Subclasses set, for the shape being cut:
    N voxels, m pieces, x[v, i] literals (N, m), nbrs (face neighbours per
    voxel index), lo/hi piece sizes."""

    top = 0
    clauses: list

    def new(self, n: int) -> np.ndarray:
        out = np.arange(self.top + 1, self.top + 1 + n, dtype=np.int64)
        self.top += n
        return out

    def add(self, clause) -> None:
        self.clauses.append([int(v) for v in clause])

    def _neighbours(self) -> list[list[int]]:
        return face_neighbours(self.vox, self.idx)

    def _connectivity(self):
        """Each piece a tree rooted at its lowest-numbered voxel (see module doc)."""
        N, m, x = self.N, self.m, self.x
        K = max(2, self.hi)  # distances 0 .. K-1
        # le[v, k]: dist(v) <= k for k = 0 .. K-2 (dist <= K-1 always holds)
        le = self.new(N * (K - 1)).reshape(N, K - 1)
        for v in range(N):
            for k in range(K - 2):
                self.add([-le[v, k], le[v, k + 1]])
        # before[v, i]: some voxel u < v lies in piece i (prefix OR)
        before = self.new(N * m).reshape(N, m)
        for i in range(m):
            self.add([-before[0, i]])
            for v in range(1, N):
                self.add([-before[v, i], before[v - 1, i], x[v - 1, i]])
                self.add([-before[v - 1, i], before[v, i]])
                self.add([-x[v - 1, i], before[v, i]])
        # a root (distance 0) is the first voxel of its piece; every piece has one
        for i in range(m):
            roots = self.new(N)
            for v in range(N):
                self.add([-le[v, 0], -x[v, i], -before[v, i]])
                self.add([-roots[v], le[v, 0]])
                self.add([-roots[v], x[v, i]])
            self.add(roots)
        # any other voxel has a parent: a neighbour in its piece, one step closer
        for v in range(N):
            parents = []
            for u in self.nbrs[v]:
                p = self.new(1)[0]
                parents.append(p)
                for i in range(m):
                    self.add([-p, -x[v, i], x[u, i]])
                self.add([-p, -le[v, 0]])
                for k in range(1, K - 1):
                    self.add([-p, -le[v, k], le[u, k - 1]])
                self.add([-p, le[u, K - 2]])
            self.add([le[v, 0]] + parents)

    def _sizes(self):
        from pysat.card import CardEnc, EncType  # imported by solve() first

        for i in range(self.m):
            lits = [int(v) for v in self.x[:, i]]
            for enc, bound in ((CardEnc.atleast, self.lo), (CardEnc.atmost, self.hi)):
                cnf = enc(lits, bound=bound, top_id=self.top, encoding=EncType.seqcounter)
                self.top = max(self.top, cnf.nv)
                self.clauses.extend(cnf.clauses)

    def _reach(self, edge, nodes: list[int], root: int, need: list[int]) -> None:
        """Every node of `need` is reachable from `root` through `nodes` along
        edge(i, j), a literal or a constant True/False (layered encoding,
        len(nodes) - 1 layers)."""
        prev = {
            j: (True if j == root else False) for j in nodes
        }  # True/False constants or a literal
        for _ in range(len(nodes) - 1):
            cur = {}
            for j in nodes:
                if prev[j] is True:
                    cur[j] = True
                    continue
                lit = self.new(1)[0]
                ors = [] if prev[j] is False else [prev[j]]
                reached = False
                for i in nodes:
                    if i == j or prev[i] is False:
                        continue
                    e = edge(i, j)
                    if e is False:
                        continue
                    if prev[i] is True:
                        if e is True:
                            reached = True
                            break
                        ors.append(e)
                    elif e is True:
                        ors.append(prev[i])
                    else:
                        w = self.new(1)[0]
                        self.add([-w, prev[i]])
                        self.add([-w, e])
                        ors.append(w)
                if reached:
                    cur[j] = True
                    continue
                self.add([-lit] + ors)
                cur[j] = lit
            prev = cur
        for j in need:
            if prev[j] is False:  # no path can reach it: the formula is unsatisfiable
                self.add([])
            elif prev[j] is not True:
                self.add([prev[j]])


def spent_conflicts(s, calls: int, chunk: int = CHUNK_CONFLICTS) -> int:
    """Conflicts solver `s` has spent so far; for solvers without statistics, the
    upper bound `calls` x `chunk`."""
    try:
        return int(s.accum_stats().get("conflicts", 0))
    except NotImplementedError:  # solvers without statistics: an upper bound
        return calls * chunk


def unary_count(
    lits: list[tuple[int, int]], cap: int, top: int, up: bool, down: bool, guard: int = 0
):
    """A totalizer (Bailleux and Boufkhad 2003) of weighted literals (literal,
    weight >= 1), its outputs cut at `cap`: out[k - 1] for "the true weights
    sum to at least k", k = 1 .. min(cap, total weight). `up`: a sum forces its
    outputs (as pysat's ITotalizer, for "at most" bounds); `down`: an output
    forces its sum (for "at least" bounds). A literal of weight w is a leaf of
    w outputs, all itself. With `guard`, every clause also holds -guard (off
    while guard is false). Returns (out, clauses, the last variable used);
    O(total weight * cap) clauses."""
    blocks = []  # arrays of clauses of one length each

    def emit(*cols):
        n = len(cols[0])
        if n:
            head = [np.full(n, -guard)] if guard else []
            blocks.append(np.stack(head + [np.broadcast_to(c, (n,)) for c in cols], axis=1))

    def merge(a, b):
        nonlocal top
        p, q = len(a), len(b)
        n = min(p + q, cap)
        o = np.arange(top + 1, top + 1 + n, dtype=np.int64)
        top += n
        i, j = np.meshgrid(np.arange(p + 1), np.arange(q + 1), indexing="ij")
        i, j = i.ravel(), j.ravel()
        k = i + j
        if up:  # a >= i and b >= j: o >= i + j
            s = (k >= 1) & (k <= n)
            for ci, cj in ((True, True), (True, False), (False, True)):
                t = s & ((i > 0) == ci) & ((j > 0) == cj)
                cols = ([-a[i[t] - 1]] if ci else []) + ([-b[j[t] - 1]] if cj else [])
                emit(*cols, o[k[t] - 1])
        if down:  # o >= i + j + 1: a > i or b > j
            s = k + 1 <= n
            for ci, cj in ((True, True), (True, False), (False, True)):
                t = s & ((i < p) == ci) & ((j < q) == cj)
                cols = ([a[i[t]]] if ci else []) + ([b[j[t]]] if cj else [])
                emit(-o[k[t]], *cols)
        return o

    def build(lo, hi):
        if hi - lo == 1:
            return np.full(min(lits[lo][1], cap), lits[lo][0], dtype=np.int64)
        mid = (lo + hi) // 2
        return merge(build(lo, mid), build(mid, hi))

    out = build(0, len(lits))[:cap].tolist() if lits else []
    clauses = [c for blk in blocks for c in blk.tolist()]
    return out, clauses, top


def change_bound(
    gains: list[tuple[int, int]],
    losses: list[tuple[int, int]],
    delta: int,
    cap: int,
    act: int,
    top: int,
) -> tuple[list[list[int]], int]:
    """Clauses, switched on by literal `act`, for "the weight of the true
    `gains` minus that of the true `losses` is at most `delta`, with at most
    `cap` of gains" ((literal, weight) pairs). The planned design's
    improvement step bounds the change of its deletion cost this way: gains are
    the deletions a step may add (voxels its free pieces hold), losses those it
    may undo (deleted voxels its free pieces can take); the rest of the cost is
    fixed by the step's assumptions. Two totalizers of at most cap + 1
    outputs, O((weight of gains and losses) * cap) clauses, where one
    totalizer over the whole cost with an unbounded right-hand side (what it
    replaces) had 30 million clauses on duck-teapot. Every clause carries -act,
    so once `act` is made false for good the solver drops them all as
    satisfied. Returns (clauses, the last variable used)."""
    t = max(cap, delta, 0)
    g, out, top = unary_count(gains, t + 1, top, up=True, down=False, guard=act)
    lo, cl, top = unary_count(losses, max(t - delta, 0), top, up=False, down=True, guard=act)
    out += cl
    for i in range(0, min(t, len(g)) + 1):  # i gains need i - delta losses
        k = i - delta
        if k <= 0:
            continue
        c = [-g[i - 1]] if i else []
        out.append([-act] + c + ([lo[k - 1]] if k <= len(lo) else []))
    if len(g) > t:
        out.append([-act, -g[t]])
    return out, top
