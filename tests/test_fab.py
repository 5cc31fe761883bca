"""Fabrication geometry: inset solids, faces, orientation, labels, plates, profiles
and the pipeline's outputs on small procedural puzzles (no /work/shared needed)."""

import json

import manifold3d as m3
import numpy as np
import pytest
import trimesh
from engraving import engraved_image as _engraved

from dissect.core import samples
from dissect.core.errors import InputError
from dissect.core.grid import DIR_NAMES, DIR_VECTORS
from dissect.core.puzzle import from_label_grids
from dissect.fab import orient, plates, profiles
from dissect.fab.exposure import face_set
from dissect.fab.fabparams import FabParams
from dissect.fab.labels import label_text
from dissect.fab.meshio import read_3mf_objects
from dissect.fab.printjob import adjacent_pairs, fabricate
from dissect.fab.solid import SolidMesh, inset_solid, manifold_of, to_manifold

S = 5.0  # mm: small voxels keep the tests fast
NO_LABELS = FabParams(labels=False, gcode=False)


def reference_erosion(voxels, s, h):
    """Independent construction of the inset solid with manifold3d booleans:
    the union of the voxel cubes minus every non-piece voxel cube grown by h
    (erosion by a cube = complement of the dilated complement)."""
    vox = {tuple(v) for v in np.asarray(voxels).tolist()}
    cubes = [m3.Manifold.cube([s, s, s]).translate(list(np.array(v, float) * s)) for v in vox]
    solid = m3.Manifold.batch_boolean(cubes, m3.OpType.Add)
    lo, hi = np.asarray(voxels).min(0) - 1, np.asarray(voxels).max(0) + 1
    cutters = []
    for v in np.ndindex(*(hi - lo + 1)):
        v = tuple(np.array(v) + lo)
        if v not in vox:
            cutters.append(
                m3.Manifold.cube([s + 2 * h] * 3).translate(list(np.array(v, float) * s - h))
            )
    return solid - m3.Manifold.batch_boolean(cutters, m3.OpType.Add)


def random_polycube(rng, n):
    vox = {(0, 0, 0)}
    while len(vox) < n:
        v = np.array(list(vox)[rng.integers(len(vox))]) + DIR_VECTORS[rng.integers(6)]
        if (v >= 0).all():
            vox.add(tuple(v.tolist()))
    return np.array(sorted(vox))


# --------------------------------------------------------------- solids


@pytest.mark.parametrize("c", [0.0, 0.2, 0.5, 1.9])
def test_box_volume_is_analytic(c):
    vox = np.argwhere(np.ones((3, 2, 4), bool))
    mesh = inset_solid(vox, S, c / 2)
    expect = (3 * S - c) * (2 * S - c) * (4 * S - c) if c > 0 else 3 * 2 * 4 * S**3
    assert mesh.volume() == pytest.approx(expect, rel=1e-3 if c == 0 else 1e-9)
    assert to_manifold(mesh).volume() == pytest.approx(mesh.volume(), rel=1e-9)


def test_random_pieces_match_boolean_erosion():
    rng = np.random.default_rng(3)
    for n in (5, 12, 30):
        vox = random_polycube(rng, n)
        for h in (0.1, 0.45):
            mine = to_manifold(inset_solid(vox, S, h))
            ref = reference_erosion(vox, S, h)
            assert mine.volume() == pytest.approx(ref.volume(), rel=1e-9)
            # same solid: the symmetric difference is empty
            assert (mine - ref).volume() < 1e-6 and (ref - mine).volume() < 1e-6


