"""Section 5.1 metrics against hand computations on tiny grids."""

import numpy as np
import pytest

from dissect.core.grid import boundary
from dissect.solver.design.metrics import (
    accessibility,
    best_overlap,
    compactness,
    compatibility,
    seed_suitability,
    signed_distance,
)
from dissect.solver.design.state import Transform, column_cost, columns


def line(n=3):
    g = np.zeros((n, 1, 1), bool)
    g[:, 0, 0] = True
    return g


def test_accessibility_by_hand():
    # A_0 = neighbour counts [1, 2, 1]; A_j = A_{j-1} + 0.1^j * sum of neighbours' A_{j-1}
    A = accessibility(line(3))[:, 0, 0]
    a0 = np.array([1.0, 2.0, 1.0])
    a1 = a0 + 0.1 * np.array([2.0, 2.0, 2.0])  # ends see the middle, middle sees both ends
    a2 = a1 + 0.01 * np.array([a1[1], a1[0] + a1[2], a1[1]])
    a3 = a2 + 0.001 * np.array([a2[1], a2[0] + a2[2], a2[1]])
    assert np.allclose(A, a3)
    assert np.allclose(A, [1.224224, 2.226444, 1.224224])


def test_accessibility_zero_outside():
    g = np.zeros((3, 3, 3), bool)
    g[1, 1, 1] = True
    A = accessibility(g)
    assert A[1, 1, 1] == 0 and A.sum() == 0  # an isolated voxel has no neighbours


def test_compactness_by_hand():
    orig = np.ones((4, 1, 1), bool)
    R = orig.copy()
    R[0] = False  # voxel 0 was extracted
    C = compactness(R, orig, diag=10.0)[:, 0, 0]
    # v_b = voxels of R touching removed material = {1}; C = delta - distance to it
    assert C[1] == pytest.approx(10.0)
    assert C[3] == pytest.approx(10.0 - 2.0)
    assert C[0] == 0  # not in R
    # before any extraction {v_b} is empty: C = delta on the boundary
    C0 = compactness(orig, orig, diag=7.5)
    assert np.allclose(C0[orig], 7.5)


def test_signed_distance_and_compatibility():
    m = np.zeros((7, 7, 7), bool)
    m[1:6, 1:6, 1:6] = True
    sd = signed_distance(m)[:, 3, 3]
    # voxel centres: outside neighbour +0.5, boundary -0.5, then -1.5, -2.5 at the centre
    assert np.allclose(sd, [0.5, -0.5, -1.5, -2.5, -1.5, -0.5, 0.5])
    R = np.ones((4, 4, 4), bool)
    O0, O1 = compatibility(R, R, Transform(np.eye(3, dtype=np.int64), np.zeros(3, dtype=np.int64)))
    # identical shapes overlap fully: O = 1 / (1 + exp(SDF)) with SDF = -0.5 on the boundary
    assert O0[0, 0, 0] == pytest.approx(1 / (1 + np.exp(-0.5)))
    assert O0[1, 1, 1] == pytest.approx(1 / (1 + np.exp(-1.5)))
    assert np.allclose(O0, O1)


def test_best_overlap_finds_rotation():
    a = np.zeros((4, 2, 1), bool)
    a[:, 0, 0] = True
    a[0, 1, 0] = True  # an L of 5 voxels
    b = np.transpose(a, (1, 0, 2))[:, ::-1]  # the same L rotated in the plane
    T, cnt = best_overlap(a, b)
    assert cnt == 5
    assert round(np.linalg.det(T.rot)) == 1
    mapped = T.fwd(np.argwhere(a))
    assert b[tuple(mapped.T)].all()


def test_seed_suitability():
    R = np.ones((3, 3, 3), bool)
    O = np.full(R.shape, 0.5)
    A = accessibility(R)
    S = seed_suitability(R, O, A, gamma=3.0)
    b = boundary(R)
    assert np.allclose(S[b], 1.0 / (0.5 * A[b] ** 3))
    assert S[1, 1, 1] == 0  # interior voxels are not seeds
    corner, face = S[0, 0, 0], S[1, 1, 0]
    assert corner > face  # low accessibility first


