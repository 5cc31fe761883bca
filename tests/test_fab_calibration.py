"""`dissect fab --calibration`: the fit calibration print (fab.calibration). Its
solids are watertight and on one plate inside the bed, calibration.json agrees
with the written meshes, bad input exits 2 with one line and nothing written,
and the output folder is swapped in whole."""

import contextlib
import io
import json
import shutil
import subprocess

import numpy as np
import pytest
import trimesh

from dissect.cli import main
from dissect.core import fitcal
from dissect.fab import calibration, profiles
from dissect.fab.fabparams import FabParams
from dissect.fab.meshio import read_3mf_objects
from dissect.fab.solid import MIN_INSET_MM, to_manifold


def run(*argv):
    """`dissect ARGV` in-process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def tree(folder):
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


@pytest.fixture(scope="module")
def cal(tmp_path_factory):
    out = tmp_path_factory.mktemp("cal") / "cal"
    calls = []
    doc = calibration.calibrate(
        "prusa-mk4", out, FabParams(gcode=False), progress=lambda d, t, n: calls.append((d, t, n))
    )
    return out, doc, calls


# ------------------------------------------------------------------ plain parts


def test_clearances_around_the_one_asked_for():
    assert calibration.clearances(0.2) == [0.15, 0.2, 0.25, 0.3]
    assert calibration.clearances(0.02) == [0.0, 0.02, 0.07, 0.12]  # clamped below at 0
    assert calibration.clearances(0.0) == [0.0, 0.05, 0.1]
    assert calibration.clearances(0.125) == [0.075, 0.125, 0.175, 0.225]


def test_engraved_text_is_hundredths():
    assert [calibration.clearance_text(c) for c in (0.15, 0.2, 0.3, 0.0, 0.075)] == [
        "15",
        "20",
        "30",
        "0",
        "7.5",
    ]
    assert calibration.clearance_text(0.06) == "6."  # 6 and 9 told apart, as fab's ids


# ------------------------------------------------------------------ the print


@pytest.mark.slow
def test_outputs_and_document(cal):
    out, doc, calls = cal
    assert sorted(p.name for p in out.iterdir()) == [
        "calibration.json",
        "calibration.md",
        "pieces",
        "plate_1.3mf",
    ]
    assert json.loads((out / "calibration.json").read_text()) == doc
    assert doc["printer"] == "prusa-mk4" and doc["clearance_mm"] == 0.2
    assert doc["clearances_mm"] == [0.15, 0.2, 0.25, 0.3]
    assert doc["friction"] == 0.25 and "friction * clamped_area_mm2" in doc["formula"]
    assert [p["clearance_mm"] for p in doc["pegs"]] == doc["clearances_mm"]
    assert [p["label"] for p in doc["pegs"]] == ["15", "20", "25", "30"]
    assert len(doc["plates"]) == 1 and doc["plates"][0]["gcode"] is None
    assert sorted(p.name for p in (out / "pieces").iterdir()) == sorted(
        f"{o['name']}.stl" for o in doc["objects"]
    )
    assert calls and calls[-1][0] == calls[-1][1]
    md = (out / "calibration.md").read_text()
    for text in ("0.00981", "400 mm^2", "306 g", "--fit-pressure", "fit_pressure_kpa", "| 25 |"):
        assert text in md, text


@pytest.mark.slow
def test_solids_watertight_on_one_plate_inside_the_bed(cal):
    out, doc, _ = cal
    printer = profiles.load(doc["printer"])
    X, Y, Z = printer.build_volume_mm
    m = printer.bed_margin_mm
    objs = read_3mf_objects(out / "plate_1.3mf")
    assert sorted(objs) == sorted(o["name"] for o in doc["objects"]) and len(objs) == 8
    boxes = []
    for o in doc["objects"]:
        stl = trimesh.load(out / o["file"])
        assert stl.is_watertight and stl.is_winding_consistent and stl.volume > 0
        assert stl.volume == pytest.approx(o["volume_mm3"], rel=1e-5)
        mesh = objs[o["name"]]
        to_manifold(mesh)  # raises unless an oriented closed 2-manifold
        lo, hi = mesh.vertices.min(0), mesh.vertices.max(0)
        assert lo[0] >= m - 1e-6 and lo[1] >= m - 1e-6 and abs(lo[2]) < 1e-6
        assert hi[0] <= X - m + 1e-6 and hi[1] <= Y - m + 1e-6 and hi[2] <= Z
        assert np.allclose(lo[:2], o["position_mm"][:2], atol=1e-3)
        # prints without support: nothing faces down above the bed but the engraving's
        # ceilings (0.6 mm deep in a side wall, as fab's side labels), and slivers of
        # no area that the engraving's boolean leaves in a face
        v = mesh.vertices[mesh.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        area = np.linalg.norm(n, axis=1) / 2
        down = (n[:, 2] < -1.4 * area) & (v[:, :, 2].min(1) > 1e-6) & (area > 1e-4)
        c = v[down].mean(1)
        depth = np.minimum(c[:, :2] - lo[:2], hi[:2] - c[:, :2]).min(1)
        assert (depth <= o["label"]["depth_mm"] + 1e-6).all()
        assert down.any() == (o["kind"] == "holder")
        boxes.append((lo, hi))
    for i, (alo, ahi) in enumerate(boxes):
        for blo, bhi in boxes[i + 1 :]:
            sep = max(blo[0] - ahi[0], alo[0] - bhi[0], blo[1] - ahi[1], alo[1] - bhi[1])
            assert sep >= 5 - 1e-6


def _measure(holder, peg, c):
    """A peg's fit measured on the plate's meshes, independently of fab.calibration:
    the slot's width from a section of the holder half way up the slot, the
    slot's length from the bed to the chamber's floor (the lowest face facing up
    above the bed), the peg's section from its bounding box."""
    th = trimesh.Trimesh(holder.vertices, holder.faces)
    tp = trimesh.Trimesh(peg.vertices, peg.faces)
    centre = th.triangles_center
    inner = np.minimum(centre[:, :2] - th.bounds[0, :2], th.bounds[1, :2] - centre[:, :2])
    floor = (th.face_normals[:, 2] > 0.99) & (inner.min(1) > 1.0)  # not the engraving's
    z_up = centre[floor, 2]
    length = float(z_up[z_up > 1e-6].min() - th.bounds[0, 2])
    loops = [np.asarray(p) for p in to_manifold(holder).slice(length / 2).to_polygons()]
    assert len(loops) == 2  # the outside and the slot
    slot = min(loops, key=lambda p: np.ptp(p[:, 0]))
    width = float(np.ptp(slot[:, 0]))
    assert width == pytest.approx(np.ptp(slot[:, 1]), abs=1e-6)
    ext = tp.extents
    assert ext[0] == pytest.approx(ext[1], abs=1e-6)
    a = float(ext[0])
    h = max(c / 2, MIN_INSET_MM)
    # nominal (the sim's): the faces before fab moved each in by h
    return {
        "slot_width": width,
        "slot_length": length,
        "section": a,
        "peg_length": float(ext[2]),
        "contact": 4 * a * length,
        "clamped": 4 * (width - 2 * h) * (length + 2 * h),
    }