@pytest.mark.parametrize("h", [0.0, 0.1])
def test_edge_and_corner_contacts_stay_manifold(h):
    # (0,0,0)-(1,1,0) and (1,1,1)-(2,2,2)... touch along edges or a corner only
    vox = np.array(
        [
            [0, 0, 0],
            [1, 1, 0],
            [0, 0, 1],
            [1, 0, 1],
            [1, 1, 1],
            [2, 1, 2],
            [1, 1, 2],
            [2, 2, 1],
            [2, 2, 2],
        ]
    )
    mesh = inset_solid(vox, S, h)
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)  # process merges equal positions
    assert tm.is_watertight and tm.is_winding_consistent and tm.is_volume
    # every edge of the position-welded mesh has exactly two faces: no non-manifold edge
    edges = np.sort(tm.edges, axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert set(counts.tolist()) == {2}
    assert to_manifold(mesh).genus() >= 0


def test_internal_seams_stay_solid():
    """A piece's own seams are not cut: a 2-voxel bar is one box, not two."""
    mesh = inset_solid(np.array([[0, 0, 0], [1, 0, 0]]), S, 0.25)
    assert mesh.volume() == pytest.approx((2 * S - 0.5) * (S - 0.5) ** 2)
    assert to_manifold(mesh).decompose().__len__() == 1


# ---------------------------------------------------------- faces & labels


def test_manifold_checks_hold_across_manifold3d_versions():
    """manifold3d 3.x merges in place and reports a bad mesh in status(); 4.x
    returns a merged copy and raises ManifoldError. Either way: an open mesh
    is a ValueError, and merge=True welds a cube whose faces share no vertex."""
    box = trimesh.creation.box((1, 1, 1))
    with pytest.raises(ValueError, match="not manifold"):
        to_manifold(SolidMesh(box.vertices, box.faces[:-1]))  # one triangle missing
    tris = box.vertices[box.faces].reshape(-1, 3)  # every triangle its own vertices
    mesh = m3.Mesh64(
        vert_properties=np.ascontiguousarray(tris, dtype=np.float64),
        tri_verts=np.arange(len(tris), dtype=np.uint32).reshape(-1, 3),
    )
    with pytest.raises(ValueError, match="not manifold"):
        manifold_of(mesh)
    assert manifold_of(mesh, merge=True).volume() == pytest.approx(1.0)


def test_faces_hidden_and_walls():
    p = samples.nested_cups()
    block = p.piece(1)
    fs = face_set(block, p.forms, S, 0.1)
    assert len(fs) == 2 * (3 * 2 + 3 * 3 + 2 * 3) and fs.hidden.all()  # the block is enclosed
    outer = face_set(p.piece(3), p.forms, S, 0.1)
    assert (~outer.hidden).sum() > 0 and outer.wall_mm.min() == pytest.approx(S - 0.2)


def test_label_text_disambiguates_upside_down_ids():
    assert [label_text(i) for i in (1, 6, 8, 9, 11, 16, 18, 25, 69, 86)] == [
        "1",
        "6.",
        "8",
        "9.",
        "11",
        "16.",
        "18.",
        "25",
        "69",
        "86.",
    ]


# ---------------------------------------------------------- orientation


def test_orientation_least_support_then_contact():
    # a "T" lying in the xz plane: standing on the bar's top needs support under
    # the arms; lying flat (down = -y or +y) needs none and touches most
    g = np.zeros((3, 1, 3), int)
    g[:, 0, 2] = 1
    g[1, 0, :] = 1
    vox = np.argwhere(g)
    mesh = inset_solid(vox, S, 0.1)
    st, _, ranked = orient.plan(mesh, None, 0.6, 1)
    assert DIR_NAMES[st.down] in ("+y", "-y") and st.supported_area_mm2 == 0
    by = {DIR_NAMES[r.down]: r for r in ranked}
    assert by["-z"].supported_area_mm2 > 0  # arms overhang
    assert by["+z"].supported_area_mm2 == 0 and by["+z"].bed_contact_mm2 < st.bed_contact_mm2
    R = st.rotation
    assert np.array_equal(R @ DIR_VECTORS[st.down], [0, 0, -1])


def test_label_never_under_an_overhang():
    p = samples.nested_cups()
    for piece in p.pieces:
        mesh = inset_solid(piece.voxels, S, 0.1)
        fs = face_set(piece, p.forms, S, 0.1)
        st, lab, _ = orient.plan(mesh, fs, 0.6, piece.id)
        assert lab.kind == "hidden"  # every nested-cups piece has a hidden face
        if lab.direction == st.down:  # facing the bed: then it must lie on it
            level = fs.voxel @ DIR_VECTORS[st.down]
            assert np.dot(lab.voxel, DIR_VECTORS[st.down]) == level[fs.direction == st.down].max()


# ---------------------------------------------------------- plates & profiles


def test_pack_spacing_and_bed():
    rng = np.random.default_rng(1)
    fps = [tuple(rng.uniform(5, 70, 2)) for _ in range(30)]
    slots = plates.pack(fps, (120, 100))
    sizes = [(f[1], f[0]) if s.turned else f for f, s in zip(fps, slots)]
    slots = plates.centre(slots, sizes, (126, 106))
    for k in {s.plate for s in slots}:
        on = [(s, z) for s, z in zip(slots, sizes) if s.plate == k]
        for s, (w, h) in on:
            assert 3 - 1e-6 <= s.x_mm and s.x_mm + w <= 123 + 1e-6
            assert 3 - 1e-6 <= s.y_mm and s.y_mm + h <= 103 + 1e-6
        for i, (a, (aw, ah)) in enumerate(on):
            for b, (bw, bh) in on[i + 1 :]:
                dx = max(b.x_mm - (a.x_mm + aw), a.x_mm - (b.x_mm + bw))
                dy = max(b.y_mm - (a.y_mm + ah), a.y_mm - (b.y_mm + bh))
                assert max(dx, dy) >= 5 - 1e-6
    assert max(s.plate for s in slots) <= 6
    assert plates.largest_fitting_voxel_size((10, 2, 2), (100, 100), 50, 0.2) == 10.0


def test_profiles_all_load():
    names = profiles.available()
    for need in (
        "prusa-mk4",
        "prusa-mini",
        "bambu-x1c",
        "bambu-p1s",
        "creality-ender3-v2",
        "ultimaker-2plus",
        "formlabs-form3",
    ):
        assert need in names
    for p in profiles.load_all():
        assert all(v > 0 for v in p.build_volume_mm) and p.layer_height_mm > 0
        assert 0 <= p.default_clearance_mm < 1 and p.material.density_g_cm3 > 0
    assert profiles.load("formlabs-form3").technology == "resin"
    assert profiles.load("ultimaker-2plus").material.filament_diameter_mm == 2.85
    with pytest.raises(InputError, match="valid printers: .*prusa-mk4"):
        profiles.load("prusa-mk9")


def test_bad_profile_is_named(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text('name = "x"\ntechnology = "fdm"\nbuild_volume_mm = [100, 100]\n')
    with pytest.raises(InputError, match="mine.toml: build_volume_mm"):
        profiles.load(str(p))


# ---------------------------------------------------------- the pipeline


def _glyph(text, n):
    from PIL import Image, ImageDraw, ImageFont

    from dissect.render.draw import font_path

    font = ImageFont.truetype(str(font_path()), 200)
    img = Image.new("L", (400, 300), 0)
    ImageDraw.Draw(img).text((20, 20), text, fill=255, font=font)
    return np.asarray(img) > 127


def _fit(mask, n=48):
    """Crop a binary image to its bounding box and resample to n x n."""
    from PIL import Image

    ys, xs = np.nonzero(mask)
    crop = mask[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1]
    return np.asarray(Image.fromarray(crop.astype(np.uint8) * 255).resize((n, n))) > 127


def _iou(a, b):
    return (a & b).sum() / (a | b).sum()


def engraved_image(out, man, pc, piece, n=96):
    """What the engraving looks like seen from outside its face (tests/engraving.py)."""
    s = man["voxel_size_mm"]
    return _engraved(out / pc["file"], pc, piece.voxels, (s, s, s), man["clearance_mm"], n)


@pytest.fixture(scope="module")
def cups_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fab") / "cups"
    puzzle = samples.nested_cups(voxel_size_mm=S)
    calls = []
    man = fabricate(
        puzzle,
        "prusa-mk4",
        out,
        FabParams(clearance_mm=0.3, gcode=False),
        progress=lambda d, t, n: calls.append((d, t, n)),
    )
    return out, man, puzzle, calls


@pytest.mark.slow
def test_outputs_exist_and_manifest(cups_run):
    out, man, puzzle, calls = cups_run
    names = sorted(p.name for p in (out / "pieces").iterdir())
    assert names == ["piece_01.stl", "piece_02.stl", "piece_03.stl"]
    assert sorted(p.name for p in (out / "assembled").iterdir()) == ["cups_a.3mf", "cups_b.3mf"]
    assert (out / "plate_1.3mf").is_file() and json.loads(
        (out / "manifest.json").read_text()
    ) == man
    assert man["clearance_mm"] == 0.3 and man["voxel_size_mm"] == S and man["totals"]["pieces"] == 3
    assert [p["id"] for p in man["pieces"]] == [1, 2, 3]
    for p in man["pieces"]:
        assert p["mass_g"] == pytest.approx(p["volume_mm3"] * 1.24 / 1000, abs=0.01)
        assert p["supported_area_mm2"] == 0 and p["bed_contact_mm2"] > 0
    assert calls and calls[-1][0] == calls[-1][1]  # progress reached its total
    assert all(pl["gcode"] is None for pl in man["plates"])


@pytest.mark.slow
def test_meshes_watertight_with_expected_volume(cups_run):
    out, man, puzzle, _ = cups_run
    h = man["clearance_mm"] / 2
    for pc in man["pieces"]:
        mesh = trimesh.load(out / pc["file"])
        assert mesh.is_watertight and mesh.is_winding_consistent
        assert mesh.volume == pytest.approx(pc["volume_mm3"], rel=1e-5)
        # the inset solid's analytic volume = exported volume + what the label removed
        analytic = reference_erosion(puzzle.piece(pc["id"]).voxels, S, h).volume()
        assert pc["volume_mm3"] + pc["label"]["removed_mm3"] == pytest.approx(analytic, rel=1e-5)


@pytest.mark.slow
def test_clearance_in_assembled_forms(cups_run):
    out, man, puzzle, _ = cups_run
    c = man["clearance_mm"]
    for k, form in enumerate(puzzle.forms):
        objs = {
            name: to_manifold(m)
            for name, m in read_3mf_objects(out / f"assembled/{form.name}.3mf").items()
        }
        assert sorted(objs) == ["piece_01", "piece_02", "piece_03"]
        gaps = [
            objs[f"piece_{a:02d}"].min_gap(objs[f"piece_{b:02d}"], 5.0)
            for a, b in adjacent_pairs(form.labels)
        ]
        assert len(gaps) == 3 and min(gaps) >= c - 1e-3
        assert min(gaps) == pytest.approx(c, abs=1e-3)  # mating faces are exactly c apart
        assert man["checks"]["min_gap_mm"][form.name] == pytest.approx(c, abs=1e-3)
        # each assembled piece sits where its voxels are, and is the exported solid
        vols = {f"piece_{p['id']:02d}": p["volume_mm3"] for p in man["pieces"]}
        assert all(o.volume() == pytest.approx(vols[n], rel=1e-5) for n, o in objs.items())
        for p in puzzle.pieces:
            lo = (p.placed(k).min(0)) * S
            assert np.allclose(objs[f"piece_{p.id:02d}"].bounding_box()[:3], lo + c / 2, atol=1e-4)


@pytest.mark.slow
def test_labels_engraved_and_readable(cups_run):
    out, man, puzzle, _ = cups_run
    for pc in man["pieces"]:
        lab = pc["label"]
        assert lab["kind"] == "hidden" and lab["text"] == str(pc["id"]) and lab["removed_mm3"] > 0
        img = engraved_image(out, man, pc, puzzle.piece(pc["id"]))
        assert img.mean() > 0.03  # material removed on the label face
        got, want = _fit(img), _fit(_glyph(lab["text"], 48))
        right = _iou(got, want)
        if pc["id"] in (2, 3):  # asymmetric digits: mirror and turn differ
            assert right > 0.6, right
            assert right > _iou(got, want[:, ::-1]) + 0.15  # not mirrored
            assert right > _iou(got, want[::-1, ::-1]) + 0.15  # not upside down


@pytest.mark.slow
def test_plates_inside_bed(cups_run):
    out, man, _, _ = cups_run
    X, Y, Z = man["build_volume_mm"]
    m = man["bed_margin_mm"]
    for pl in man["plates"]:
        objs = read_3mf_objects(out / pl["file"])
        assert sorted(objs) == sorted(f"piece_{i:02d}" for i in pl["pieces"])
        boxes = []
        for name, mesh in objs.items():
            lo, hi = mesh.vertices.min(0), mesh.vertices.max(0)
            assert lo[0] >= m - 1e-6 and lo[1] >= m - 1e-6 and abs(lo[2]) < 1e-6
            assert hi[0] <= X - m + 1e-6 and hi[1] <= Y - m + 1e-6 and hi[2] <= Z
            boxes.append((lo, hi))
            pc = next(p for p in man["pieces"] if f"piece_{p['id']:02d}" == name)
            assert np.allclose(lo[:2], pc["position_mm"][:2], atol=1e-3)
        for i, (alo, ahi) in enumerate(boxes):
            for blo, bhi in boxes[i + 1 :]:
                sep = max(blo[0] - ahi[0], alo[0] - bhi[0], blo[1] - ahi[1], alo[1] - bhi[1])
                assert sep >= 5 - 1e-6


@pytest.mark.slow
def test_same_input_same_manifest_and_clearance_changes_meshes(cups_run, tmp_path):
    out, man, puzzle, _ = cups_run
    again = fabricate(puzzle, "prusa-mk4", tmp_path / "a", FabParams(clearance_mm=0.3, gcode=False))
    assert (tmp_path / "a/manifest.json").read_bytes() == (out / "manifest.json").read_bytes()
    assert (tmp_path / "a/plate_1.3mf").read_bytes() == (out / "plate_1.3mf").read_bytes()
    other = fabricate(
        puzzle, "prusa-mk4", tmp_path / "b", FabParams(clearance_mm=0.5, labels=False, gcode=False)
    )
    assert (tmp_path / "b/pieces/piece_01.stl").read_bytes() != (
        out / "pieces/piece_01.stl"
    ).read_bytes()
    assert other["checks"]["min_gap_mm"]["cups_a"] == pytest.approx(0.5, abs=1e-3)
    assert other["pieces"][0]["label"] is None and again == man


def test_many_plates_and_rotated_forms(tmp_path):
    """Six slabs (3 forms, the 2nd and 3rd rotated) on a small bed: several
    plates, every piece on one, nothing beyond the bed."""
    small = tmp_path / "tiny.toml"
    small.write_text(
        (profiles.PRINTERS_DIR / "prusa-mini.toml")
        .read_text()
        .replace("[180, 180, 180]", "[60, 45, 40]")
    )
    g = samples.slabs_grid(6, 6)
    puzzle = samples.make_puzzle(g, None, "slabs", forms=3, voxel_size_mm=S)
    man = fabricate(puzzle, str(small), tmp_path / "o", NO_LABELS)
    assert man["totals"]["plates"] >= 2
    assert sorted(i for pl in man["plates"] for i in pl["pieces"]) == [1, 2, 3, 4, 5, 6]
    for pl in man["plates"]:
        for mesh in read_3mf_objects(tmp_path / "o" / pl["file"]).values():
            assert (
                mesh.vertices[:, 0].max() <= 60 - 3 + 1e-6
                and mesh.vertices[:, 1].max() <= 45 - 3 + 1e-6
            )
    assert set(man["checks"]["min_gap_mm"]) == {"slabs_a", "slabs_b", "slabs_c"}


def test_piece_too_big_names_it_and_a_voxel_size(tmp_path):
    g = np.ones((8, 2, 2), int)
    g[4:] = 2
    puzzle = from_label_grids([g], ["bar"], voxel_size_mm=10.0)
    with pytest.raises(
        InputError,
        match=r"piece \d .*does not fit the build volume of Original Prusa MINI\+"
        r".*`voxel_size_mm` 45 or less fits every piece",
    ):
        fabricate(
            puzzle,
            "prusa-mini",
            tmp_path / "o",
            FabParams(voxel_size_mm=60, labels=False, gcode=False),
        )
    assert not (tmp_path / "o").exists()


def test_bed_label_and_supports_when_nothing_is_hidden(tmp_path):
    """Two pieces that never touch have no hidden face: the label goes on the
    bed face and reads correctly from outside (mirrored seen from above). A
    3D cross needs support however it lies, and its plate says so."""
    g = np.zeros((8, 3, 3), int)
    g[0:3, 0:2, 0] = 1
    g[6, 1, 1] = 2  # piece 2: a jack, a cube with six arms
    for d in DIR_VECTORS:
        g[tuple(np.array([6, 1, 1]) + d)] = 2
    puzzle = from_label_grids([g], ["apart"], voxel_size_mm=S)
    out = tmp_path / "o"
    man = fabricate(puzzle, "prusa-mk4", out, FabParams(gcode=False))
    two = man["pieces"][1]
    assert man["pieces"][0]["label"]["kind"] == "bed" and two["label"]["kind"] == "bed"
    assert man["pieces"][0]["supported_area_mm2"] == 0
    img = engraved_image(out, man, two, puzzle.piece(2))
    got, want = _fit(img), _fit(_glyph("2", 48))
    assert _iou(got, want) > 0.6 and _iou(got, want) > _iou(got, want[:, ::-1]) + 0.15
    assert two["supported_area_mm2"] > 0
    assert man["plates"][0]["supports"] is True
    from dissect.fab.slicer import make_ini

    ini = make_ini(profiles.load("prusa-mk4"), True)
    assert "support_material = 1" in ini and "support_material_auto = 1" in ini


def test_rerun_removes_files_of_the_earlier_run(tmp_path):
    """A re-run into the same directory leaves no plate of the earlier run behind."""
    small = tmp_path / "tiny.toml"
    small.write_text(
        (profiles.PRINTERS_DIR / "prusa-mini.toml")
        .read_text()
        .replace("[180, 180, 180]", "[60, 45, 40]")
    )
    puzzle = samples.make_puzzle(samples.slabs_grid(6, 6), None, "slabs", voxel_size_mm=S)
    out = tmp_path / "o"
    first = fabricate(puzzle, str(small), out, NO_LABELS)
    assert first["totals"]["plates"] >= 2
    (out / "notes.txt").write_text("mine")
    second = fabricate(puzzle, "prusa-mk4", out, NO_LABELS)
    assert second["totals"]["plates"] == 1
    assert sorted(p.name for p in out.glob("plate_*")) == ["plate_1.3mf"]
    assert not (out / "notes.txt").exists()  # the folder is replaced whole (issue 18)


def test_assembled_file_names_are_safe_and_unique():
    from dissect.fab.printjob import assembled_names

    assert assembled_names(["cups a", "cups_a", "../x", "kitten"]) == {
        "cups a": "assembled/cups_a.3mf",
        "cups_a": "assembled/cups_a_2.3mf",
        "../x": "assembled/x.3mf",
        "kitten": "assembled/kitten.3mf",
    }
