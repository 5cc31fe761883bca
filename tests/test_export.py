"""`dissect export`: the BurrTools file read back and checked against puzzle.json (with
BurrTools' own rotation table, not the exporter's), STL and STEP pieces, bad input; and
BurrTools' solver burrTxt on the file when it is installed (DISSECT_BURRTXT or PATH)."""

import gzip
import json
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from dissect.core import samples
from dissect.core.grid import DIR_INDEX, DIR_VECTORS
from dissect.core.puzzle import load, save
from dissect.fab.burrtools import burrtxt_assemblies
from dissect.fab.export import export
from dissect.fab.exportparams import ExportParams
from dissect.solver.count import form_symmetries, shape_key

DATA = Path(__file__).parent / "data"
PUZZLES = [DATA / "sofa_chair_16_seed0.json", DATA / "designed_cube5_8mm.json"]

# BurrTools' rotations for cubes, copied from its source (src/lib/tabs_0/rotmatrix.inc,
# the first 24 rows: row-major 3 x 3, new = M @ old), so that the test does not
# trust the exporter's own table.
BURR_ROT = np.array([
    [1, 0, 0, 0, 1, 0, 0, 0, 1], [1, 0, 0, 0, 0, -1, 0, 1, 0], [1, 0, 0, 0, -1, 0, 0, 0, -1],
    [1, 0, 0, 0, 0, 1, 0, -1, 0], [0, 0, -1, 0, 1, 0, 1, 0, 0], [0, -1, 0, 0, 0, -1, 1, 0, 0],
    [0, 0, 1, 0, -1, 0, 1, 0, 0], [0, 1, 0, 0, 0, 1, 1, 0, 0], [-1, 0, 0, 0, 1, 0, 0, 0, -1],
    [-1, 0, 0, 0, 0, -1, 0, -1, 0], [-1, 0, 0, 0, -1, 0, 0, 0, 1], [-1, 0, 0, 0, 0, 1, 0, 1, 0],
    [0, 0, 1, 0, 1, 0, -1, 0, 0], [0, 1, 0, 0, 0, -1, -1, 0, 0], [0, 0, -1, 0, -1, 0, -1, 0, 0],
    [0, -1, 0, 0, 0, 1, -1, 0, 0], [0, -1, 0, 1, 0, 0, 0, 0, 1], [0, 0, 1, 1, 0, 0, 0, 1, 0],
    [0, 1, 0, 1, 0, 0, 0, 0, -1], [0, 0, -1, 1, 0, 0, 0, -1, 0], [0, 1, 0, -1, 0, 0, 0, 0, 1],
    [0, 0, -1, -1, 0, 0, 0, 1, 0], [0, -1, 0, -1, 0, 0, 0, 0, -1], [0, 0, 1, -1, 0, 0, 0, -1, 0],
]).reshape(24, 3, 3)  # fmt: skip


def voxels_of(node) -> np.ndarray:
    """A <voxel> shape as an (X, Y, Z) bool grid: x fastest, then y, then z."""
    X, Y, Z = (int(node.get(k)) for k in "xyz")
    text = node.text or ""
    assert len(text) == X * Y * Z and set(text) <= {"#", "_"}
    return np.array([c == "#" for c in text]).reshape((Z, Y, X)).transpose(2, 1, 0)


def walk(sep, positions: dict, removed: list):
    """Follow a <separation> tree of single-piece removals; check each state."""
    pieces = [int(v) for v in sep.find("pieces").text.split()]
    assert int(sep.find("pieces").get("count")) == len(pieces)
    states = []
    for st in sep.findall("state"):
        cols = [[int(v) for v in st.find(t).text.split()] for t in ("dx", "dy", "dz")]
        states.append(np.array(cols).T)  # (pieces, 3)
    assert len(states) == 2
    start = np.array([positions[i] for i in pieces])
    assert (states[0] == start).all()  # positions before the move: as assembled
    moved = np.flatnonzero((states[1] != states[0]).any(axis=1))
    assert len(moved) == 1  # one piece leaves, the others stay
    step = states[1][moved[0]] - states[0][moved[0]]
    assert np.abs(step).max() > 10000  # BurrTools' sign that it is gone
    removed.append((pieces[moved[0]], tuple(np.sign(step))))
    left = sep.find("separation")
    if left is not None:
        assert left.get("type") == "left"
        walk(left, positions, removed)
    else:
        assert len(pieces) == 2


