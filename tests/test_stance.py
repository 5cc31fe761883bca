"""Forms that cannot stand on a table as one rigid body (solver.stance), and the
voxelizer's choice of a grid placement that stands (docs/voxelizer.md, "Standing")."""

import json

import numpy as np
import pytest
import trimesh

from dissect.solver import voxelize
from dissect.solver.stance import stance_warning, table_failures


def test_a_block_stands():
    assert table_failures(np.ones((3, 3, 3), bool)) == []


def test_a_form_on_one_corner_post_falls_over():
    occ = np.zeros((4, 4, 3), bool)
    occ[:, :, 2] = True  # a slab on one post at a corner: its weight is beyond the post
    occ[0, 0, :] = True
    fails = table_failures(occ)
    assert "shake-table-z-" in fails and len(fails) == 5
    assert "falls over under its own weight" in stance_warning("slab", fails)


def test_a_tall_column_tips_only_under_the_sideways_shake():
    # one voxel wide and 8 high: it tips at 0.5 / 4 = 0.125 g, less than the
    # table's 0.25 g sideways, but stands under gravity and the vertical shake
    occ = np.zeros((1, 1, 8), bool)
    occ[:] = True
    fails = table_failures(occ)
    assert "shake-table-z-" not in fails
    assert {"shake-table-x+", "shake-table-x-", "shake-table-y+", "shake-table-y-"} <= set(fails)
    assert "tips over" in stance_warning("column", fails)


def _chair(tmp_path, longer_leg_mm=0.4, leg=2.0, seat=2.0):
    """A seat on four legs, one of them `longer_leg_mm` longer (z up): at some
    grid placements only that leg reaches the lowest voxel layer."""
    w, h = 8.0, 6.0
    parts = [trimesh.creation.box(bounds=[[0, 0, h], [w, w, h + seat]])]
    for i, (x, y) in enumerate([(0, 0), (w - leg, 0), (0, w - leg), (w - leg, w - leg)]):
        z0 = -longer_leg_mm if i == 0 else 0.0
        parts.append(trimesh.creation.box(bounds=[[x, y, z0], [x + leg, y + leg, h]]))
    chair = tmp_path / "chair.stl"
    trimesh.util.concatenate(parts).export(chair)
    ball = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=3).export(ball)
    return ball, chair


def test_the_voxelizer_places_the_grid_so_that_the_chair_stands(tmp_path, monkeypatch):
    ball, chair = _chair(tmp_path)
    _, a, _ = voxelize.voxelize_pair(ball, chair, 8, up_a="z", up_b="z")
    assert table_failures(a.occupancy) == []
    assert not any("rigid body" in w for w in a.mesh.warnings)
    bottom = a.occupancy[:, :, 0]
    assert bottom.sum() >= 4  # every leg reaches the lowest layer

    # without the other placements the first match stands on one leg, and says so
    monkeypatch.setattr(voxelize, "STANCE_PLACEMENTS", ())
    _, b, _ = voxelize.voxelize_pair(ball, chair, 8, up_a="z", up_b="z")
    assert "shake-table-z-" in table_failures(b.occupancy)
    assert any("falls over under its own weight" in w for w in b.mesh.warnings)


@pytest.mark.parametrize("res", [8, 12])
def test_forms_that_stand_keep_the_first_match(tmp_path, monkeypatch, res):
    ball, chair = _chair(tmp_path)
    box = tmp_path / "box.stl"
    trimesh.creation.box((2.0, 3.0, 1.5)).export(box)
    a1, b1, p1 = voxelize.voxelize_pair(ball, box, res, up_a="z", up_b="z")
    monkeypatch.setattr(voxelize, "STANCE_PLACEMENTS", ())
    a2, b2, p2 = voxelize.voxelize_pair(ball, box, res, up_a="z", up_b="z")
    assert np.array_equal(a1.occupancy, a2.occupancy) and np.array_equal(b1.occupancy, b2.occupancy)
    assert p1 == p2


def test_design_warns_and_reports_a_form_that_cannot_stand(cli, tmp_path):
    top = trimesh.creation.box(bounds=[[0, 0, 4], [4, 4, 5]])
    post = trimesh.creation.box(bounds=[[0, 0, 0], [1, 1, 4]])  # at a corner of the slab
    trimesh.boolean.union([top, post], engine="manifold").export(tmp_path / "mushroom.stl")
    trimesh.creation.box((2, 2, 5)).export(tmp_path / "box.stl")
    out = tmp_path / "out"
    r = cli(
        "design",
        tmp_path / "mushroom.stl",
        tmp_path / "box.stl",
        "--pieces",
        "3",
        "-r",
        "5",
        "--up",
        "z",
        "--quiet",
        "--time-limit",
        "60",
        "-o",
        out,
    )
    line = [x for x in r.stderr.splitlines() if "rigid body" in x]
    assert len(line) == 1 and "mushroom" in line[0] and "under its own weight" in line[0]
    report = out / ("report.json" if r.returncode == 0 else "partial/report.json")
    warnings = json.loads(report.read_text())["warnings"]
    assert [w for w in warnings if "rigid body" in w] == [line[0].split("warning: ", 1)[1]]


def test_support_sets_of_a_slab_and_a_column():
    """A 6x6 slab one voxel high stands on its rim along every direction (the
    voxels near the centre of mass are in no set); a one-voxel column 8 high
    has no voxel far enough out along any direction (it tips at 0.125 g)."""
    from dissect.solver.stance import STANCE_DIRECTIONS, sideways_g, support_sets

    slab = np.ones((6, 6, 1), bool)
    sets = support_sets(slab, sideways_g())
    assert len(sets) == STANCE_DIRECTIONS and all(len(s) for s in sets)
    assert all(not ((s[:, 0] == 2) & (s[:, 1] == 2)).any() for s in sets[:1])  # +x: not the middle
    column = np.ones((1, 1, 8), bool)
    assert not any(len(s) for s in support_sets(column, sideways_g()))
    post = np.zeros((4, 4, 3), bool)  # the slab on one corner post: nothing beyond +x +y
    post[:, :, 2] = True
    post[0, 0, :] = True
    assert not len(support_sets(post, sideways_g())[2])  # u = (cos 45, sin 45)
