"""Piece shape numbers (dissect.core.piece_shape) on pieces whose numbers are known by hand."""

import itertools

import numpy as np
import pytest

from dissect.core.piece_shape import piece_shape, shape_summary


def test_a_cube_is_compact_and_prints_without_supports():
    s = piece_shape(np.array(list(itertools.product(range(2), repeat=3))))
    assert (s.voxels, s.faces, s.support_faces, s.thin_voxels) == (8, 24, 0, 0)
    assert s.compactness == pytest.approx(1.0)


def test_a_bar_is_thin_and_less_compact():
    s = piece_shape(np.array([(x, 0, 0) for x in range(8)]))
    assert (s.faces, s.support_faces, s.thin_voxels) == (34, 0, 8)
    assert s.compactness == pytest.approx(24 / 34)


def test_a_3d_cross_needs_supports_whichever_way_it_lies():
    cross = [(1, 1, 1)] + [
        tuple(np.array((1, 1, 1)) + d) for d in np.vstack([np.eye(3), -np.eye(3)]).astype(int)
    ]
    s = piece_shape(np.array(cross))
    assert s.support_faces == 4  # the four arms across the one that stands on the bed


def test_an_arch_lies_on_its_side():
    # two posts and a lintel (in the xz plane): standing on its feet the lintel's
    # middle overhangs; lying on its side (y down) nothing does
    arch = [(0, 0, 0), (0, 0, 1), (0, 0, 2), (1, 0, 2), (2, 0, 2), (2, 0, 1), (2, 0, 0)]
    s = piece_shape(np.array(arch))
    assert s.support_faces == 0 and s.down in (2, 3)


def test_summary_counts_pieces_that_print_without_supports():
    cube = np.array(list(itertools.product(range(2), repeat=3)))
    cross = [(1, 1, 1)] + [
        tuple(np.array((1, 1, 1)) + d) for d in np.vstack([np.eye(3), -np.eye(3)]).astype(int)
    ]
    out = shape_summary([cube, np.array(cross)])
    assert out["support_free"] == 1 and out["pieces"] == 2
    assert out["thin_voxel_share"] == pytest.approx(7 / 15, abs=1e-3)
    assert len(out["all"]) == 2
