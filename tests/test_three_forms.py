"""Three or more forms (the paper's future work): the planned design on small
procedural shapes, one set of pieces assembling into each of three shapes, each
form generalized interlocking with its own removal order; both checkers agree."""

import numpy as np
import pytest

from dissect.core.grid import boundary
from dissect.core.verify import verify
from dissect.solver.design.designer import check_forms, design_models
from dissect.solver.design.params import Params
from dissect.solver.design.plan import common_chunks_n, make_plan


class _V:
    """A voxel model as the designer reads it (solver.voxelize.VoxelModel's fields)."""

    def __init__(self, name, occ):
        self.name, self.occupancy = name, occ
        self.noticeability = boundary(occ).astype(np.float32)
        self.voxels, self.boundary_voxels = int(occ.sum()), int(boundary(occ).sum())

    def source(self):
        return {"mesh": self.name}


def _shapes():
    """Three 36-voxel shapes: an L-block, a 3x4x3 box and a step."""
    ell = np.zeros((4, 4, 3), bool)
    ell[:, :2, :] = True
    ell[:2, 2:, :] = True
    step = np.zeros((4, 3, 4), bool)
    step[:, :, :2] = True
    step[:2, :, 2:] = True
    return ell, np.ones((3, 4, 3), bool), step


def test_common_chunks_of_three_shapes_lie_in_all_three():
    a, b, c = np.ones((4, 2, 2), bool), np.ones((2, 2, 4), bool), np.ones((2, 4, 2), bool)
    chunks, left = common_chunks_n((a, b, c), lo=4)
    assert [ch.size for ch in chunks] == [16] and not any(g.any() for g in left)
    for occ, T in ((b, chunks[0].transform), (c, chunks[0].more[0])):
        img = T.fwd(np.argwhere(chunks[0].mask0))
        assert occ[tuple(img.T)].all() and len({tuple(p) for p in img}) == 16
    plan = make_plan(a, b, 4, 4, np.random.default_rng(0), more=(c,))
    for sp in plan.seeds:
        assert len(sp.voxels) == 3 and a[sp.voxel0] and b[sp.voxel1] and c[sp.more[0][0]]


def test_three_form_design_is_valid_and_repeatable(tmp_path):
    """4 pieces of 9 voxels that make an L-block, a box and a step: puzzle.json
    with three forms that dissect.core.verify accepts (each form generalized
    interlocking, its own disassembly), the same bytes again for the same seed."""
    from dissect.core.puzzle import save

    ell, box, step = _shapes()
    params = Params.default(pieces=4, seed=2, time_limit_s=120).but(lns_steps=6)
    runs = []
    for _ in range(2):
        res = design_models(_V("ell", ell), _V("box", box), params, more=(_V("step", step),))
        assert res.puzzle is not None, res.failure
        runs.append(res)
    p = runs[0].puzzle
    assert [f.name for f in p.forms] == ["ell", "box", "step"]
    assert all(len(pc.placements) == 3 for pc in p.pieces)
    rep = verify(p)
    assert rep["valid"], rep["reasons"][:3]
    assert len(runs[0].report["appearance"]) == 3
    # each form comes apart in its own order: all pieces but one listed
    assert all(len(f.disassembly) == 3 for f in p.forms)
    save(p, tmp_path / "a.json")
    save(runs[1].puzzle, tmp_path / "b.json")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_paper_method_refuses_three_forms():
    from dissect.core.errors import InputError

    check_forms(2, "paper")
    check_forms(3, "plan")
    with pytest.raises(InputError, match="two forms only"):
        check_forms(3, "paper")