@pytest.mark.parametrize("path", PUZZLES, ids=lambda p: p.stem)
def test_burrtools_file_reads_back_as_the_puzzle(path, tmp_path):
    puzzle = load(path)
    out = tmp_path / "p.xmpuzzle"
    res = export(path, out, ExportParams(to="burrtools"))
    assert res["files"] == ["p.xmpuzzle"] and res["forms"] == [f.name for f in puzzle.forms]
    data = out.read_bytes()
    assert data[:2] == b"\x1f\x8b"  # gzip, as BurrTools writes it
    root = ET.fromstring(gzip.decompress(data))
    assert root.tag == "puzzle" and root.get("version") == "2"
    assert root.find("gridType").get("type") == "0"
    shapes = root.find("shapes").findall("voxel")
    pieces = sorted(puzzle.pieces, key=lambda p: p.id)
    m = len(pieces)
    assert len(shapes) == m + len(puzzle.forms)
    for node, p in zip(shapes, pieces):
        got = np.argwhere(voxels_of(node))
        assert sorted(map(tuple, got.tolist())) == sorted(map(tuple, p.voxels.tolist()))
    problems = root.find("problems").findall("problem")
    assert len(problems) == len(puzzle.forms)
    for k, (prob, form) in enumerate(zip(problems, puzzle.forms)):
        assert prob.get("name") == form.name
        parts = prob.find("shapes").findall("shape")
        assert [(int(s.get("id")), s.get("count")) for s in parts] == [(i, "1") for i in range(m)]
        result = shapes[int(prob.find("result").get("id"))]
        assert (voxels_of(result) == (form.labels > 0)).all()
        (sol,) = prob.find("solutions").findall("solution")
        words = [int(v) for v in sol.find("assembly").text.split()]
        assert len(words) == 4 * m
        positions = {}
        for i, p in enumerate(pieces):
            x, y, z, t = words[4 * i : 4 * i + 4]
            M = BURR_ROT[t]  # BurrTools turns the shape about voxel (0, 0, 0), its hotspot
            cells = p.voxels @ M.T + np.array([x, y, z])
            labelled = np.argwhere(form.labels == p.id)
            assert sorted(map(tuple, cells.tolist())) == sorted(map(tuple, labelled.tolist()))
            positions[i] = (x, y, z)
        removed = []
        sep = sol.find("separation")
        if form.disassembly:
            walk(sep, positions, removed)
        else:
            assert sep is None
        want = [
            (pieces.index(next(p for p in pieces if p.id == s.piece)),
             tuple(DIR_VECTORS[DIR_INDEX[s.direction]].tolist()))
            for s in form.disassembly
        ]  # fmt: skip
        assert removed == want
    # the same puzzle gives the same bytes
    again = tmp_path / "q.xmpuzzle"
    export(puzzle, again, ExportParams(to="burrtools"), source=path)
    assert again.read_bytes() == data


def test_stl_pieces_stand_where_they_are_in_the_form(tmp_path):
    import trimesh

    puzzle = samples.nested_cups(forms=2, voxel_size_mm=5.0)
    res = export(puzzle, tmp_path / "stl", ExportParams(to="stl", form="cups_b"))
    assert res["form"] == "cups_b"
    index = json.loads((tmp_path / "stl" / "export.json").read_text())
    assert [p["file"] for p in index["pieces"]] == ["piece_01.stl", "piece_02.stl", "piece_03.stl"]
    form = puzzle.forms[1]
    for p in puzzle.pieces:
        mesh = trimesh.load(tmp_path / "stl" / f"piece_{p.id:02d}.stl")
        assert mesh.is_watertight
        assert mesh.volume == pytest.approx(p.size * 125.0, rel=1e-3)
        cells = np.argwhere(form.labels == p.id)
        lo, hi = cells.min(0) * 5.0, (cells.max(0) + 1) * 5.0  # where the piece stands in the form
        assert np.allclose(mesh.bounds, [lo, hi], atol=1e-3)


