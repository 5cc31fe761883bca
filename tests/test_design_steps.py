"""Co-cleaning (5.2), stabilization (5.3) and post-processing (5.5) on cases
small enough to follow by hand: a line of voxels, a 3x3x2 slab, the nested
cups. Each expected grid is derived from the rule the module implements (its
docstring), not read back from a run; the models are the same shape with the
identity transform unless a test says otherwise."""

import numpy as np
import pytest

from dissect.core import samples
from dissect.core.grid import DIR_INDEX
from dissect.solver.design.cocleaning import coclean, deleted_notice, fragments
from dissect.solver.design.coexpanding import Build
from dissect.solver.design.params import PostParams, StabilizeParams
from dissect.solver.design.postprocess import _add_back, hole_depth, postprocess
from dissect.solver.design.stabilize import (
    _bfs_distance,
    assembly_labels,
    blockee_candidates,
    stabilize,
)
from dissect.solver.design.state import (
    DELETED,
    EMPTY,
    PieceRecord,
    State,
    Transform,
    initial_state,
    make_inputs,
)

X, MX, Y, MY, Z, MZ = (DIR_INDEX[n] for n in ("+x", "-x", "+y", "-y", "+z", "-z"))
IDENTITY = Transform(np.eye(3, dtype=np.int64), np.zeros(3, dtype=np.int64))


def line(*cells) -> np.ndarray:
    """A (n, 1, 1) grid along x."""
    return np.array(cells).reshape(-1, 1, 1)


def at(*xs) -> np.ndarray:
    """The (n, 1, 1) bool grid of 7 voxels along x with voxels xs set."""
    g = np.zeros((7, 1, 1), bool)
    g[list(xs), 0, 0] = True
    return g


def build(r0, r1, p0, p1, d=Y) -> Build:
    """A piece under construction: remaining volumes r, the piece p, nothing deleted."""
    z = [np.zeros(r0.shape, bool), np.zeros(r1.shape, bool)]
    return Build(IDENTITY, (d, d), [r0.copy(), r1.copy()], [p0.copy(), p1.copy()], z)


def xs(mask) -> list[int]:
    return np.flatnonzero(mask[:, 0, 0]).tolist()


class FirstNeighbour:
    """A generator that always draws the first choice (the lowest piece id,
    the first direction of DIR_VECTORS)."""

    def integers(self, n):
        return 0


# ------------------------------------------------------------------ co-cleaning


def test_fragments_split_into_those_touching_the_piece_and_the_others():
    # R along x: {0} | piece at 1 | {2, 3, 4} | cut at 5 | {6}; the largest part stays
    r = at(0, 2, 3, 4, 6)
    touch, far = fragments(r, at(1))
    assert xs(touch) == [0] and xs(far) == [6]
    touch, far = fragments(at(2, 3, 4), at(1))  # one part: nothing to clean
    assert not touch.any() and not far.any()


def test_coclean_absorbs_a_touching_fragment_and_deletes_a_far_one():
    """Model 0 has R = {0} {2,3,4} {6} around the piece at 1, model 1 R = {0} {2..6}.
    x = 0 is cut off in both and touches the piece: it joins it in both models
    (its column along +y is the voxel alone, the grid being one voxel deep).
    x = 6 is cut off in model 0 only and touches nothing: deleted there."""
    b = build(at(0, 2, 3, 4, 6), at(0, 2, 3, 4, 5, 6), at(1), at(1))
    notice = (np.arange(7.0).reshape(7, 1, 1), np.zeros((7, 1, 1)))
    ok, why = coclean(b, notice, max_size=10, max_notice=10)
    assert (ok, why) == (True, "")
    assert xs(b.p[0]) == xs(b.p[1]) == [0, 1]
    assert xs(b.r[0]) == [2, 3, 4] and xs(b.r[1]) == [2, 3, 4, 5, 6]
    assert xs(b.deleted[0]) == [6] and not b.deleted[1].any()
    assert deleted_notice(b, notice) == 6.0  # N of x = 6 in model 0


