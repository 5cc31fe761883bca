"""What a snug fit can hold: the weakest movable set of an assembled form.

Generalized interlocking (Tang et al. 2019, section 4) lets a piece, or a group
of pieces, move along one axial direction and counts on friction to keep it
there. A printed puzzle gets that friction from the pressure of a snug fit on
the faces a piece is clamped between (docs/sim.md, "The snug fit"): a face
shared by pieces a and b, normal to axis k, is *clamped* when a and b lie in
one strongly connected component of the axis-k blocking graph (neither can
back away from the face, whatever moves with it; the face groups of
`dissect.core.faces` carry the same flag).

A set S of pieces can slide along direction d when no piece of S is blocked
along d by a piece outside S (S is closed under the blocking graph G[d]). The
fit holds it with the clamped faces across its boundary that are parallel to
d; against its own mass that is a deceleration of

    mu * p * (clamped faces) * s^2 / (rho * (voxels of S) * s^3)

for friction mu, fit pressure p, voxel edge s and density rho (`hold_g`). The
weakest set per direction minimises clamped faces per voxel over every such S
that leaves the held piece (the largest one, the piece a hand holds) on the
other side: a ratio over closures, found exactly by Dinkelbach's method on a
minimum cut (the maximum-weight-closure construction), a few max-flows on a
graph of the pieces per direction.

This is the friction of the fit alone, not of weight and inertia, and it
ignores rotations; docs/solver.md ("Why planned puzzles are not steady")
measures how it predicts `dissect sim`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, maximum_flow

from .blocking import blocking_graphs, face_pairs
from .grid import DIR_NAMES

G_MM_S2 = 9806.65  # standard gravity, mm/s^2


@dataclass(frozen=True)
class WeakSet:
    """The weakest set that can slide along `direction` (a DIR_NAMES name):
    its pieces, their voxels and the clamped faces (voxel faces) that hold it."""

    direction: str
    pieces: tuple[int, ...]
    voxels: int
    clamped_faces: int

    @property
    def faces_per_voxel(self) -> float:
        return self.clamped_faces / self.voxels


def clamped_faces(labels: np.ndarray) -> dict[tuple[int, int, int], int]:
    """{(axis, a, b): faces} with a < b: the faces between pieces a and b
    normal to `axis` that the fit keeps pressed (module docstring)."""
    labels = np.asarray(labels)
    G = blocking_graphs(labels)
    out: dict[tuple[int, int, int], int] = {}
    for ax in range(3):
        comp = connected_components(csr_matrix(G[2 * ax]), directed=True, connection="strong")[1]
        a, b = face_pairs(labels, ax)
        keep = comp[a] == comp[b]
        pairs, counts = np.unique(
            np.stack([np.minimum(a, b), np.maximum(a, b)])[:, keep], axis=1, return_counts=True
        )
        for (x, y), c in zip(pairs.T.tolist(), counts.tolist()):
            out[(ax, x, y)] = int(c)
    return out


_INF = 1 << 30  # scipy's maximum_flow works in int32; every finite cut here is far below


def _source_side(cap: np.ndarray, s: int, t: int) -> np.ndarray:
    """(n,) bool: the nodes on the source side of a minimum s-t cut of the
    integer capacity matrix `cap` (the smallest such side: reachable from s in
    the residual graph)."""
    res = maximum_flow(csr_matrix(cap), s, t, method="dinic")
    flow = res.flow.toarray()
    residual = cap - flow
    seen = np.zeros(len(cap), dtype=bool)
    seen[s] = True
    stack = [s]
    while stack:
        i = stack.pop()
        for j in np.flatnonzero((residual[i] > 0) & ~seen):
            seen[j] = True
            stack.append(int(j))
    return seen


def weakest_sets(labels: np.ndarray, held: int | None = None) -> list[WeakSet]:
    """Per direction along which some set of pieces not holding `held` can
    slide, one with the fewest clamped faces per voxel; sorted weakest first. `held` defaults to the largest piece
    (most voxels, smallest id on ties), as in `dissect sim`."""
    labels = np.asarray(labels)
    ids = sorted(set(np.unique(labels).tolist()) - {0})
    if len(ids) < 2:
        return []
    voxels = np.bincount(labels.ravel(), minlength=max(ids) + 1)
    if held is None:
        held = max(ids, key=lambda i: (int(voxels[i]), -i))
    G = blocking_graphs(labels, max(ids))
    clamped = clamped_faces(labels)
    n = len(ids)
    pos = {p: i for i, p in enumerate(ids)}
    s, t = n, n + 1
    nvox = np.array([int(voxels[p]) for p in ids], dtype=np.int64)
    out = []
    for d, name in enumerate(DIR_NAMES):
        par = np.zeros((n, n), dtype=np.int64)  # clamped faces parallel to d
        for (ax, a, b), c in clamped.items():
            if ax != d // 2:
                par[pos[a], pos[b]] += c
                par[pos[b], pos[a]] += c
        closure = G[d][np.ix_(ids, ids)]  # a in S and b blocks a along d: b in S

        def cut(num: int, den: int) -> np.ndarray:
            # S minimises den * A(S) - num * N(S): s->i (num * n_i, paid when i
            # is left out), i<->j (den * faces across), i->j infinite for the
            # closure, held -> t infinite
            cap = np.zeros((n + 2, n + 2), dtype=np.int64)
            cap[s, :n] = num * nvox
            cap[:n, :n] = den * par
            cap[:n, :n][closure] = _INF
            cap[pos[held], t] = _INF
            np.fill_diagonal(cap, 0)
            return _source_side(cap, s, t)[:n]

        def size(S: np.ndarray) -> tuple[int, int]:  # clamped faces across S's cut, voxels of S
            return int(par[np.ix_(S, ~S)].sum()), int(nvox[S].sum())

        S = cut(3 * int(nvox.sum()) + 1, 1)  # a voxel outweighs every face: the largest closed set
        if not S.any():
            continue
        faces, vox = size(S)
        while True:
            better = cut(faces, vox)  # den * A - num * N < 0 means A / N < faces / vox
            if not better.any():
                break
            f2, v2 = size(better)
            if f2 * vox >= faces * v2:
                break
            S, faces, vox = better, f2, v2
        out.append(WeakSet(name, tuple(ids[i] for i in np.flatnonzero(S)), vox, faces))
    out.sort(key=lambda w: (w.faces_per_voxel, len(w.pieces), DIR_NAMES.index(w.direction)))
    return out


def hold_g(
    faces_per_voxel: float,
    voxel_mm: float,
    friction: float,
    fit_pressure_kpa: float,
    density_g_cm3: float,
) -> float:
    """The deceleration (in g) that mu * p * (clamped area) holds a set of
    `1 / faces_per_voxel` voxels against, for voxels of `voxel_mm` mm."""
    force_mn = (
        friction * fit_pressure_kpa * 1e-3 * faces_per_voxel * voxel_mm**2 * 1e3
    )  # kPa*mm^2 = mN
    mass_kg = density_g_cm3 * 1e-3 * voxel_mm**3 * 1e-3  # g/cm^3 * mm^3 -> kg
    return force_mn / (mass_kg * G_MM_S2)
