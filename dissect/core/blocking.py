"""Directional blocking graphs and the interlocking tests (paper section 4).

For a labelled grid (0 empty, pieces 1..m) and direction d, G_d has an edge
a -> b when some voxel of piece a has its d-neighbour in piece b: b blocks a
from translating along d. A set S of pieces can translate along d relative to
the rest iff no edge of G_d leaves S (S is closed under successors).

Generalized interlocking (section 4): every nonempty proper subset can move
along at most one direction. Exactly: for each of the 15 pairs d1 != d2, the
union G_d1 | G_d2 is strongly connected (a closed proper subset of that union
would move along both d1 and d2). Graphs are dense boolean matrices indexed by
piece id (row/column 0 unused): puzzles have tens of pieces.
"""

from itertools import combinations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from .grid import DIR_NAMES, ahead

DIR_PAIRS = list(combinations(range(6), 2))  # the 15 pairs


def blocking_graphs(labels: np.ndarray, n: int | None = None) -> np.ndarray:
    """(6, n+1, n+1) bool: G[d, a, b] iff a voxel of a has its d-neighbour in b."""
    labels = np.asarray(labels)
    if n is None:
        n = int(labels.max()) if labels.size else 0
    G = np.zeros((6, n + 1, n + 1), dtype=bool)
    for ax in range(3):
        a, b = face_pairs(labels, ax)
        G[2 * ax, a, b] = True  # a's +axis neighbour is b
        G[2 * ax + 1, b, a] = True  # b's -axis neighbour is a
    return G


def face_pairs(labels: np.ndarray, ax: int) -> tuple[np.ndarray, np.ndarray]:
    """(a, b), one entry per face normal to axis `ax` between two different
    pieces: a voxel of piece a[i] has its +ax neighbour in piece b[i]."""
    labels = np.asarray(labels)
    lo = [slice(None)] * 3
    hi = [slice(None)] * 3
    lo[ax], hi[ax] = slice(None, -1), slice(1, None)
    a = labels[tuple(lo)].ravel()
    b = labels[tuple(hi)].ravel()
    m = (a > 0) & (b > 0) & (a != b)
    return a[m], b[m]


def _scc(adj: np.ndarray):
    return connected_components(csr_matrix(adj), directed=True, connection="strong")


def sink_components(adj: np.ndarray, nodes: list[int]) -> list[list[int]]:
    """Strongly connected components of adj[nodes][:, nodes] with no edge
    leaving them: each is a set of pieces free to move along the graph's
    directions. Sorted by (size, smallest id)."""
    sub = adj[np.ix_(nodes, nodes)]
    ncomp, comp = _scc(sub)
    has_out = np.zeros(ncomp, dtype=bool)
    src, dst = np.nonzero(sub)
    cross = comp[src] != comp[dst]
    has_out[comp[src[cross]]] = True
    out = []
    for c in range(ncomp):
        if not has_out[c]:
            out.append(sorted(int(nodes[i]) for i in np.flatnonzero(comp == c)))
    out.sort(key=lambda s: (len(s), s[0]))
    return out


def is_strongly_connected(adj: np.ndarray, nodes: list[int]) -> bool:
    if len(nodes) <= 1:
        return True
    return _scc(adj[np.ix_(nodes, nodes)])[0] == 1


def gi_violations(G: np.ndarray, nodes: list[int], pairs=None) -> list[dict]:
    """Direction pairs whose union graph is not strongly connected, each with
    the free subsets (sink components); `free_subset` is the smallest one,
    chosen as shared/tools/verify_puzzle.py chooses it. `pairs`: the direction
    pairs tested (default the 15; a planar puzzle's 6: dissect.core.planar)."""
    out = []
    for d1, d2 in DIR_PAIRS if pairs is None else pairs:
        adj = G[d1] | G[d2]
        if not is_strongly_connected(adj, nodes):
            sinks = sink_components(adj, nodes)
            out.append(
                {
                    "directions": [DIR_NAMES[d1], DIR_NAMES[d2]],
                    "free_subset": sinks[0],
                    "free_subsets": sinks,
                }
            )
    return out