def test_coclean_deletes_a_fragment_voxel_without_a_counterpart():
    """x = 0 is cut off in model 0, but model 1 has no x = 0 left to pair it
    with: it is deleted instead of joining the piece."""
    b = build(at(0, 2, 3, 4, 5, 6), at(2, 3, 4, 5, 6), at(1), at(1))
    ones = (np.ones((7, 1, 1)), np.ones((7, 1, 1)))
    assert coclean(b, ones, max_size=10, max_notice=10) == (True, "")
    assert xs(b.p[0]) == [1] and xs(b.deleted[0]) == [0] and xs(b.r[0]) == [2, 3, 4, 5, 6]


@pytest.mark.parametrize(
    "max_size, max_notice, why",
    [(1, 10, "too large after co-cleaning"), (10, 0.5, "deletes too much noticeable surface")],
)
def test_coclean_discards_a_piece_over_its_budgets(max_size, max_notice, why):
    # the case above: the piece grows to 2 voxels and deletes N = 1 (x = 6)
    b = build(at(0, 2, 3, 4, 6), at(0, 2, 3, 4, 5, 6), at(1), at(1))
    ones = (np.ones((7, 1, 1)), np.ones((7, 1, 1)))
    assert coclean(b, ones, max_size=max_size, max_notice=max_notice) == (False, why)


# ---------------------------------------------------------------- stabilization


def slab_build(piece_voxels, d=Z) -> tuple[State, Build]:
    """A 3x3x2 slab in both models, no earlier piece, the new piece P_1 of
    `piece_voxels` leaving along d, the rest its remaining volume R_1."""
    occ = np.ones((3, 3, 2), bool)
    inp = make_inputs(occ, occ, occ.astype(float), occ.astype(float), 2)
    p = np.zeros(occ.shape, bool)
    p[tuple(np.array(piece_voxels).T)] = True
    return initial_state(inp), build(occ & ~p, occ & ~p, p, p, d)


def test_bfs_distance_counts_face_steps_inside_the_allowed_voxels():
    src = line(1, 0, 0, 0, 0).astype(bool)
    assert _bfs_distance(src, np.ones(src.shape, bool), 9)[:, 0, 0].tolist() == [0, 1, 2, 3, 4]
    assert _bfs_distance(src, np.ones(src.shape, bool), 2)[:, 0, 0].tolist() == [0, 1, 2, -1, -1]
    allowed = line(1, 1, 0, 1, 1).astype(bool)
    assert _bfs_distance(src, allowed, 9)[:, 0, 0].tolist() == [0, 1, -1, -1, -1]


def test_assembly_labels_number_the_new_piece_and_the_remaining_volume():
    state, b = slab_build([(0, 1, 1)])
    g, i, r = assembly_labels(state, b, 0)
    assert (i, r) == (1, 2)
    assert g[0, 1, 1] == 1 and (g == 1).sum() == 1 and (g == 2).sum() == 17


def test_blockee_candidates_count_the_missing_directions_they_would_block():
    """P at the slab's -x edge misses -x. A voxel of R is a candidate for it
    when its -x neighbour is in R (that neighbour would block the grown
    piece): (1, 0, 1) yes ((0, 0, 1) is R), (1, 1, 1) no ((0, 1, 1) is P),
    (0, 0, 1) no (nothing at x = -1)."""
    _, b = slab_build([(0, 1, 1)])
    count, dist = blockee_candidates(b, 0, {MX}, radius=6)
    assert count[1, 0, 1] == 1 and count[1, 1, 1] == 0 and count[0, 0, 1] == 0
    assert count[0, 1, 1] == -1  # the piece itself is no candidate
    assert dist[1, 1, 1] == 1 and dist[1, 0, 1] == 2 and dist[2, 2, 0] == 4


def test_a_piece_the_remaining_volume_already_holds_is_left_alone():
    # the top centre of the slab leaving +z: R blocks it along +-x, +-y and -z
    state, b = slab_build([(1, 1, 1)])
    before = b.p[0].copy()
    out, res = stabilize(state, b, (0, 0), (0, 0), StabilizeParams(), 0.5, None)
    assert res.ok and res.structures == 0 and res.options[0].missing == frozenset()
    assert res.options[0].partner == 0  # no earlier piece: held by R_1 alone
    assert np.array_equal(out.p[0], before)


