"""Planar (2D) puzzles: 2D inputs, the planar rules of the checker, and the planned
design on a grid one voxel thick (shared/puzzle-format.md, "Planar (2D) puzzles")."""

import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dissect.cli import main
from dissect.core.errors import InputError
from dissect.core.planar import PLANAR_PAIRS, PLANAR_ROTATIONS, planar_boundary
from dissect.core.puzzle import from_label_grids, load
from dissect.core.verify import verify
from dissect.solver.planar_input import is_planar_input, primitive, rasterize_pair


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def test_planar_sets():
    assert len(PLANAR_PAIRS) == 6 and len(PLANAR_ROTATIONS) == 8
    assert all(abs(R[2, 2]) == 1 for R in PLANAR_ROTATIONS)
    sq = np.ones((4, 4, 1), bool)
    assert planar_boundary(sq).sum() == 12  # the 3D rule would call all 16 boundary


def test_primitives_and_what_is_2d():
    assert primitive("square:5").shape == (5, 5) and primitive("rect:9x4").shape == (9, 4)
    d = primitive("disk:8")
    assert d.sum() < 64 and d[4, 4] and not d[0, 0] and np.array_equal(d, d.T)
    for bad in ("square:1", "rect:4", "disk:x", "hexagon:4"):
        with pytest.raises(InputError):
            primitive(bad)
    assert is_planar_input("a.SVG") and is_planar_input("rect:3x4") and is_planar_input("x.jpeg")
    assert not is_planar_input("a.stl") and not is_planar_input("cube:3")


def _svg(path, body):
    path.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100">' + body + "</svg>"
    )
    return path


def test_svg_and_png_rasterise_to_equal_areas(tmp_path):
    """An SVG ring (evenodd: the hole stays) and a PNG silhouette of a square get the
    same number of cells (within 5 %), the picture not mirrored (+y up)."""
    from PIL import Image

    ring = _svg(
        tmp_path / "ring.svg",
        '<path fill-rule="evenodd" d="M10 10 H90 V90 H10 Z M40 40 H60 V60 H40 Z"/>'
        '<rect x="10" y="0" width="10" height="10"/>',  # a tab on top (y down in SVG)
    )
    img = np.full((60, 80), 255, np.uint8)
    img[10:50, 10:70] = 0  # a dark 60 x 40 block
    Image.fromarray(img).save(tmp_path / "block.png")
    a, b, par = rasterize_pair(str(ring), str(tmp_path / "block.png"), 20)
    assert a.planar and a.occupancy.shape[2] == 1 and b.occupancy.shape[2] == 1
    assert abs(a.voxels - b.voxels) <= 0.05 * a.voxels and par["planar"]
    g = a.occupancy[:, :, 0]
    cx, cy = g.shape[0] // 2, g.shape[1] // 2
    assert not g[cx, cy]  # the hole
    assert g[1, -1] and not g[-2, -1]  # the tab is at the top left: +y up, x not mirrored
    n = a.noticeability[:, :, 0]
    # seen from above every cell shows: inner cells weigh 1, outline cells their share
    inner = n[g & ~planar_boundary(a.occupancy)[:, :, 0]]
    assert np.median(inner) == 1 and (n[g] > 0).all()
    assert n[~g].max() == 0 and n[g].min() < 1


def test_planar_checker_rules():
    """Two bars side by side in a one-thick grid: a z step is invalid for a planar
    puzzle, and generalized interlocking is judged over the 6 in-plane pairs only."""
    g = np.zeros((2, 2, 1), np.int32)
    g[0, :, 0], g[1, :, 0] = 1, 2
    pz = from_label_grids([g, g], ["a", "b"], disassembly=[[(1, "+z")], [(1, "-x")]])
    pz.extra["motion"] = "planar"
    rep = verify(pz)
    assert not rep["forms"][0]["sequence_valid"] and "planar" in rep["forms"][0]["sequence_error"]
    assert rep["forms"][1]["sequence_valid"]
    # the spatial rule has 15 pairs, with z ones no planar puzzle can meet; the planar 6
    assert len(rep["forms"][1]["gi_violations"]) <= 6
    spatial = verify(from_label_grids([g, g], ["a", "b"], disassembly=[[(1, "-x")]] * 2))
    assert len(spatial["forms"][0]["gi_violations"]) > len(rep["forms"][1]["gi_violations"])


def test_planar_puzzle_must_be_one_voxel_thick(tmp_path):
    g = np.ones((2, 1, 2), np.int32)
    g[1] = 2
    d = from_label_grids([g, g], ["a", "b"]).to_dict()
    d["motion"] = "planar"
    p = tmp_path / "p.json"
    p.write_text(json.dumps(d))
    with pytest.raises(InputError, match="one voxel thick"):
        load(p)
    d["motion"] = "flat"
    p.write_text(json.dumps(d))
    with pytest.raises(InputError, match="motion"):
        load(p)


