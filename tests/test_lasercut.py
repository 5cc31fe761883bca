"""Laser-cut sheets of a planar puzzle (fab/lasercut.py): outlines traced from the
tiles' cells, kerf and clearance offsets, nesting, and the SVG's layers."""

import re

import numpy as np
import pytest

from dissect.core.errors import InputError
from dissect.core.puzzle import from_label_grids
from dissect.fab.lasercut import LaserSettings, cells_of, loops, offset, write_sheets


def _area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_loops_of_an_l_a_ring_and_a_corner_touch():
    L = np.array([[1, 1], [1, 0]], bool)  # cells (0,0), (0,1), (1,0)
    (lp,) = loops(L)
    assert len(lp) == 6 and _area(lp) == 3  # counter-clockwise: positive area
    ring = np.ones((3, 3), bool)
    ring[1, 1] = False
    out = sorted(loops(ring), key=_area)
    assert [_area(p) for p in out] == [-1, 9]  # the hole runs clockwise
    diag = np.array([[1, 0], [0, 1]], bool)  # two cells meeting at one corner: two loops
    assert sorted(_area(p) for p in loops(diag)) == [1, 1]


def test_offset_moves_every_edge_outward():
    """An L of 3 cells of s mm moved out by d: area 3 s^2 + 8 s d + 4 d^2
    (perimeter 8 s; four more convex corners than concave ones)."""
    s, d = 8.0, 0.3
    (lp,) = loops(np.array([[1, 1], [1, 0]], bool))
    for dd in (d, -d):
        assert np.isclose(_area(offset(lp * s, dd)), 3 * s * s + 8 * s * dd + 4 * dd * dd)
    assert cells_of(np.array([[0, 0, 0], [1, 0, 0]]), turned=True).shape == (1, 2)


def test_sheets_are_svg_with_cut_and_engrave_layers(tmp_path):
    g = np.zeros((4, 3, 1), np.int32)
    g[:2, :, 0], g[2:, :, 0] = 1, 2
    g[1, 1, 0] = 2  # a tab: piece 2 reaches into piece 1
    pz = from_label_grids([g, g], ["a", "b"], voxel_size_mm=10.0)
    st = LaserSettings(80.0, 50.0, kerf_mm=0.2, clearance_mm=0.1, voxel_mm=10.0)
    info = write_sheets(pz.pieces, st, tmp_path / "laser")
    assert np.isclose(info["offset_mm"], 0.05) and info["layers"]["cut"] == "#ff0000"
    assert [sorted(s["pieces"]) for s in info["sheets"]] == [[1, 2]]  # both on one sheet
    text = "".join(
        (tmp_path / "laser" / x["file"].split("/")[-1]).read_text() for x in info["sheets"]
    )
    assert 'width="80mm"' in text and 'id="cut"' in text and 'id="label-2"' in text
    for p in pz.pieces:  # each tile's outline: its cells, half a kerf out, half the clearance in
        d = re.search(f'id="piece-{p.id}" d="([^"]*)"', text).group(1)
        ring = np.array([float(v) for v in re.findall(r"-?[0-9.]+", d)]).reshape(-1, 2)
        cells = np.pad(cells_of(p.voxels), 1)
        per = sum(int((cells & ~np.roll(cells, k, axis=a)).sum()) for a in (0, 1) for k in (1, -1))
        want = p.size * 100 + per * 10 * 0.05 + 4 * 0.05**2  # one loop: 4 more convex corners
        assert np.isclose(abs(_area(ring)), want), (p.id, _area(ring), want)
        assert (ring[:, 0] > 0).all() and (ring[:, 0] < 80).all() and (ring[:, 1] < 50).all()
    with pytest.raises(InputError, match="does not fit"):
        write_sheets(pz.pieces, LaserSettings(25.0, 25.0, 0.2, 0.1, 10.0), tmp_path / "small")


def test_fab_of_a_planar_puzzle_writes_tiles_and_sheets(tmp_path):
    """`fabricate` on a planar puzzle: the print job (one tile per piece, a voxel
    thick) and laser/sheet_K.svg, listed in the manifest."""
    from dissect.fab import fabricate
    from dissect.fab.fabparams import FabParams

    g = np.zeros((4, 3, 1), np.int32)
    g[:2, :, 0], g[2:, :, 0] = 1, 2
    g[1, 1, 0] = 2
    pz = from_label_grids([g, g], ["a", "b"], voxel_size_mm=10.0)
    pz.extra["motion"] = "planar"
    man = fabricate(pz, "prusa-mk4", tmp_path / "fab", FabParams(gcode=False, kerf_mm=0.1))
    assert man["laser"]["kerf_mm"] == 0.1 and man["laser"]["sheets"][0]["pieces"] == [1, 2]
    assert (tmp_path / "fab" / man["laser"]["sheets"][0]["file"]).exists()
    assert len(list((tmp_path / "fab" / "pieces").glob("*.stl"))) == 2
