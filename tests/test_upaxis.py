"""`up = "auto"` (solver/upaxis.py) on procedural meshes, and a given axis as before auto."""

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from dissect.core.errors import InputError
from dissect.core.puzzle import Form
from dissect.render.preview import _title
from dissect.solver import upaxis
from dissect.solver.voxelize import load_mesh, voxelize_one, voxelize_pair

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
LBLOCK, BOX = "examples/lblock.stl", "examples/box.stl"  # as the goldens were made (cwd ROOT)


def _l_plate(thickness=0.2):
    """An L (legs 3 x 1 and 1 x 2 in the y-z plane) `thickness` thick along x:
    as written it stands on a thin edge (y or z up); its large faces are +-x."""
    foot = trimesh.creation.box((thickness, 3, 1))
    foot.apply_translation((0, 1.5, 0.5))
    leg = trimesh.creation.box((thickness, 1, 2))
    leg.apply_translation((0, 0.5, 2))
    return trimesh.boolean.union([foot, leg], engine="manifold")


def test_thin_plate_on_its_edge_is_laid_on_its_large_face(tmp_path):
    p = tmp_path / "plate.stl"
    trimesh.creation.box((0.1, 2, 2)).export(p)  # standing on an edge whichever of z, y is up
    m = voxelize_one(p, resolution=20, up="auto")
    up = m.mesh.up
    # +x and -x tie (the plate is symmetric): TIE_ORDER takes x before -x
    assert (up.axis, up.rule) == ("x", "most stable")
    assert up.toppling_g["+z"] < upaxis.STANDS_G and up.toppling_g["+y"] < upaxis.STANDS_G
    assert up.toppling_g["+x"] == up.toppling_g["-x"] > 1
    nx, ny, nz = m.occupancy.shape
    assert nz <= 2 and nx == ny == 20  # a voxel or two high: lying on its large face


def test_l_plate_obj_is_laid_flat(tmp_path):
    p = tmp_path / "ell.obj"
    _l_plate().export(p)
    mesh, info = load_mesh(p, "auto")
    assert info.up.axis in ("x", "-x") and info.up.rule == "most stable"
    ext = mesh.extents
    assert ext[2] == pytest.approx(0.2 / 4)  # thickness up (loading scales 4 -> 1)


def test_usual_axis_kept_when_the_shape_stands_on_it(tmp_path):
    box = trimesh.creation.box((1, 2, 3))
    for ext, axis in (("stl", "z"), ("ply", "z"), ("off", "z"), ("obj", "y")):
        p = tmp_path / f"box.{ext}"
        box.export(p)
        up = load_mesh(p, "auto")[1].up
        assert (up.axis, up.rule) == (axis, "usual"), ext
    # an OBJ plate 0.2 deep in z: on its thin edge with y up, so its next usual axis, z
    p = tmp_path / "tile.obj"
    trimesh.creation.box((2, 3, 0.2)).export(p)
    up = load_mesh(p, "auto")[1].up
    assert (up.axis, up.rule) == ("z", "usual") and up.toppling_g["+y"] < upaxis.STANDS_G


def test_gltf_is_read_as_y_up(tmp_path):
    # as +Y up whatever the shape: this one stands better on z (it is 0.2 deep in y)
    p = tmp_path / "slab.glb"
    trimesh.Scene([trimesh.creation.box((2, 0.2, 3))]).export(p)
    m = voxelize_one(p, resolution=15, up="auto")
    assert (m.mesh.up.axis, m.mesh.up.rule) == ("y", "format")
    nx, ny, nz = m.occupancy.shape
    assert nz <= 2 and (nx, ny) == (10, 15)  # the file's y (0.2) is now the grid's z
    src = m.source()
    assert src["up"] == "y" and src["up_auto"]["rule"] == "format"
    assert "glb" in src["up_auto"]["why"]


def test_ties_and_repeat_runs_are_deterministic(tmp_path):
    p = tmp_path / "cube.ply"
    trimesh.creation.box((1, 1, 1)).export(p)
    ups = [load_mesh(p, "auto")[1].up for _ in range(2)]
    assert ups[0] == ups[1] and ups[0].axis == "z"  # stands on its usual z
    # with no usual axis every face ties: TIE_ORDER's first, z
    mesh = load_mesh(p, "z")[0]
    assert upaxis.resolve_up(mesh, ".none", "auto").axis == "z"


def test_given_axis_adds_nothing_to_source(tmp_path):
    p = tmp_path / "box.stl"
    trimesh.creation.box((1, 2, 3)).export(p)
    m = voxelize_one(p, resolution=6, up="z")
    assert m.mesh.up == upaxis.UpChoice("z") and not m.mesh.up.auto
    assert set(m.source()) == {"mesh", "pitch", "transform", "rule"}
    a, b, _ = voxelize_pair(p, p, 6, up_a="auto", up_b="-y")
    assert a.source()["up"] == "z" and "up" not in b.source()
    assert b.occupancy.shape[2] == 4  # b's -y side (2) up
    with pytest.raises(InputError, match="`up_b` 'w' is not an axis"):
        voxelize_pair(p, p, 6, up_a="auto", up_b="w")


