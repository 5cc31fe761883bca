"""A planar puzzle's printed tiles of a thickness of their own (FabParams.tile_thickness_mm,
`dissect fab --tile-thickness`): solids as thick as asked less the clearance, closed,
their ids engraved on a flat face at the full cell's size; the default stays one voxel."""

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
import trimesh
from engraving import engraved_image

from dissect.core.errors import InputError
from dissect.core.puzzle import from_label_grids
from dissect.fab import profiles
from dissect.fab.fabparams import FabParams, settle
from dissect.fab.meshio import read_3mf_objects
from dissect.fab.printjob import fabricate

S, C, T = 8.0, 0.2, 3.0  # cell edge, clearance, tile thickness (mm)


def _tab_puzzle():
    """4 x 3 cells, two tiles: piece 2 reaches into piece 1 by a tab and leaves along +x."""
    g = np.zeros((4, 3, 1), np.int32)
    g[:2, :, 0], g[2:, :, 0] = 1, 2
    g[1, 1, 0] = 2
    pz = from_label_grids([g, g], ["a", "b"], voxel_size_mm=S, disassembly=[[(2, "+x")]] * 2)
    pz.extra["motion"] = "planar"
    return pz


def _fab(tmp_path, name, **kw):
    out = tmp_path / name
    man = fabricate(_tab_puzzle(), "prusa-mk4", out, FabParams(clearance_mm=C, gcode=False, **kw))
    return out, man


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tiles")
    return _fab(tmp, "default"), _fab(tmp, "t3", tile_thickness_mm=T), tmp


def _glyph_iou(img, text, mirror=False):
    from PIL import Image, ImageDraw, ImageFont

    from dissect.render.draw import font_path

    font = ImageFont.truetype(str(font_path()), 200)
    g = Image.new("L", (400, 300), 0)
    ImageDraw.Draw(g).text((20, 20), text, fill=255, font=font)

    def fit(mask):
        ys, xs = np.nonzero(mask)
        crop = mask[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1].astype(np.uint8) * 255
        return np.asarray(Image.fromarray(crop).resize((48, 48))) > 127

    a, b = fit(img), fit(np.asarray(g) > 127)
    if mirror:
        b = b[:, ::-1]
    return (a & b).sum() / (a | b).sum()


def _engraving(out, pc, voxels):
    """The piece's STL sampled on its label face at half the depth, seen from outside."""
    return engraved_image(out / pc["file"], pc, voxels, (S, S, T), C)


def test_tiles_are_as_thick_as_asked_closed_and_labelled(runs):
    (_, base), (out, man), _ = runs
    pz = _tab_puzzle()
    assert man["tile_thickness_mm"] == T and "tile_thickness_mm" not in base
    for pc, pb in zip(man["pieces"], base["pieces"]):
        mesh = trimesh.load(out / pc["file"])
        assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
        ext = mesh.extents
        assert np.isclose(ext.min(), T - C, atol=1e-6)  # lying flat: the tile's thickness
        assert np.isclose(pc["size_mm"][2], T - C) and np.isclose(pb["size_mm"][2], S - C)
        assert np.allclose(sorted(ext)[1:], sorted(pb["size_mm"])[1:], atol=1e-6)  # same outline
        lab = pc["label"]
        # on a flat face, full size (not squashed to the 3 mm side wall) and full depth
        assert lab["direction"] in ("+z", "-z") and lab["removed_mm3"] > 0
        assert lab["height_mm"] == pb["label"]["height_mm"] and lab["depth_mm"] == 0.6
        img = _engraving(out, pc, pz.piece(pc["id"]).voxels)
        assert img.mean() > 0.03
        right = _glyph_iou(img, lab["text"])
        assert right > 0.6, right
        if lab["text"] == "2":  # asymmetric: reads the right way round
            assert right > _glyph_iou(img, "2", mirror=True) + 0.15
    # volume: the inset outline extruded to T - C, less the label (cells of S - C ... exact
    # for this test's tiles from the default run, whose solids are S - C thick)
    for pc, pb in zip(man["pieces"], base["pieces"]):
        full_t = pc["volume_mm3"] + pc["label"]["removed_mm3"]
        full_s = pb["volume_mm3"] + pb["label"]["removed_mm3"]
        assert np.isclose(full_t / (T - C), full_s / (S - C), rtol=1e-3)


def test_assembled_tiles_lie_in_the_slab_with_the_clearance(runs):
    _, (out, man), _ = runs
    assert all(g is not None and g >= C - 1e-3 for g in man["checks"]["min_gap_mm"].values())
    for f in man["forms"]:
        for mesh in read_3mf_objects(out / f["file"]).values():
            z = mesh.vertices[:, 2]
            assert np.isclose(z.min(), C / 2) and np.isclose(z.max(), T - C / 2)


def test_default_is_one_voxel_and_a_voxel_thick_tile_the_same_files(runs):
    (base_out, base), _, tmp = runs
    out, man = _fab(tmp, "t8", tile_thickness_mm=S)  # as thick as a voxel: today's solids
    names = [p["file"] for p in base["pieces"]] + ["plate_1.3mf"]
    names += [f["file"] for f in base["forms"]]
    for name in names:
        assert (out / name).read_bytes() == (base_out / name).read_bytes(), name
    man.pop("tile_thickness_mm")
    assert json.dumps(man, sort_keys=True) == json.dumps(base, sort_keys=True)
    with zipfile.ZipFile(base_out / "plate_1.3mf") as z:
        assert z.testzip() is None


def test_tile_thickness_refused_where_it_makes_no_sense(tmp_path, cli):
    printer = profiles.load("prusa-mk4")
    with pytest.raises(InputError, match="tile_thickness_mm.*planar puzzles"):
        settle(FabParams(tile_thickness_mm=T), S, printer, planar=False)
    with pytest.raises(InputError, match="half the `tile_thickness_mm`"):
        settle(FabParams(tile_thickness_mm=1.0, clearance_mm=0.5), S, printer, planar=True)
    with pytest.raises(InputError, match="label_depth_mm"):
        settle(FabParams(tile_thickness_mm=1.0), S, printer, planar=True)
    with pytest.raises(InputError, match="tile_thickness_mm"):
        FabParams(tile_thickness_mm=0.0)
    from dissect.fab import calibrate

    with pytest.raises(InputError, match="tile_thickness_mm.*not tiles"):
        calibrate("prusa-mk4", tmp_path / "cal", FabParams(tile_thickness_mm=T))
    path = Path(__file__).parent / "data" / "designed_cube5_8mm.json"  # a spatial puzzle
    r = cli("fab", path, "--printer", "prusa-mk4", "--tile-thickness", "3", "-o", tmp_path / "o")
    assert r.returncode == 2 and not (tmp_path / "o").exists()
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and "--tile-thickness" in err[0] and "planar" in err[0], err
    r = cli(
        "build",
        "examples/box.stl",
        "examples/lblock.stl",
        "--pieces",
        "4",
        "--printer",
        "prusa-mk4",
        "--tile-thickness",
        "3",
        "-o",
        tmp_path / "b",
    )
    assert r.returncode == 2 and not (tmp_path / "b").exists()  # refused before the design
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and "--tile-thickness" in err[0] and "box.stl is a mesh" in err[0], err