def test_a_missing_direction_gets_a_co_blocking_structure():
    """P = (0, 1, 1) on the slab's -x edge leaves +z; R blocks it along +x,
    +-y and -z but not -x. The nearest blockees that would block -x are two
    face steps away; the first of them, (1, 0, 1), is reached through
    (1, 1, 1) (the only way: (0, 0, 1) is its blocking voxel), so the piece
    becomes {(0,1,1), (1,1,1), (1,0,1)} in both models, whose -x side rests on
    (0, 0, 1) of R. One structure, then every direction but +z is blocked."""
    state, b = slab_build([(0, 1, 1)])
    zero = np.zeros((3, 3, 2))
    # the path walks back to the piece by the first step that gets closer: -x, the
    # blocking voxel, would come first, but the path must not take it
    out, res = stabilize(
        state, b, (zero, zero), (zero, zero), StabilizeParams(), 0.5, FirstNeighbour()
    )
    assert res.ok and res.structures == 1 and res.reason == ""
    want = {(0, 1, 1), (1, 1, 1), (1, 0, 1)}
    for k in (0, 1):
        assert {tuple(v) for v in np.argwhere(out.p[k])} == want
        assert not out.deleted[k].any() and out.r[k].sum() == 18 - 3
    assert b.p[0].sum() == 1  # the structure went to a copy


def test_no_blockee_no_structure():
    # a 1x1x2 column: the top voxel leaves +z, R (the bottom) cannot block +-x, +-y
    occ = np.ones((1, 1, 2), bool)
    inp = make_inputs(occ, occ, occ.astype(float), occ.astype(float), 2)
    p = np.array([False, True]).reshape(1, 1, 2)
    b = build(occ & ~p, occ & ~p, p, p, Z)
    zero = np.zeros((1, 1, 2))
    _, res = stabilize(
        initial_state(inp), b, (zero, zero), (zero, zero), StabilizeParams(), 0.5, None
    )
    assert not res.ok and res.structures == 0 and res.reason == "no co-blocking structure"
    assert res.options[0].missing == frozenset({X, MX, Y, MY})


# -------------------------------------------------------------- post-processing


def test_hole_depth_is_the_longest_run_of_deleted_voxels_from_a_voxel():
    lab = line(DELETED, DELETED, DELETED, 1, EMPTY).astype(np.int16)
    state = State([lab, lab.copy()])
    vox = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    # x = 0: two more deleted along +x; x = 1: one either way; x = 2: two along -x
    assert hole_depth(state, 0, vox).tolist() == [2, 1, 2]


def line_state(form0, form1, shifts) -> tuple[State, object]:
    """Two forms along x; piece j+1 maps form 0 to form 1 by the x shift shifts[j]."""
    lab = [line(*form0).astype(np.int16), line(*form1).astype(np.int16)]
    pieces = [
        PieceRecord(j + 1, Transform(np.eye(3, dtype=np.int64), np.array([s, 0, 0])), (X, X))
        for j, s in enumerate(shifts)
    ]
    occ = [g != EMPTY for g in lab]
    inp = make_inputs(occ[0], occ[1], occ[0].astype(float), occ[1].astype(float), len(shifts))
    inp.boundary = (np.zeros(occ[0].shape, bool), np.zeros(occ[1].shape, bool))
    return State(lab, pieces), inp


def test_add_back_a_voxel_deleted_in_both_forms():
    # form 0 [1, D, 2], form 1 the same: x = 1 joins piece 1 (the first neighbour) in both
    state, inp = line_state([1, DELETED, 2], [1, DELETED, 2], [0, 0])
    touched = set()
    assert _add_back(state, inp, 0, np.array([1, 0, 0]), FirstNeighbour(), 3, False, touched)
    assert state.lab[0][:, 0, 0].tolist() == [1, 1, 2] == state.lab[1][:, 0, 0].tolist()
    assert touched == {1}


def test_add_back_takes_the_counterpart_from_another_piece():
    """Fig. 12: form 0 [1, D, 2, 2], form 1 [1, 2, 2, D] (piece 2 shifted by -1).
    x = 1 of form 0 joins piece 1; its counterpart x = 1 of form 1 belonged to
    piece 2, whose own counterpart back in form 0 (x = 2) is deleted instead."""
    state, inp = line_state([1, DELETED, 2, 2], [1, 2, 2, DELETED], [0, -1])
    touched = set()
    assert _add_back(state, inp, 0, np.array([1, 0, 0]), FirstNeighbour(), 3, False, touched)
    assert state.lab[0][:, 0, 0].tolist() == [1, 1, DELETED, 2]
    assert state.lab[1][:, 0, 0].tolist() == [1, 1, 2, DELETED]
    assert touched == {1, 2}