def check_against_meshes(out, doc):
    objs = read_3mf_objects(out / "plate_1.3mf")
    for p in doc["pegs"]:
        c = p["clearance_mm"]
        got = _measure(objs[p["holder"]], objs[p["peg"]], c)
        gap = max(c, 2 * MIN_INSET_MM)  # c a side (fab's 1 um at clearance 0)
        assert got["slot_width"] - got["section"] == pytest.approx(2 * gap, abs=1e-5)
        assert got["slot_width"] == pytest.approx(p["slot_width_mm"], abs=1e-4)
        assert got["section"] == pytest.approx(p["peg_section_mm"], abs=1e-4)
        assert got["slot_length"] == pytest.approx(p["slot_length_mm"], abs=1e-4)
        assert got["peg_length"] > got["slot_length"] + 5  # sticks out to be pressed on
        assert got["contact"] == pytest.approx(p["contact_area_mm2"], abs=0.01)
        assert got["clamped"] == pytest.approx(p["clamped_area_mm2"], abs=0.01)
        assert p["min_gap_mm"] == pytest.approx(gap, abs=1e-4)
        assert p["clamped_area_mm2"] == pytest.approx(fitcal.calibration_peg_area_mm2(), abs=0.01)
        push = fitcal.push_from_fit_pressure(30.0, got["clamped"])
        assert p["push_n_at_reference"] == pytest.approx(push, abs=1e-3)
        assert 1.0 < push < 10.0  # a few newtons: a kitchen scale's range


