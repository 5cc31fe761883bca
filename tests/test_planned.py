"""The planned design (design.plan + design.planned): the plan, the formula, the
improvement steps, and one design end to end through the command."""

import json
import subprocess
import sys

import numpy as np
import pytest

from dissect.core.grid import boundary
from dissect.core.verify import verify
from dissect.solver.design import planned
from dissect.solver.design.designer import to_puzzle
from dissect.solver.design.params import Params
from dissect.solver.design.plan import common_chunks, make_plan, share_pieces, spread_seeds
from dissect.solver.design.state import make_inputs


def _models(a, b, m):
    return make_inputs(a, b, boundary(a).astype(float), boundary(b).astype(float), m)


class _Model:
    def __init__(self, name, occ):
        self.name, self.occupancy = name, occ

    def source(self):
        return {"mesh": self.name}


def test_plan_of_a_box_and_its_turned_copy_is_one_chunk():
    """A 4x2x2 bar and the same bar standing on end: one chunk holds every voxel
    of both (a rotation maps one onto the other), nothing is left over."""
    a = np.ones((4, 2, 2), bool)
    b = np.ones((2, 2, 4), bool)
    chunks, left0, left1 = common_chunks(a, b, lo=4)
    assert [c.size for c in chunks] == [16]
    assert not left0.any() and not left1.any()
    T = chunks[0].transform
    img = T.fwd(np.argwhere(a))
    assert b[tuple(img.T)].all() and len({tuple(p) for p in img}) == 16


def test_pieces_are_shared_by_chunk_size():
    assert share_pieces([16], 4) == [4]
    assert share_pieces([10, 5, 1], 4) == [2, 1, 1]
    assert share_pieces([30, 20, 10, 5, 1], 3) == [1, 1, 1, 0, 0]  # only the m largest
    assert sum(share_pieces([200, 55, 28, 16, 16, 15], 16)) == 16


def test_seeds_are_distinct_voxels_of_the_chunk_and_repeatable():
    mask = np.zeros((6, 6, 3), bool)
    mask[1:5, 1:5, :] = True
    s1 = spread_seeds(mask, 5, np.random.default_rng(7))
    s2 = spread_seeds(mask, 5, np.random.default_rng(7))
    assert s1 == s2 and len(set(s1)) == 5 and all(mask[s] for s in s1)


def test_plan_seed_pairs_map_by_their_chunk():
    a = np.ones((4, 4, 2), bool)
    b = np.ones((2, 4, 4), bool)
    plan = make_plan(a, b, 4, lo=5, rng=np.random.default_rng(0))
    assert len(plan.seeds) == 4
    for sp in plan.seeds:
        assert a[sp.voxel0] and b[sp.voxel1]
        assert tuple(sp.transform.fwd(np.asarray(sp.voxel0)[None])[0]) == sp.voxel1


def _solved(a, b, m, steps, seed=0):
    inp = _models(a, b, m)
    params = Params.default(pieces=m, seed=seed, time_limit_s=120).but(lns_steps=steps)
    state, report = planned.design(inp, params)
    return inp, state, report


def test_formula_gives_a_valid_puzzle_with_congruent_copies():
    """A 4x4x2 slab and a 2x4x4 wall (the same box turned), 4 pieces: the model
    is a puzzle both checkers accept, each piece the same shape in both forms."""
    a = np.ones((4, 4, 2), bool)
    b = np.ones((2, 4, 4), bool)
    inp, state, report = _solved(a, b, 4, steps=0)
    for rec in state.pieces:
        v0 = np.argwhere(state.lab[0] == rec.id)
        v1 = {tuple(p) for p in np.argwhere(state.lab[1] == rec.id)}
        assert {tuple(p) for p in rec.T.fwd(v0)} == v1  # the balance: same voxels, both forms
    puzzle = to_puzzle(state, (_Model("slab", a), _Model("wall", b)), 8.0, {})
    assert verify(puzzle)["valid"], verify(puzzle)["reasons"][:3]
    assert report["attempts"][0]["outcome"] == "puzzle"


def test_improvement_steps_never_delete_more_and_keep_it_valid():
    """An L-shaped block and a box of the same volume: the exact improvement
    steps (a few pieces re-solved, the rest fixed) only lower the cost."""
    a = np.zeros((4, 4, 3), bool)
    a[:, :2, :] = True
    a[:2, 2:, :] = True  # an L, 36 voxels
    b = np.ones((3, 4, 3), bool)  # a box, 36 voxels
    inp, state, report = _solved(a, b, 4, steps=30)
    row = report["attempts"][-1]
    costs = [row["first_cost"]] + [c for _, c in row["trajectory"]]
    assert costs == sorted(costs, reverse=True) and row["cost"] == costs[-1]
    puzzle = to_puzzle(state, (_Model("l", a), _Model("box", b)), 8.0, {})
    assert verify(puzzle)["valid"]


