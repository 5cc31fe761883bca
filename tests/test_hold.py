"""dissect.core.hold: the weakest movable set and what the fit holds it with."""

import itertools

import numpy as np
import pytest

from dissect.core import samples
from dissect.core.blocking import blocking_graphs
from dissect.core.faces import face_groups
from dissect.core.grid import DIR_NAMES
from dissect.core.hold import clamped_faces, hold_g, weakest_sets

PLA = dict(friction=0.25, fit_pressure_kpa=30.0, density_g_cm3=1.24)


def test_hold_g_units():
    # one clamped face per voxel, 10 mm voxels: 0.25 * 30 kPa * 1 cm^2 = 0.75 N
    # on 1 cm^3 of PLA (1.24 g): 605 m/s^2, 61.7 g
    assert hold_g(1.0, 10.0, **PLA) == pytest.approx(0.75 / 1.24e-3 / 9.80665)
    assert hold_g(1.0, 5.0, **PLA) == pytest.approx(2 * hold_g(1.0, 10.0, **PLA))


def test_peg_in_a_tube_is_held_by_its_four_walls():
    peg = np.ones((4, 3, 3), np.int32)  # a tube closed at -x, the peg slides out along +x
    peg[1:, 1, 1] = 2
    (w,) = weakest_sets(peg)
    assert (w.direction, w.pieces, w.voxels, w.clamped_faces) == ("+x", (2,), 3, 12)


def test_nested_cups_inner_pair_is_the_weak_link():
    """docs/sim.md: the cups' inner pair {1, 2} slides out of the outer cup along
    +x, held by 80 cm^2 of clamped faces for its 80 voxels: 62 g at 30 kPa."""
    g = samples.nested_cups_grid()
    ws = weakest_sets(g)
    assert ws[0].direction == "+x" and ws[0].pieces == (1, 2)
    assert hold_g(ws[0].faces_per_voxel, 10.0, **PLA) == pytest.approx(62, abs=0.5)


def test_resting_pieces_are_held_by_nothing():
    for grid in (samples.slabs_grid(3), samples.blocks_grid()):
        assert weakest_sets(grid)[0].clamped_faces == 0


def test_clamped_faces_are_the_clamped_face_groups():
    """The weakest fit and both steadiness checks read one clamp flag: the
    face groups (dissect.core.faces) carry exactly hold.clamped_faces."""
    rng = np.random.default_rng(3)
    grids = [samples.nested_cups_grid(), samples.blocks_grid()]
    grids += [rng.integers(1, 5, size=(4, 4, 3)).astype(np.int32) for _ in range(5)]
    for g in grids:
        ids = sorted(set(np.unique(g).tolist()) - {0})
        fg = face_groups(g, ids)
        by_pair = {}
        for k in np.flatnonzero(fg.clamped):
            a, b = ids[fg.lo[k]], ids[fg.hi[k]]
            key = (int(fg.axis[k]), min(a, b), max(a, b))
            by_pair[key] = by_pair.get(key, 0) + int(fg.faces[k])
        assert clamped_faces(g) == by_pair


def _brute_force(g):
    """Per direction, the least clamped faces per voxel over every closed set
    without the largest piece, by trying every subset."""
    ids = sorted(set(np.unique(g).tolist()) - {0})
    vox = {i: int((g == i).sum()) for i in ids}
    held = max(ids, key=lambda i: (vox[i], -i))
    G = blocking_graphs(g)
    cf = clamped_faces(g)
    best = {}
    others = [i for i in ids if i != held]
    for d, name in enumerate(DIR_NAMES):
        for r in range(1, len(others) + 1):
            for S in itertools.combinations(others, r):
                if any(G[d, a, b] for a in S for b in ids if b not in S):
                    continue
                faces = sum(
                    c for (ax, a, b), c in cf.items() if ax != d // 2 and (a in S) != (b in S)
                )
                ratio = faces / sum(vox[i] for i in S)
                best[name] = min(best.get(name, np.inf), ratio)
    return best


def test_weakest_sets_agree_with_trying_every_subset():
    rng = np.random.default_rng(7)
    for _ in range(12):
        g = rng.integers(0, 7, size=(4, 4, 4)).astype(np.int32)
        want = _brute_force(g)
        got = {w.direction: w.faces_per_voxel for w in weakest_sets(g)}
        assert got.keys() == want.keys()
        for k in want:
            assert got[k] == pytest.approx(want[k])
        ws = weakest_sets(g)
        assert [w.faces_per_voxel for w in ws] == sorted(w.faces_per_voxel for w in ws)