@pytest.mark.slow
def test_document_agrees_with_the_written_meshes(cal):
    check_against_meshes(*cal[:2])


@pytest.mark.slow
def test_labels_engraved(cal):
    _, doc, _ = cal
    for o in doc["objects"]:
        lab = o["label"]
        assert lab["text"] == calibration.clearance_text(o["clearance_mm"])
        assert lab["removed_mm3"] > 0 and lab["depth_mm"] == 0.6
        assert lab["face"] == ("side" if o["kind"] == "holder" else "top")
        assert lab["height_mm"] >= (10 if o["kind"] == "holder" else 4)


@pytest.mark.slow
def test_output_folder_is_swapped_whole(tmp_path):
    out = tmp_path / "out"
    (out / "pieces").mkdir(parents=True)  # an earlier fab run, with a third plate
    for name in ("manifest.json", "plate_3.3mf", "pieces/piece_01.stl"):
        (out / name).write_text("earlier")
    doc = calibration.calibrate("prusa-mini", out, FabParams(clearance_mm=0.02, gcode=False))
    assert doc["clearances_mm"] == [0.0, 0.02, 0.07, 0.12]
    check_against_meshes(out, doc)  # clearance 0 too
    assert sorted(p.name for p in out.iterdir()) == [
        "calibration.json",
        "calibration.md",
        "pieces",
        "plate_1.3mf",
    ]
    assert not (out / "pieces/piece_01.stl").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder left
    before = tree(tmp_path)
    code, _, err = run(
        "fab", "--calibration", "--printer", "prusa-mini", "--clearance", 3, "-o", out
    )
    assert code == 2 and len(err.splitlines()) == 1 and tree(tmp_path) == before
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    code, _, err = run("fab", "--calibration", "--printer", "prusa-mini", "-o", mine)
    assert code == 2 and "not an output of dissect" in err
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


# ------------------------------------------------------------------ the command


@pytest.fixture(scope="module")
def tiny_printer(tmp_path_factory):
    p = tmp_path_factory.mktemp("printer") / "tiny.toml"
    p.write_text(
        (profiles.PRINTERS_DIR / "prusa-mini.toml")
        .read_text()
        .replace("[180, 180, 180]", "[60, 45, 40]")
    )
    return p