def test_column_cost_by_hand():
    # model 0: a column of 2 above the start, model 1: a column of 3 (one more)
    r0 = np.zeros((1, 1, 4), bool)
    r0[0, 0, :2] = True
    r1 = np.zeros((1, 1, 4), bool)
    r1[0, 0, :3] = True
    T = Transform(np.eye(3, dtype=np.int64), np.zeros(3, dtype=np.int64))
    col = columns(r0, r1, T, np.array([[0, 0, 0]]), 4)  # d = +z
    assert col.take[0].sum() == 2 and col.del1[0].sum() == 1 and col.del0[0].sum() == 0
    ao0 = np.full(r0.shape, 2.0)
    ao1 = np.full(r1.shape, 3.0)
    n0 = np.zeros(r0.shape)
    n1 = np.full(r1.shape, 0.4)
    E = column_cost(col, ao0, ao1, n0, n1, omega=0.5)
    # sum A O over U^1 (2 voxels x 2) and U^2 (3 voxels x 3) + omega x 1 deleted x N(u2') = 0.4
    assert E[0] == pytest.approx(4 + 9 + 0.5 * 1 * 0.4)


def test_region_seeds_find_the_common_block_and_respect_deletions():
    """An L-shaped volume and the same volume turned 90 degrees about z: the
    alignment that maps one onto the other leaves a common region of all 10
    voxels, so its seeds map into R1 and take nothing noticeable."""
    from dissect.core.grid import ROTATIONS
    from dissect.solver.design.alignments import candidate_transforms
    from dissect.solver.design.coseeding import column_deletion, column_tables, region_seeds

    R0 = np.zeros((5, 5, 3), bool)
    R0[0:3, 0, 0:2] = True
    R0[0, 0:3, 0:2] = True  # 5 columns x 2 layers = 10 voxels
    rot = next(
        r
        for r in ROTATIONS
        if (r @ [1, 0, 0] == [0, 1, 0]).all() and (r @ [0, 0, 1] == [0, 0, 1]).all()
    )
    P1 = np.argwhere(R0) @ rot.T + [4, 1, 0]
    R1 = np.zeros((6, 6, 3), bool)
    R1[tuple(P1.T)] = True
    notice = (np.where(R0, 1.0, 0.0), np.where(R1, 1.0, 0.0))
    tab = column_tables((R0, R1), notice)
    Ts = candidate_transforms(R0, R1, lo=6)

    def overlap(T):
        q = T.fwd(np.argwhere(R0))
        ok = np.all((q >= 0) & (q < R1.shape), axis=1)
        return int(R1[tuple(q[ok].T)].sum())

    assert overlap(Ts[0]) == 10  # the L is symmetric: more than one rotation fits
    S0 = np.where(R0, 1.0, 0.0)
    seeds = region_seeds((R0, R1), tab, S0, cap=6, count=5, transforms=Ts)
    assert seeds
    for s in seeds:
        v0, v1 = s.voxels
        assert R0[tuple(v0)] and R1[tuple(v1)]
        assert (s.T.fwd(v0[None])[0] == v1).all()
        assert s.dirs[1] == s.T.dir_fwd(s.dirs[0])
        assert column_deletion(tab, s.T, s.dirs[0], v0[None])[0] == 0
    # a full alignment: along +z or -z the whole L comes out in one piece
    assert any(overlap(s.T) == 10 and s.dirs[0] in (4, 5) for s in seeds)
    # a room larger than the whole volume is never offered
    assert region_seeds((R0, R1), tab, S0, cap=11, count=5, transforms=Ts) == []


def test_coexpand_stays_inside_the_allowed_region():
    """Co-expansion from a seed in a 6x6x2 slab (identity transform, out
    along +z) grows to its target; restricted to one 3x6 half it stops at
    that half's 36 voxels - the region seeds' guarantee of no deletion."""
    from dissect.core.grid import ROTATIONS
    from dissect.solver.design.coexpanding import Build, coexpand

    R = np.zeros((6, 6, 2), bool)
    R[:, :, :] = True
    T = Transform(ROTATIONS[0].astype(np.int64), np.zeros(3, np.int64))
    ones = np.ones(R.shape)
    ao, notice = (ones, ones), (np.zeros(R.shape), np.zeros(R.shape))
    seed = np.array([0, 0, 1])
    free = Build.start((R, R), T, (4, 4), seed)
    coexpand(free, ao, notice, 60, 0.5, np.random.default_rng(0))
    assert free.size >= 60
    allow = np.zeros(R.shape, bool)
    allow[:3] = True
    kept = Build.start((R, R), T, (4, 4), seed)
    coexpand(kept, ao, notice, 60, 0.5, np.random.default_rng(0), allow=allow)
    assert kept.size == 36 and not (kept.p[0] & ~allow).any()
    assert (kept.p[1] == kept.p[0]).all() and not kept.deleted[0].any()
