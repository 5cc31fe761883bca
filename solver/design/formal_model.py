"""The formal model of generalized interlocking (paper section 4.3).

Work in one model at a time, on the intermediate assembly
[P_1, ..., P_i, R_i]: G = blocking_graphs(labels) with R_i labelled `r`,
G[d, a, b] meaning b blocks a from moving along d. With d_j the extraction
direction of P_j and P_t (t < i) a neighbour of P_i chosen to help immobilize
it, P_i must satisfy

1. P_i is immobilized by P_t and R_i, movable only along d_i:
   for every d != d_i, R_i or P_t blocks P_i along d.
2. For each earlier P_j with d_j != d_i: if R_i blocks neither P_j nor P_t
   along d_i, then R_i blocks P_i along d_j. (Otherwise {P_i, P_t, P_j}
   could move along d_i and d_j.) We apply it to P_t itself as well
   ("if R_i does not block P_t along d_i, R_i blocks P_i along d_t"); the
   paper's basic model (4.2) states that case unconditionally and its worked
   example in 5.3 uses it.
3. For each neighbour P_j and each d' not in {d_i, d_j}: if R_i does not
   block P_j along d' while P_i does, then R_i blocks P_i along d'.

When no neighbour works, P_i may be immobilized by R_i alone: R_i blocks it
along all five directions other than d_i. The functions return the
*required* blocking directions of R_i on P_i; the missing ones are those R_i
does not block yet (section 5.3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ALL = frozenset(range(6))


@dataclass(frozen=True)
class Option:
    partner: int  # P_t, or 0 for "immobilized by R_i only"
    required: frozenset  # directions along which R_i must block P_i
    missing: frozenset  # required minus those already blocked


def r_blocks(G: np.ndarray, a: int, d: int, r: int) -> bool:
    return bool(G[d, a, r])


def requirement1(G, i: int, t: int, d_i: int, r: int) -> set[int]:
    """Directions R_i must block so that P_t and R_i leave P_i only d_i."""
    return {d for d in ALL - {d_i} if not G[d, i, t]}


def requirement2(G, i: int, t: int, dirs: dict[int, int], r: int) -> set[int]:
    d_i = dirs[i]
    need = set()
    t_held = r_blocks(G, t, d_i, r)
    for j, d_j in dirs.items():
        if j >= i or d_j == d_i:
            continue
        if not r_blocks(G, j, d_i, r) and not t_held:
            need.add(d_j)
    return need


def requirement3(G, i: int, dirs: dict[int, int], r: int, neighbours) -> set[int]:
    d_i = dirs[i]
    need = set()
    for j in neighbours:
        for d in ALL - {d_i, dirs[j]}:
            if not r_blocks(G, j, d, r) and G[d, j, i]:
                need.add(d)
    return need


def neighbours(G: np.ndarray, i: int, candidates) -> list[int]:
    return [j for j in candidates if G[:, i, j].any() or G[:, j, i].any()]


def options(G: np.ndarray, i: int, dirs: dict[int, int], r: int) -> list[Option]:
    """Every way to satisfy the model for P_i: one per neighbouring earlier
    piece as P_t, plus R_i alone; sorted by number of missing directions
    (partners before R-only on ties)."""
    d_i = dirs[i]
    have = frozenset(d for d in ALL if G[d, i, r])
    earlier = [j for j in dirs if j < i]
    nbrs = neighbours(G, i, earlier)
    req3 = requirement3(G, i, dirs, r, nbrs)
    out = []
    for t in nbrs:
        req = frozenset(requirement1(G, i, t, d_i, r) | requirement2(G, i, t, dirs, r) | req3)
        out.append(Option(t, req, req - have))
    req = frozenset(ALL - {d_i})
    out.append(Option(0, req, req - have))
    out.sort(key=lambda o: (len(o.missing), o.partner == 0, o.partner))
    return out


def best_option(G, i, dirs, r) -> Option:
    return options(G, i, dirs, r)[0]