@pytest.mark.parametrize(
    "args, message",
    [
        (["cups.json", "--calibration"], "--calibration makes its own print and takes no puzzle"),
        (["--calibration", "--voxel-size", 5], "--voxel-size does not go with --calibration"),
        (["--calibration", "--no-labels"], "--no-labels does not go with --calibration"),
        (["--calibration", "--no-verify"], "--no-verify does not go with --calibration"),
        ([], "give a puzzle file (PUZZLE.json), or --calibration"),
        (["--calibration", "--clearance", 2.45], "--clearance (2.45 mm) is too wide"),
        (["--calibration", "--clearance", -0.1], "argument --clearance: must be >= 0"),
        (["--calibration", "--clearance", "nan"], "argument --clearance: must be a finite"),
        (["--calibration", "--label-depth", 0.1], "--label-depth must be between 0.2 and"),
        (["--calibration", "--label-depth", 3], "--label-depth must be between 0.2 and"),
        (["--calibration", "--printer", "prusa-mk9"], "unknown printer 'prusa-mk9'"),
        (["--calibration", "--printer", "{tiny}"], "does not fit one build plate"),
        (
            ["--calibration", "--printer", "formlabs-form3", "--slicer-config", "{ini}"],
            "a PrusaSlicer configuration (--slicer-config) is for filament printers",
        ),
        (["--calibration", "--slicer-config", "/nonexistent.ini"], "no such file"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, tiny_printer, args, message):
    (tmp_path / "cups.json").write_text("{}")
    (tmp_path / "mine.ini").write_text("layer_height = 0.2\n")
    names = {"tiny": tiny_printer, "ini": tmp_path / "mine.ini"}
    args = [str(a).format(**names) for a in args]
    if "--printer" not in args:
        args += ["--printer", "prusa-mk4"]
    args = [str(tmp_path / a) if a == "cups.json" else a for a in args]
    out = tmp_path / "out"
    code, stdout, err = run("fab", *args, "-o", out)
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("dissect fab: error: "), err
    assert message in lines[0] and "Traceback" not in err and stdout == ""
    assert not out.exists() and not list(tmp_path.glob(".out.*"))


@pytest.mark.slow
def test_cli_writes_the_print(tmp_path):
    out = tmp_path / "cal"
    code, stdout, err = run(
        "fab", "--calibration", "--printer", "bambu-x1c", "--no-gcode", "--quiet", "-o", out
    )
    assert code == 0, err
    assert "4 pegs in slots (clearance 0.1, 0.15, 0.2, 0.25 mm)" in stdout  # the X1C's 0.15
    assert "400 mm2 clamped" in stdout and "3 N (306 g on a scale)" in stdout
    doc = json.loads((out / "calibration.json").read_text())
    assert doc["printer"] == "bambu-x1c" and doc["clearance_mm"] == 0.15


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer is not on PATH")
def test_calibration_plate_slices(tmp_path):
    out = tmp_path / "cal"
    doc = calibration.calibrate("prusa-mk4", out)
    pl = doc["plates"][0]
    assert (out / pl["gcode"]).is_file() and (out / pl["ini"]).is_file()
    assert pl["print_time_s"] > 0 and pl["filament_g"] > 0
    info = subprocess.run(
        ["prusa-slicer", "--info", str(out / pl["file"])], capture_output=True, text=True
    ).stdout
    assert info.count("manifold = yes") == len(pl["objects"])
    assert "open_edges" not in info and "facets_reversed" not in info


def _glyph(text):
    from PIL import Image, ImageDraw, ImageFont

    from dissect.render.draw import font_path

    img = Image.new("L", (400, 300), 0)
    ImageDraw.Draw(img).text(
        (20, 20), text, fill=255, font=ImageFont.truetype(str(font_path()), 200)
    )
    return np.asarray(img) > 127


def _fit(mask, n=48):
    from PIL import Image

    ys, xs = np.nonzero(mask)
    crop = mask[ys.min() : ys.max() + 1, xs.min() : xs.max() + 1]
    return np.asarray(Image.fromarray(crop.astype(np.uint8) * 255).resize((n, n))) > 127


def _iou(a, b):
    return (a & b).sum() / (a | b).sum()


@pytest.mark.slow
def test_engravings_read_right_where_they_are_read(cal):
    """The holder's number reads upright seen from outside when it stands on the
    scale (chamber down: the print turned over about x), the peg's seen from
    above its top end; neither is mirrored nor upside down."""
    out, doc, _ = cal
    views = {
        # kind: (print -> use rotation, face normal, text right, text up) in use coordinates
        "holder": (np.diag([1.0, -1, -1]), [0, 1, 0], [-1, 0, 0], [0, 0, 1]),
        "peg": (np.eye(3), [0, 0, 1], [1, 0, 0], [0, 1, 0]),
    }
    for o in doc["objects"]:
        if o["clearance_mm"] != 0.25:  # "25": mirrored and turned, it reads otherwise
            continue
        R, nrm, right, up = (np.asarray(v, float) for v in views[o["kind"]])
        mesh = trimesh.load(out / o["file"])
        mesh.apply_transform(np.block([[R, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]))
        lo, hi = mesh.bounds
        centre = (lo + hi) / 2 + nrm * ((hi - lo) / 2 - o["label"]["depth_mm"] / 2)
        half = 0.55 * max(o["label"]["width_mm"], o["label"]["height_mm"])
        u = np.linspace(-half, half, 96)
        X, Y = np.meshgrid(u, -u)  # image row 0 = top = +up
        pts = centre + X[..., None] * right + Y[..., None] * up
        img = ~mesh.contains(pts.reshape(-1, 3)).reshape(96, 96)
        got, want = _fit(img), _fit(_glyph(o["label"]["text"]))
        score = _iou(got, want)
        assert score > 0.6, (o["name"], score)
        assert score > _iou(got, want[:, ::-1]) + 0.15  # not mirrored
        assert score > _iou(got, want[::-1, ::-1]) + 0.15  # not upside down
