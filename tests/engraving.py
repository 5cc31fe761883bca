"""What a piece's engraved id looks like, read back from its exported STL (for
tests/test_fab.py and tests/test_tile_thickness.py)."""

import numpy as np
import trimesh

from dissect.core.grid import DIR_NAMES, DIR_VECTORS


def engraved_image(stl, pc, voxels, pitch, clearance_mm, n=96):
    """The engraving seen from outside its face, as an (n, n) bool image (True:
    cut away): the STL `stl` of manifest entry `pc` (its label and orientation),
    whose piece has `voxels` on a grid of `pitch` (x, y, z mm), sampled in the
    label frame (x = up x normal, y = up; image row 0 = +up) at half the depth."""
    lab = pc["label"]
    pitch, h = np.asarray(pitch, float), clearance_mm / 2
    R = np.array(pc["orientation"]["rotation"], float)
    mesh = trimesh.load(stl)
    lo, hi = np.full(3, h), (voxels.max(0) + 1) * pitch - h
    corners = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    off = mesh.bounds[0] - (corners @ R.T).min(0)  # STL = R @ local + off
    nrm = DIR_VECTORS[DIR_NAMES.index(lab["direction"])].astype(float)
    up = DIR_VECTORS[DIR_NAMES.index(lab["up"])].astype(float)
    right = np.cross(up, nrm)
    centre = (np.array(lab["voxel"]) + 0.5 + 0.5 * nrm) * pitch - h * nrm
    s = float(np.abs(right) @ pitch)  # the label's cell, across
    u = np.linspace(-0.9 * (s / 2 - h), 0.9 * (s / 2 - h), n)  # stay off the face edges
    X, Y = np.meshgrid(u, -u)
    pts = centre + X[..., None] * right + Y[..., None] * up - lab["depth_mm"] / 2 * nrm
    return ~mesh.contains(pts.reshape(-1, 3) @ R.T + off).reshape(n, n)