def test_mixing_2d_and_3d_inputs_is_refused(tmp_path):
    code, _, err = run(
        "design", "square:4", "examples/box.stl", "--pieces", 2, "-o", tmp_path / "o"
    )
    assert code == 2 and "2D input" in err and "Traceback" not in err
    code, _, err = run(
        "design", "square:4", "rect:8x2", "--pieces", 2, "--method", "paper", "-o", tmp_path / "p"
    )
    assert code == 2 and "planar" in err
    code, _, err = run("design", "hexagon:3", "square:3", "--pieces", 2, "-o", tmp_path / "h")
    assert code == 2 and "unknown primitive 'hexagon'" in err
    code, _, err = run("design", "square:4", "rect:9x9", "--pieces", 2, "-o", tmp_path / "c")
    assert code == 2 and "differ" in err


def test_design_square_and_rectangle(tmp_path):
    """square:6 and rect:9x4 (36 cells each), 4 pieces: a planar puzzle.json that
    `dissect verify` accepts with the planar rules, every step in the plane, every
    piece the same tile in both forms (turned, perhaps flipped over), and every
    group that can slide in the plane held by its fit (design.planar_steady)."""
    from dissect.solver.design import design
    from dissect.solver.design.params import Params

    out = tmp_path / "sr"
    params = Params.default(pieces=4, seed=0, time_limit_s=120).but(lns_steps=20)
    res = design(
        "square:6",
        "rect:9x4",
        params,
        resolution=16,
        up_a="z",
        up_b="z",
        voxel_size_mm=8.0,
        out_dir=out,
        quiet=True,
    )
    assert res.puzzle is not None, res.failure
    hold = res.report["planar_hold"]
    assert hold["deficit"] == 0 and min(hold["weakest_fit_g"]) >= 0.5
    pz = load(out / "puzzle.json")
    assert pz.extra.get("motion") == "planar"
    rep = verify(pz)
    assert rep["valid"] and rep["motion"] == "planar", rep["reasons"][:3]
    for f in pz.forms:
        assert f.labels.shape[2] == 1 and f.labels.shape[:2] in ((6, 6), (9, 4))
        assert all(s.direction in ("+x", "-x", "+y", "-y") for s in f.disassembly)
    for p in pz.pieces:
        assert all(abs(pl.rotation[2, 2]) == 1 for pl in p.placements)
    shared = Path(__file__).resolve().parents[2] / "shared" / "tools" / "verify_puzzle.py"
    if shared.exists():  # the independent checker agrees, where it is at hand
        r = subprocess.run(
            [sys.executable, str(shared), str(out / "puzzle.json")], capture_output=True
        )
        assert r.returncode == 0, r.stdout.decode()[-500:]
    holes = [f["deleted_boundary"] for f in rep["forms"]]
    assert holes == [int((planar_boundary(f.original) & (f.labels == 0)).sum()) for f in pz.forms]


def _u_and_plug():
    """A U tile and the plug in its notch (3 x 2 cells): the plug leaves along +y only."""
    g = np.array([[1, 1], [1, 2], [1, 1]], np.int32)[:, :, None]
    pz = from_label_grids([g, g], ["u", "u2"], voxel_size_mm=10.0, disassembly=[[(2, "+y")]] * 2)
    pz.extra["motion"] = "planar"
    return pz


def test_the_manual_shows_a_planar_puzzle_from_above(tmp_path):
    from dissect.manual.scene import TOP, render_form
    from dissect.manual.writer import write_manual

    pz = _u_and_plug()
    assert verify(pz)["valid"]
    write_manual(pz, tmp_path / "m")
    doc = json.loads((tmp_path / "m" / "manual.json").read_text())
    steps = [s for sec in doc["sections"] for s in sec["steps"] if s["removal"]]
    assert steps and all(s["view"] == "above" and s["camera"]["elevation"] > 89 for s in steps)
    img = np.asarray(render_form(pz.forms[0].labels).convert("L"))
    assert TOP.elevation > 89 and (img < 250).any()


def test_build_summary_of_a_planar_puzzle_counts_tilts_and_inner_holes():
    from types import SimpleNamespace

    from dissect.cli.cmd_build import summary

    pz = _u_and_plug()
    tests = [
        {"test": n, "pass": True} for n in ("shake-table-x", "shake-table-y", "tilt-+x", "tilt--x")
    ]
    sim = {
        "motion": "planar",
        "forms": [{"name": "u", "steady": True, "tests": tests, "static": {"tests": tests[:3]}}],
    }
    af = {"deleted_boundary": 1, "boundary_voxels": 6, "deleted_internal": 2}
    report = {"appearance": [{"form": "u", "after_postprocess": af}]}
    text = summary(
        SimpleNamespace(puzzle=pz, report=report, sim=sim, manifest=None, count=None, seconds={})
    )
    assert "tilt" in text and "blanket" not in text
    row = next(line for line in text.splitlines() if line.startswith("u "))
    assert "2/2    2/2" in row and "3/3" in row and "2 deleted" in row