def test_same_seed_same_pieces():
    a = np.zeros((4, 4, 3), bool)
    a[:, :2, :] = True
    a[:2, 2:, :] = True
    b = np.ones((3, 4, 3), bool)
    _, s1, _ = _solved(a, b, 4, steps=10, seed=3)
    _, s2, _ = _solved(a, b, 4, steps=10, seed=3)
    assert all(np.array_equal(x, y) for x, y in zip(s1.lab, s2.lab))


def test_unsatisfiable_plans_end_in_no_solution():
    """Four pieces of at least 0.6 M voxels cannot share two tiny bars."""
    from dissect.solver.design.state import NoSolution

    a = np.zeros((5, 1, 1), bool)
    a[:, 0, 0] = True
    b = np.zeros((1, 1, 5), bool)
    b[0, 0, :] = True
    inp = _models(a, b, 4)
    with pytest.raises(NoSolution) as err:
        planned.design(inp, Params.default(pieces=4, time_limit_s=30).but(plans=2))
    # the exception carries what each plan tried and why it gave no puzzle (report.json's plan)
    rows = err.value.plan["attempts"]
    assert [r["attempt"] for r in rows] == [1, 2]
    assert all(r["why"] for r in rows) and all("outcome" in r for r in rows)
    assert planned.failure_summary(err.value.plan).startswith("plan 1: ")


def test_a_failed_design_reports_its_plans(tmp_path):
    """A design that finds no puzzle writes DIR/partial/report.json with the plans,
    their formulas and conflicts and why each failed, and says so in one line."""
    from dissect.solver.design.designer import design_models

    class _V:
        def __init__(self, name, occ):
            self.name, self.occupancy = name, occ
            self.noticeability = boundary(occ).astype(float)
            self.voxels, self.boundary_voxels = int(occ.sum()), int(boundary(occ).sum())

    # pieces of a bar one voxel thick slide off sideways: no plan can interlock them
    a = np.zeros((12, 1, 1), bool)
    a[:, 0, 0] = True
    b = np.zeros((1, 1, 12), bool)
    b[0, 0, :] = True
    res = design_models(
        _V("a", a), _V("b", b), Params.default(pieces=3, time_limit_s=60).but(plans=2)
    )
    assert res.puzzle is None and res.failure.startswith("no plan gave a puzzle: plan 1: ")
    rep = res.report
    assert rep["failure"] == res.failure and "search" not in rep  # the tree's counters are not ours
    assert len(rep["plan"]["attempts"]) == 2 and all(r["why"] for r in rep["plan"]["attempts"])
    from dissect.solver.outputs import write_run

    write_run(tmp_path / "out", None, rep)
    assert json.loads((tmp_path / "out" / "partial" / "report.json").read_text())["plan"]


@pytest.mark.slow
def test_design_command_end_to_end(tmp_path):
    """`dissect design` with the default method on the bundled L-block and box."""
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "dissect",
        "design",
        "examples/lblock.stl",
        "examples/box.stl",
        "--pieces",
        "4",
        "-r",
        "8",
        "--quiet",
        "-o",
        str(out),
    ]
    subprocess.run(cmd, check=True, cwd=__file__.rsplit("/tests/", 1)[0])
    report = json.loads((out / "report.json").read_text())
    assert report["parameters"]["method"] == "plan"
    assert report["verify"]["valid"]
    first = (out / "puzzle.json").read_bytes()
    subprocess.run(cmd, check=True, cwd=__file__.rsplit("/tests/", 1)[0])
    assert (out / "puzzle.json").read_bytes() == first  # same seed, same bytes


def test_ball_radius_grows_with_the_pieces_and_stops_at_the_cap():
    from dissect.solver.design.planned import BALL_RADIUS_MAX, ball_radius

    # stool-dinosaur (M 17), sofa-chair (24), teapot-snail (41), duck-teapot (85)
    assert [ball_radius(M) for M in (5.0, 17.2, 23.6)] == [4, 5, 6]
    assert ball_radius(41.4) == ball_radius(85.5) == BALL_RADIUS_MAX
    assert BALL_RADIUS_MAX == 6 and ball_radius(1000) == 6
    # a ball of the cap's radius inside a solid: (2r + 1)(2r^2 + 2r + 3) / 3 voxels,
    # over 3 times the largest piece (1.4 M) up to M = 85
    r = BALL_RADIUS_MAX
    assert (2 * r + 1) * (2 * r * r + 2 * r + 3) // 3 == 377 >= 3 * 1.4 * 85


def _l_and_box():
    a = np.zeros((4, 4, 3), bool)
    a[:, :2, :] = True
    a[:2, 2:, :] = True  # an L, 36 voxels
    return a, np.ones((3, 4, 3), bool)  # a box, 36 voxels