def is_generalized_interlocking(G: np.ndarray, nodes: list[int]) -> bool:
    return all(is_strongly_connected(G[d1] | G[d2], nodes) for d1, d2 in DIR_PAIRS)


def free_directions(G: np.ndarray, nodes: list[int], dirs=range(6)) -> dict[int, list[str]]:
    """Per piece, the directions (of `dirs`) along which no other piece blocks it."""
    sub = G[:, nodes][:, :, nodes]
    out = {}
    for i, p in enumerate(nodes):
        out[int(p)] = [DIR_NAMES[d] for d in dirs if not sub[d, i].any()]
    return out


def reachability(adj: np.ndarray) -> np.ndarray:
    """Boolean transitive-reflexive closure by repeated squaring."""
    R = adj.astype(bool) | np.eye(len(adj), dtype=bool)
    while True:
        R2 = R | ((R.astype(np.int32) @ R.astype(np.int32)) > 0)
        if np.array_equal(R2, R):
            return R
        R = R2


def interlocking_key(G: np.ndarray, nodes: list[int], dirs=range(6)) -> int | None:
    """The key of a conventional (single-key) interlocking assembly, or None.

    Conventional interlocking: the only mobile subsets are the key and its
    complement. A closed set of G_d containing a non-key piece v contains
    reach_d(v), so the test is exact: for every d and every v != key,
    reach_d(v) covers all pieces but the key, and the key is free along some d.
    Defined for three or more pieces; `dirs`: the directions pieces move along."""
    if len(nodes) < 3:
        return None
    sub = G[:, nodes][:, :, nodes]
    reach = {d: reachability(sub[d]) for d in dirs}
    idx = np.arange(len(nodes))
    for k in range(len(nodes)):
        others = idx != k
        ok = all(reach[d][np.ix_(others, others)].all() for d in dirs)
        if ok and any(not sub[d, k][others].any() for d in dirs):
            return int(nodes[k])
    return None


def removable(labels: np.ndarray, pid: int, d: int, present) -> bool:
    """Can piece pid translate along d to infinity without touching the
    pieces in `present` (other than itself)?"""
    others = np.isin(labels, [p for p in present if p != pid])
    return not ahead(others, d)[labels == pid].any()


def greedy_disassembly(
    labels: np.ndarray, nodes: list[int], dirs=range(6)
) -> list[tuple[int, str]] | None:
    """A single-piece-to-infinity removal order along `dirs`, or None. Removing a
    piece never blocks another, so trying pieces greedily finds an order iff one exists."""
    left = list(nodes)
    order = []
    while len(left) > 1:
        for pid in left:
            d = next((d for d in dirs if removable(labels, pid, d, left)), None)
            if d is not None:
                order.append((pid, DIR_NAMES[d]))
                left.remove(pid)
                break
        else:
            return None
    return order


def _closure_all(adj: np.ndarray) -> np.ndarray:
    """Batched reflexive-transitive closure of (B, n, n) boolean matrices."""
    n = adj.shape[-1]
    R = adj | np.eye(n, dtype=bool)[None]
    for _ in range(max(1, int(np.ceil(np.log2(max(n, 2)))) + 1)):
        Ri = R.astype(np.float32)
        R2 = (Ri @ Ri) > 0
        if np.array_equal(R2, R):
            break
        R = R2
    return R


_PAIR_A = np.array([a for a, _ in DIR_PAIRS])
_PAIR_B = np.array([b for _, b in DIR_PAIRS])


def gi_fast(G: np.ndarray, nodes, pairs=None) -> bool:
    """Same answer as is_generalized_interlocking, for small graphs: all 15
    union graphs' closures at once with batched matrix products (the solver
    calls this thousands of times; scipy's per-call overhead dominates there).
    `pairs`: the direction pairs tested when not the 15 (a planar puzzle's 6)."""
    nodes = np.asarray(list(nodes))
    if len(nodes) <= 1:
        return True
    sub = G[:, nodes][:, :, nodes]
    pa, pb = (
        (_PAIR_A, _PAIR_B)
        if pairs is None
        else (np.array([a for a, _ in pairs]), np.array([b for _, b in pairs]))
    )
    U = sub[pa] | sub[pb]
    return bool(_closure_all(U).all())
