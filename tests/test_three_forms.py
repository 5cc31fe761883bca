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


@pytest.fixture(scope="module")
def designed():
    """A 3-form puzzle of the procedural shapes (designed once for the tests below)."""
    ell, box, step = _shapes()
    params = Params.default(pieces=4, seed=2, time_limit_s=120).but(lns_steps=6)
    res = design_models(_V("ell", ell), _V("box", box), params, more=(_V("step", step),))
    assert res.puzzle is not None, res.failure
    return res


def test_three_form_design_is_valid_and_repeatable(designed, tmp_path):
    """4 pieces of 9 voxels that make an L-block, a box and a step: puzzle.json
    with three forms that dissect.core.verify accepts (each form generalized
    interlocking, its own disassembly), the same bytes again for the same seed."""
    from dissect.core.puzzle import save

    ell, box, step = _shapes()
    params = Params.default(pieces=4, seed=2, time_limit_s=120).but(lns_steps=6)
    again = design_models(_V("ell", ell), _V("box", box), params, more=(_V("step", step),))
    p = designed.puzzle
    assert [f.name for f in p.forms] == ["ell", "box", "step"]
    assert all(len(pc.placements) == 3 for pc in p.pieces)
    rep = verify(p)
    assert rep["valid"], rep["reasons"][:3]
    assert len(designed.report["appearance"]) == 3
    # each form comes apart in its own order: all pieces but one listed
    assert all(len(f.disassembly) == 3 for f in p.forms)
    save(p, tmp_path / "a.json")
    save(again.puzzle, tmp_path / "b.json")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_paper_method_refuses_three_forms():
    from dissect.core.errors import InputError

    check_forms(2, "paper")
    check_forms(3, "plan")
    with pytest.raises(InputError, match="two forms only"):
        check_forms(3, "paper")


def test_manual_reconfigures_each_consecutive_pair_and_build_table_has_a_row_per_form(designed):
    from dissect.cli.cmd_build import summary
    from dissect.manual.sequence import plan
    from dissect.pipeline import BuildResult

    kinds = [(s.kind, s.form) for s in plan(designed.puzzle)]
    assert kinds == [
        ("build", 0),
        ("takeapart", 0),
        ("build", 1),
        ("takeapart", 1),
        ("build", 2),
    ]
    table = summary(BuildResult(puzzle=designed.puzzle, report=designed.report)).splitlines()
    assert [line.split()[0] for line in table[2:5]] == ["ell", "box", "step"]


def _box_stl(path, extents):
    import trimesh

    trimesh.creation.box(extents=extents).export(path)
    return path


def test_voxelize_three_meshes_matches_their_counts(tmp_path):
    """A sphere, a lying cylinder and a capsule: one pitch, counts within 5 % (the
    capsule, longest at equal volume, has 12 voxels along its axis; at about 170
    voxels a count moves in steps of a few voxels)."""
    import trimesh

    from dissect.solver.voxelize import voxelize_models

    shapes = {
        "ball": trimesh.creation.icosphere(subdivisions=2, radius=1.0),
        "drum": trimesh.creation.cylinder(radius=1.0, height=1.5),
        "pill": trimesh.creation.capsule(radius=0.6, height=2.0),
    }
    paths = []
    for name, mesh in shapes.items():
        mesh.export(tmp_path / f"{name}.stl")
        paths.append(tmp_path / f"{name}.stl")
    models, params = voxelize_models(paths, 12, ups=["z", "y", "z"])
    assert [m.name for m in models] == ["ball", "drum", "pill"]
    counts = [m.voxels for m in models]
    assert max(counts) - min(counts) <= 0.05 * counts[0], counts
    assert len(params["scales"]) == 3 and params["voxels"] == counts


def test_cli_refuses_paper_method_and_bad_up_lists_for_three_meshes(tmp_path, cli):
    paths = [_box_stl(tmp_path / f"{n}.stl", (2, 2, 2)) for n in "abc"]
    for extra, says in (
        (["--method", "paper"], "two forms only"),
        (["--up", "z,y"], "--up gives 2 axes for 3 meshes"),
        (["--up", "z,q,y"], "not an axis"),
        (["--up", "z", "--up-a", "y"], "either --up or --up-a/--up-b"),
    ):
        r = cli("design", *paths, "--pieces", 4, "-o", tmp_path / "out", *extra)
        assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert not (tmp_path / "out").exists()
