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
