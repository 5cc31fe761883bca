"""The voxelizer on procedural meshes: membership rule, equal counts, noticeability, bad input."""

import json

import numpy as np
import pytest
import trimesh

from dissect.core.errors import InputError
from dissect.solver.voxelize import voxelize_one, voxelize_pair


@pytest.fixture
def meshes(tmp_path):
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    paths = {}
    for name, m, ext in (
        ("box", box, "stl"),
        ("sphere", sphere, "ply"),
        ("box_off", box, "off"),
        ("sphere_obj", sphere, "obj"),
    ):
        p = tmp_path / f"{name}.{ext}"
        m.export(p)
        paths[name] = p
    # a scene of two touching boxes as GLB: must be merged into one solid
    a = trimesh.creation.box((1, 1, 1))
    b = trimesh.creation.box((1, 1, 1))
    b.apply_translation((1.0, 0, 0))
    scene = trimesh.Scene([a, b])
    p = tmp_path / "two.glb"
    scene.export(p)
    paths["two"] = p
    return paths


def test_box_exact(meshes):
    m = voxelize_one(meshes["box"], resolution=6)
    assert m.occupancy.shape == (2, 4, 6) and m.voxels == 48
    # grid-aligned faces: exposed voxels are fully inside the mesh
    assert np.allclose(m.noticeability[m.occupancy], 1.0)
    assert m.boundary_voxels == 48


def test_box_interior_noticeability_zero(meshes):
    m = voxelize_one(meshes["box"], resolution=12)
    from dissect.core.grid import interior

    inner = interior(m.occupancy)
    assert inner.sum() > 0 and np.all(m.noticeability[inner] == 0)


def test_sphere_volume_and_noticeability(meshes):
    m = voxelize_one(meshes["sphere"], resolution=16)
    pitch = m.pitch
    vol = m.voxels * pitch**3
    assert vol == pytest.approx(trimesh.creation.icosphere(4).volume, rel=0.05)
    # noticeability against a fine (16^3 samples) estimate of the inside fraction
    idx = np.argwhere(m.noticeability > 0)
    inv = np.linalg.inv(m.transform)
    s = 16
    sub = (np.stack(np.meshgrid(*[np.arange(s)] * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5) / s
    pts = (idx[:, None, :] + sub[None]).reshape(-1, 3)
    world = pts @ inv[:3, :3].T + inv[:3, 3]
    ref = (np.linalg.norm(world, axis=1) <= 0.999).reshape(len(idx), -1).mean(1)
    err = np.abs(m.noticeability[tuple(idx.T)] - ref)
    assert err.mean() < 0.05 and err.max() < 0.25


def test_pair_counts_match_within_5_percent(meshes):
    a, b, params = voxelize_pair(meshes["box"], meshes["sphere"], resolution=16)
    assert max(a.occupancy.shape + b.occupancy.shape) <= 17
    assert abs(a.voxels - b.voxels) / a.voxels <= 0.05
    assert params["count_difference"] <= 0.05
    # one pitch: the box's longest side (3 units) sets it
    assert params["pitch"] == pytest.approx(3.0 / 16)


def test_up_axis(meshes):
    m = voxelize_one(meshes["box"], resolution=6, up="y")  # box is 1 x 2 x 3
    assert m.occupancy.shape[2] == 4  # its y side now points up
    m = voxelize_one(meshes["box"], resolution=6, up="-x")
    assert m.occupancy.shape[2] == 2
    with pytest.raises(InputError, match="not an axis"):
        voxelize_one(meshes["box"], resolution=6, up="w")


def test_formats_and_scene_merge(meshes):
    assert voxelize_one(meshes["box_off"], resolution=6).voxels == 48
    assert voxelize_one(meshes["sphere_obj"], resolution=8).voxels > 0
    two = voxelize_one(meshes["two"], resolution=8)
    assert two.occupancy.shape == (8, 4, 4) and two.voxels == 128


def test_hole_is_repaired_with_warning(tmp_path):
    box = trimesh.creation.box((1, 1, 1))
    holed = trimesh.Trimesh(box.vertices, box.faces[:-1])  # one triangle missing
    p = tmp_path / "holed.stl"
    holed.export(p)
    m = voxelize_one(p, resolution=8)
    assert m.voxels == 512
    assert not m.mesh.watertight_as_loaded and m.mesh.watertight
    assert "filled holes" in m.mesh.repaired


@pytest.mark.parametrize(
    "case", ["empty", "garbage", "flat", "open_sheet", "res_low", "res_high", "missing", "suffix"]
)
def test_bad_input_exits_2_and_writes_nothing(tmp_path, cli, meshes, case):
    out = tmp_path / "out"
    res = 8
    if case == "empty":
        p = tmp_path / "e.obj"
        p.write_text("")
    elif case == "garbage":
        p = tmp_path / "g.stl"
        p.write_bytes(b"this is not a mesh at all\x00\x01" * 10)
    elif case == "flat":
        p = tmp_path / "flat.obj"
        trimesh.Trimesh(
            [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]]
        ).export(p)
    elif case == "open_sheet":
        # a hemisphere shell: an open surface whose inside is undefined
        s = trimesh.creation.icosphere(3)
        keep = s.triangles_center[:, 2] > 0
        p = tmp_path / "half.ply"
        trimesh.Trimesh(s.vertices, s.faces[keep]).export(p)
    elif case == "missing":
        p = tmp_path / "nope.obj"
    elif case == "suffix":
        p = tmp_path / "x.txt"
        p.write_text("v 0 0 0")
    else:
        p = meshes["box"]
        res = 3 if case == "res_low" else 65
    r = cli("voxelize", p, "--resolution", res, "-o", out)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if "warning" not in ln]
    assert len(lines) == 1 and "error" in lines[0], r.stderr
    assert not out.exists()


def test_cli_writes_outputs_and_json(tmp_path, cli, meshes):
    out = tmp_path / "vox"
    r = cli("voxelize", meshes["box"], meshes["sphere"], "-r", "10", "--json", "-o", out)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert set(rep) == {"pitch", "forms"}
    assert [f["name"] for f in rep["forms"]] == ["box", "sphere"]
    for f in rep["forms"]:
        assert set(f) == {"name", "dims", "voxels", "boundary_voxels"}
        data = np.load(out / f"{f['name']}.npz")
        assert data["occupancy"].sum() == f["voxels"]
        assert (out / f"{f['name']}.png").stat().st_size > 1000
    detail = json.loads((out / "voxelization.json").read_text())
    assert detail["parameters"]["count_difference"] <= 0.05
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left