def test_step_has_a_solid_per_piece(tmp_path):
    """Two slabs: a solid per piece, of the piece's volume and place, each a box
    of 6 faces (the coplanar triangles merged), and the same bytes again."""
    import cadquery as cq

    puzzle = samples.two_slabs()
    step = tmp_path / "p.step"
    res = export(puzzle, step, ExportParams(to="step"))
    assert res["files"] == ["p.step"] and res["form"] == "slabs"
    shape = cq.importers.importStep(str(step))
    solids = shape.solids().vals()
    assert len(solids) == 2
    s = puzzle.voxel_size_mm
    assert sorted(x.Volume() for x in solids) == pytest.approx([16 * s**3] * 2, rel=1e-3)
    boxes = sorted((x.BoundingBox().zmin, x.BoundingBox().zmax) for x in solids)
    assert boxes == [pytest.approx((0, s), abs=1e-3), pytest.approx((s, 2 * s), abs=1e-3)]
    assert all(len(x.Faces()) == 6 for x in solids)  # coplanar triangles merged: a box
    again = tmp_path / "q.step"
    export(puzzle, again, ExportParams(to="step"))
    assert again.read_bytes() == step.read_bytes()


def test_export_bad_input(cli, tmp_path):
    path = tmp_path / "cups.json"
    save(samples.nested_cups(forms=2), path)
    for args, words in [
        (["--to", "stl", "--form", "nope"], "--form 'nope' is not a form"),
        (["--form", "cups_a"], "--form is for stl and step"),
        (["--to", "obj"], "invalid choice"),
    ]:
        r = cli("export", path, "-o", tmp_path / "out.xmpuzzle", *args)
        assert r.returncode == 2 and words in r.stderr and r.stderr.count("\n") == 1, r.stderr
    r = cli("export", path, "-o", path)
    assert r.returncode == 2 and "is the input" in r.stderr
    r = cli("export", path, "-o", tmp_path)
    assert r.returncode == 2 and "is a folder" in r.stderr
    assert not (tmp_path / "out.xmpuzzle").exists()
    r = cli("export", path, "-o", tmp_path / "sub" / "c.xmpuzzle")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "sub" / "c.xmpuzzle").exists()


def burrtxt() -> str | None:
    return os.environ.get("DISSECT_BURRTXT") or shutil.which("burrTxt")


def same_assembly(a: np.ndarray, b: np.ndarray, classes: dict[int, tuple]) -> bool:
    """Label grids a and b (piece ids) are one assembly: equal up to a rotation
    of the form and a swap of congruent pieces (classes: id -> shape key)."""
    filled = a > 0
    cells = np.argwhere(filled)
    va, vb = a[tuple(cells.T)], b[tuple(cells.T)]

    def parts(v):
        return sorted(
            (classes[int(pid)], tuple(np.flatnonzero(v == pid))) for pid in set(v.tolist())
        )

    want = parts(va)
    return any(parts(vb[perm]) == want for perm in form_symmetries(filled))


@pytest.mark.skipif(burrtxt() is None, reason="burrTxt not found (DISSECT_BURRTXT or PATH)")
@pytest.mark.parametrize("path", PUZZLES, ids=lambda p: p.stem)
def test_burrtxt_solves_the_export(path, tmp_path):
    """BurrTools' solver reads the file, finds the designed assembly of every
    form among its solutions, and takes the stored disassemblies apart (-x)."""
    puzzle = load(path)
    out = tmp_path / "p.xmpuzzle"
    export(puzzle, out, ExportParams())
    ids = sorted(p.id for p in puzzle.pieces)
    classes = {p.id: shape_key(p.voxels) for p in puzzle.pieces}
    for k, form in enumerate(puzzle.forms):
        r = subprocess.run([burrtxt(), "-d", "-s", "-o", str(k), str(out)],
                           capture_output=True, text=True, timeout=300)  # fmt: skip
        assert r.returncode == 0, r.stderr
        found = burrtxt_assemblies(r.stdout, form.dims, ids)
        assert found, r.stdout[-500:]
        assert any(same_assembly(form.labels, lab, classes) for lab in found)
    r = subprocess.run([burrtxt(), "-x", "-o", "all", str(out)], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.count("level:") == len(puzzle.forms), r.stdout