def test_overview_title_names_the_up_axis():
    f = Form("kitten", np.ones((1, 1, 1), np.int32), source={"up": "y", "up_auto": {}})
    assert _title(f) == "kitten  (up: mesh +y, auto)"
    assert _title(Form("cup", np.ones((1, 1, 1), np.int32), source={"up": "-z"})) == (
        "cup  (up: mesh -z)"
    )
    assert _title(Form("box", np.ones((1, 1, 1), np.int32))) == "box"


def _same_as_before_auto(path: Path, golden: Path) -> None:
    """puzzle.json byte for byte as made before auto (tests/data/README.md), but for the version."""
    from dissect import __version__

    want = golden.read_text().replace('"tool_version": "0.1.0"', f'"tool_version": "{__version__}"')
    assert path.read_text() == want


def test_interlock_up_z_is_byte_identical_to_before_auto(tmp_path, cli):
    out = tmp_path / "i"
    r = cli("interlock", LBLOCK, "--pieces", 3, "-r", 6, "--up", "z", "--quiet", "-o", out)
    assert r.returncode == 0, r.stderr
    _same_as_before_auto(out / "puzzle.json", DATA / "upz_lblock_interlock.json")
    # the default (auto) takes z for this STL and says so in the form's source
    out2 = tmp_path / "a"
    r = cli("interlock", LBLOCK, "--pieces", 3, "-r", 6, "-o", out2)
    assert r.returncode == 0, r.stderr
    assert "up of lblock: +z (auto: stands on its usual stl axis" in r.stdout
    src = json.loads((out2 / "puzzle.json").read_text())["forms"][0]["source"]
    assert src["up"] == "z" and src["up_auto"]["rule"] == "usual"


@pytest.mark.slow
def test_design_up_z_is_byte_identical_to_before_auto(tmp_path, cli):
    out = tmp_path / "d"
    args = ["--pieces", 4, "-r", 8, "--seed", 0, "--time-limit", 300, "--quiet"]
    r = cli("design", LBLOCK, BOX, "--up-a", "z", "--up-b", "z", *args, "-o", out)
    assert r.returncode == 0, r.stderr
    _same_as_before_auto(out / "puzzle.json", DATA / "upz_lblock_box_design.json")
    # the default: auto picks z for both STL files, so the same puzzle, but for the
    # forms' source (up, up_auto) and meta's up (as asked: auto)
    out2 = tmp_path / "a"
    r = cli("design", LBLOCK, BOX, *args[:-1], "-o", out2)
    assert r.returncode == 0, r.stderr
    assert "up of lblock: +z (auto: stands on its usual stl axis" in r.stdout
    assert "up of box: +z (auto:" in r.stdout
    auto = json.loads((out2 / "puzzle.json").read_text())
    before = json.loads((out / "puzzle.json").read_text())
    assert auto["meta"].pop("up") == ["auto", "auto"] and before["meta"].pop("up") == ["z", "z"]
    for f in auto["forms"]:
        assert f["source"].pop("up") == "z" and f["source"].pop("up_auto")["rule"] == "usual"
    assert auto == before
    report = json.loads((out2 / "report.json").read_text())
    assert [(u["form"], u["axis"], u["rule"]) for u in report["up"]] == [
        ("lblock", "+z", "usual"),
        ("box", "+z", "usual"),
    ]


def test_build_summary_prints_the_axes_auto_chose():
    from types import SimpleNamespace

    from dissect.cli.cmd_build import summary

    up = [
        {"form": "a", "rule": "usual", "line": "up of a: +y (auto: stands on its usual obj axis)"},
        {"form": "b", "rule": "given", "line": "up of b: +z (given)"},
    ]
    res = SimpleNamespace(
        puzzle=None, report={"up": up}, sim=None, manifest=None, count=None, seconds={}
    )
    text = summary(res)
    assert "up of a: +y (auto: stands on its usual obj axis)" in text and "up of b" not in text


def test_voxelize_cli_prints_the_chosen_axis(tmp_path, cli):
    p = tmp_path / "plate.stl"
    trimesh.creation.box((0.1, 2, 2)).export(p)
    r = cli("voxelize", p, "-r", 10, "-o", tmp_path / "v")
    assert r.returncode == 0, r.stderr
    assert "up of plate: +x (auto: the most stable pose (tips at 20.00 g))" in r.stdout
    src = json.loads((tmp_path / "v" / "voxelization.json").read_text())["forms"][0]["source"]
    assert src["up"] == "x" and src["up_auto"]["toppling_g"]["+x"] == 20.0
    r = cli("voxelize", p, "-r", 10, "--up", "z", "-o", tmp_path / "w")
    assert r.returncode == 0 and "up of plate: +z (given)" in r.stdout
    r = cli("voxelize", p, "-r", 10, "--up", "w", "-o", tmp_path / "x")
    assert r.returncode == 2 and "auto, x, y, z" in r.stderr and not (tmp_path / "x").exists()