def test_a_deleted_voxel_of_the_layer_a_form_stands_on_costs_more():
    """The cost of the formula: a deleted voxel weighs its noticeability in
    quarters, and one of a 3D form's lowest layer (its footprint) as
    FOOT_WEIGHT fully noticeable voxels, so the footprint is the last to lose
    voxels."""
    from dissect.core.planar import rotations

    a, b = _l_and_box()
    inp = _models(a, b, 4)
    plan = make_plan(a, b, 4, 5, np.random.default_rng(0), rotations=rotations(False))
    f = planned.PlanFormula(inp.occ, inp.notice, plan.seeds, 2, 24, 5, 14)
    want = 0
    for g, notice, cand in zip(inp.occ, inp.notice, f.cand):
        vox = np.argwhere(g)
        w = np.maximum(np.rint(notice[tuple(vox.T)] * planned.NOTICE_STEPS), 1).astype(int)
        w[vox[:, 2] == vox[:, 2].min()] = planned.NOTICE_STEPS * planned.FOOT_WEIGHT
        want += sum(int(w[v]) for v in range(len(vox)) if cand[v] and notice[tuple(vox[v])] > 0)
    assert planned.FOOT_WEIGHT > 1 and len(f.cost) == want


def _bar_seeds(at, axis=0):
    """Seed pairs at positions `at` along `axis` of a one-voxel bar, the same voxel in both forms."""
    from dissect.solver.design.plan import SeedPair
    from dissect.solver.design.state import Transform

    ident = Transform(np.eye(3, dtype=np.int64), np.zeros(3, dtype=np.int64))
    pos = [tuple(x if ax == axis else 0 for ax in range(3)) for x in at]
    return [SeedPair(p, p, ident, 0) for p in pos]


def test_the_piece_nearest_a_voxel_no_ball_reaches_gets_a_wider_ball():
    bar = np.zeros((12, 1, 1), bool)
    bar[:] = True  # voxels x = 0..11; seeds at x = 0 and x = 3, balls of radius 3
    seeds = _bar_seeds((0, 3))
    # x = 7, 8 are 4 and 5 from the second seed: its ball widens to 5 (extra 2);
    # x = 9..11 stay out of reach, and the first piece keeps its radius
    assert planned.reach_radii((bar, bar), seeds, 3, 2) == [3, 5]
    assert planned.reach_radii((bar, bar), seeds, 3, 0) == [3, 3]
    f = planned.PlanFormula((bar, bar), (bar * 1.0, bar * 1.0), seeds, 3, 1, 1, 12)
    assert f.radii == [3, 3 + planned.REACH_EXTRA]
    unreached = 12 - (3 + 3 + planned.REACH_EXTRA + 1)  # beyond x = 6 + REACH_EXTRA
    assert [sum(not c for c in cf) for cf in f.cand] == [unreached, unreached]


def test_the_forms_stance_is_wished_for_and_kept():
    """Both forms can stand within reach: the first puzzle has their stance
    (a kept voxel of the lowest layer in every direction's support set) and
    the improvement steps keep it."""
    from dissect.solver.stance import sideways_g, support_sets

    a, b = _l_and_box()
    inp, state, report = _solved(a, b, 4, steps=20)
    row = report["attempts"][-1]
    assert row["stance"] == ["kept", "kept"] and row["standing"] == [0, 1]
    for g, lab in zip((a, b), state.lab):
        for feet in support_sets(g, sideways_g()):
            assert (lab[tuple(feet.T)] > 0).any()


def test_a_refuted_stance_is_dropped_and_the_design_goes_on():
    """The way back: when no puzzle has a form's stance (here a clause that
    forbids it), the first search drops the wish and still finds a puzzle."""
    from dissect.core.planar import rotations

    a, b = _l_and_box()
    inp = _models(a, b, 4)
    plan = make_plan(a, b, 4, 5, np.random.default_rng(0), rotations=rotations(False))
    f = planned.PlanFormula(inp.occ, inp.notice, plan.seeds, 2, 8, 5, 14)
    assert all(st is not None for st in f.stance)
    f.clauses.append([-f.stance[1][0]])  # the box may not stand
    stats = planned.SolveStats()
    state = planned.solve(
        f,
        first_conflicts=20000,
        lns_steps=5,
        lns_pieces=3,
        lns_conflicts=500,
        patience=5,
        rng=np.random.default_rng(0),
        deadline=float("inf"),
        stats=stats,
    )
    assert state is not None and stats.outcome == "puzzle"
    assert stats.stance == ["kept", "refuted"] and 0 in stats.standing
    assert 0 < stats.stance_conflicts <= stats.conflicts


def test_a_form_that_cannot_stand_within_reach_has_no_stance_clauses():
    """A one-voxel column tips whatever is kept: no wish for it."""
    col = np.ones((1, 1, 8), bool)
    f = planned.PlanFormula(
        (col, col), (col * 1.0, col * 1.0), _bar_seeds((0, 4), axis=2), 4, 1, 1, 8
    )
    assert f.stance == [None, None]
