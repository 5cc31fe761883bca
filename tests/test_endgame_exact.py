"""The exact end game (design.endgame) on procedural voxel pairs."""

import numpy as np
import pytest

from dissect.core.grid import boundary
from dissect.solver.design.alignments import candidate_transforms
from dissect.solver.design.endgame import EndTimeLimit, check_state, finish
from dissect.solver.design.params import Params
from dissect.solver.design.search import search
from dissect.solver.design.state import DELETED, Stats, initial_state, make_inputs
from dissect.solver.voxelize import VoxelModel


def lblock():
    """A 4^3 cube with a 4x4x2 slab at its foot (96 voxels)."""
    g = np.zeros((8, 4, 4), bool)
    g[:4] = True
    g[4:, :, :2] = True
    return g


def box():
    return np.ones((4, 4, 6), bool)


def model(name, occ):
    notice = np.where(boundary(occ), 1.0, 0.0).astype(np.float32)
    return VoxelModel(name, occ, notice, 1.0, np.eye(4))


def test_candidate_transforms_finds_the_identity_first():
    L = lblock()
    Ts = candidate_transforms(L, L, lo=10)
    assert Ts, "an L-block overlaps itself"
    assert np.array_equal(Ts[0].rot, np.eye(3)) and Ts[0].t.tolist() == [0, 0, 0]
    for T in Ts:  # every candidate carries at least lo voxels of R0 into R1
        q = T.fwd(np.argwhere(L))
        ok = np.all((q >= 0) & (q < L.shape), axis=1)
        assert L[tuple(q[ok].T)].sum() >= 10
    assert candidate_transforms(L, np.zeros_like(L), lo=1) == []


def _inputs():
    return make_inputs(
        lblock(), box(), *(model("x", o).noticeability for o in (lblock(), box())), 4
    )


@pytest.fixture(scope="module")
def from_root():
    inp = _inputs()
    return inp, finish(
        initial_state(inp),
        4,
        lo=14,
        hi=33,
        notice=inp.notice,
        budget=10**4,
        max_conflicts=50000,
        improve_conflicts=0,
        deadline=float("inf"),
    )


@pytest.mark.slow
def test_whole_dissection_from_the_root(from_root):
    """With no fixed piece the formula is the whole problem: four pieces that
    assemble into both shapes, both generalized interlocking; the same state
    gives the same result."""
    inp, r = from_root
    assert r.state is not None, r.why
    assert check_state(r.state, 0) == ""
    for k in (0, 1):
        assert set(np.unique(r.state.lab[k][inp.occ[k]])) <= {DELETED, 1, 2, 3, 4}
    again = finish(
        initial_state(inp),
        4,
        lo=14,
        hi=33,
        notice=inp.notice,
        budget=10**4,
        max_conflicts=50000,
        improve_conflicts=0,
        deadline=float("inf"),
    )
    assert [g.tobytes() for g in again.state.lab] == [g.tobytes() for g in r.state.lab]


def test_impossible_requests_are_reported():
    """A straight bar cannot interlock (every cut leaves a piece free
    sideways): the formula is unsatisfiable. Pieces larger than any overlap
    are refused before a formula is built."""
    bar = np.ones((1, 1, 6), bool)
    inp = make_inputs(bar, bar, *(model("x", o).noticeability for o in (bar, bar)), 2)
    r = finish(
        initial_state(inp),
        2,
        lo=2,
        hi=4,
        notice=inp.notice,
        budget=10**4,
        max_conflicts=50000,
        improve_conflicts=0,
        deadline=float("inf"),
    )
    assert r.state is None and r.why == "no puzzle with these alignments"
    r = finish(
        initial_state(inp),
        2,
        lo=7,
        hi=8,
        notice=inp.notice,
        budget=10**4,
        max_conflicts=50000,
        improve_conflicts=0,
        deadline=float("inf"),
    )
    assert r.state is None and "no alignment" in r.why


@pytest.mark.slow
def test_check_state_catches_a_broken_piece(from_root):
    st = from_root[1].state.copy()
    v = tuple(np.argwhere(st.lab[1] == 1)[0])
    st.lab[1][v] = DELETED  # piece 1 loses a voxel in one form only
    assert "piece 1" in check_state(st, 0)


def test_deadline_is_honoured():
    inp = _inputs()
    with pytest.raises(EndTimeLimit):
        finish(
            initial_state(inp),
            4,
            lo=14,
            hi=33,
            notice=inp.notice,
            budget=10**4,
            max_conflicts=50000,
            improve_conflicts=0,
            deadline=0.0,
        )


@pytest.mark.slow
def test_search_falls_back_to_the_exact_end_game():
    """The formula runs only at nodes whose subtree failed.
    Here the tree's own last pieces can never pass (no deletion allowed for
    them, no two-piece end game), so every finished puzzle is the formula's."""
    inp = _inputs()
    stats = Stats()
    params = Params.default(pieces=4, seed=0, time_limit_s=120).but(
        endgame=False, last_notice_m=0.0
    )
    st = search(inp, initial_state(inp), params, stats)
    assert st.n == 4
    assert stats.exact_end_attempts >= 1
    assert stats.rejected["last piece: deleted noticeability"] >= 1
    assert check_state(st, 1) == ""