def test_add_back_outside_the_other_shape_only_when_allowed():
    state, inp = line_state([1, DELETED], [1, EMPTY], [0])
    assert not _add_back(state, inp, 0, np.array([1, 0, 0]), FirstNeighbour(), 3, False, set())
    assert state.lab[0][1, 0, 0] == DELETED and state.lab[1][1, 0, 0] == EMPTY
    assert _add_back(state, inp, 0, np.array([1, 0, 0]), FirstNeighbour(), 3, True, set())
    assert state.lab[0][1, 0, 0] == 1 == state.lab[1][1, 0, 0]
    # a deleted voxel with no piece beside it has nothing to join
    state, inp = line_state([DELETED, EMPTY, 1], [DELETED, EMPTY, 1], [0])
    assert not _add_back(state, inp, 0, np.array([0, 0, 0]), FirstNeighbour(), 3, True, set())


def cups_state(corner_in_form1=DELETED):
    """The nested cups in both forms (identity transforms), the outer cup's
    corner (0, 0, 0) deleted in form 0 and `corner_in_form1` there in form 1;
    removal orders as the puzzle's (3 along -x, then 1 along +z)."""
    g = samples.nested_cups_grid()
    occ = [g > 0, g > 0]
    if corner_in_form1 == EMPTY:
        occ[1] = occ[1].copy()
        occ[1][0, 0, 0] = False
    inp = make_inputs(occ[0], occ[1], np.ones(g.shape), np.ones(g.shape), 3)
    lab = [g.astype(np.int16), g.astype(np.int16)]
    lab[0][0, 0, 0] = DELETED
    lab[1][0, 0, 0] = corner_in_form1
    pieces = [PieceRecord(j, IDENTITY, (0, 0)) for j in (1, 2, 3)]
    order = [(3, MX), (1, Z)]
    return State(lab, pieces, orders=(order, list(order))), inp, g


def test_postprocess_restores_a_corner_to_the_only_piece_beside_it():
    """(0, 0, 0) touches only the outer cup: it goes back to piece 3 in both
    forms (its counterpart was deleted too), the checks pass, and the next
    pass finds nothing to restore."""
    state, inp, g = cups_state()
    out, st = postprocess(state, inp, PostParams(), np.random.default_rng(0), size_m=(0.0, 10.0))
    assert np.array_equal(out.lab[0], g) and np.array_equal(out.lab[1], g)
    assert (st.deleted_boundary_before, st.deleted_boundary_after) == ((1, 1), (0, 0))
    assert (st.added_back, st.attempts, st.passes) == (1, 1, 2)


def test_postprocess_refuses_a_piece_over_its_size_bound():
    """The outer cup has 135 voxels with its corner deleted, M = 72: with the
    size bound at 135 / 72 M the corner cannot go back; both forms' corners
    are tried post_tries times each, and the state is kept."""
    state, inp, g = cups_state()
    out, st = postprocess(
        state, inp, PostParams(post_tries=3), np.random.default_rng(0), size_m=(0.0, 135 / 72)
    )
    assert out.lab[0][0, 0, 0] == DELETED == out.lab[1][0, 0, 0]
    assert (st.added_back, st.attempts, st.passes) == (0, 6, 1)


def test_postprocess_adds_outside_the_other_shape_only_with_allow_added():
    """Form 1 has no corner at all: restoring form 0's would add a voxel
    outside form 1's shape, refused unless allow_added."""
    state, inp, g = cups_state(corner_in_form1=EMPTY)
    rng = np.random.default_rng(0)
    out, st = postprocess(state, inp, PostParams(post_tries=2), rng, size_m=(0.0, 10.0))
    assert out.lab[0][0, 0, 0] == DELETED and (st.added_back, st.attempts) == (0, 2)
    state, inp, g = cups_state(corner_in_form1=EMPTY)
    out, st = postprocess(state, inp, PostParams(allow_added=True), rng, size_m=(0.0, 10.0))
    assert out.lab[0][0, 0, 0] == 3 == out.lab[1][0, 0, 0] and st.added_back == 1
    assert st.deleted_boundary_after == (0, 0)
