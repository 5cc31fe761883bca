"""A piece's voxels -> one watertight, manifold solid with clearance.

Every face of a piece that does not meet another voxel of the same piece
(so every face that meets another piece in some form, or the outside) moves
inward by `inset` = clearance / 2; faces between two voxels of the piece (its
internal seams) stay solid. That is exactly the erosion of the polycube P by
the axis-aligned cube [-inset, inset]^3:  x is kept iff x + cube lies in P.

Why by hand: no library erodes a polycube exactly (manifold3d's Minkowski
operations round corners and are slow). The eroded solid is a union of cells
of a refined grid that splits each voxel into three slabs per axis -- a low
margin [k, k+h], the middle [k+h, k+1-h] and a high margin [k+1-h, k+1] --
and a cell is solid iff every voxel within L-infinity distance h of it is in
P. Its boundary faces are emitted on that one grid, so vertices are shared
exactly (no T-junctions) and the mesh is closed. Membership is monotone in
the margin types, which makes every edge and vertex manifold when h > 0;
voxels of one piece that touch only along an edge or a corner end up 2h
apart instead of sharing a non-manifold edge. A zero clearance therefore
still uses `MIN_INSET_MM`.

Coordinates: piece-local millimetres; local voxel v occupies
[v * s, (v + 1) * s] before the inset (s = voxel size in mm); +z up.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

# Smallest inset (mm) applied even at --clearance 0: keeps edge-only contacts
# of one piece apart (a 1 micrometre slot) so the solid stays manifold.
MIN_INSET_MM = 0.0005

# per margin type (0 low, 1 middle, 2 high): voxel offsets within reach
_REACH = {0: (-1, 0), 1: (0,), 2: (0, 1)}


@dataclass
class SolidMesh:
    """A closed triangle mesh in mm: vertices (n, 3) float64, faces (m, 3) int64,
    outward (counter-clockwise) winding."""

    vertices: np.ndarray
    faces: np.ndarray

    def volume(self) -> float:
        """Enclosed volume in mm^3 (divergence theorem)."""
        v = self.vertices[self.faces]
        return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)

    def transformed(self, rotation, translation) -> "SolidMesh":
        """x -> R x + t (R a proper rotation, so the winding stays outward)."""
        R = np.asarray(rotation, float)
        return SolidMesh(self.vertices @ R.T + np.asarray(translation, float), self.faces.copy())


def occupancy(voxels: np.ndarray) -> np.ndarray:
    """Boolean grid of the piece's local voxels with a one-voxel empty pad on
    every side: voxel v is cell v + 1."""
    v = np.asarray(voxels, dtype=np.int64)
    occ = np.zeros(tuple(v.max(0) + 3), dtype=bool)
    occ[tuple((v + 1).T)] = True
    return occ


def _shifted(occ: np.ndarray, delta) -> np.ndarray:
    """out[p] = occ[p + delta], False outside the grid."""
    out = np.zeros_like(occ)
    src, dst = [], []
    for d, n in zip(delta, occ.shape):
        src.append(slice(max(d, 0), n + min(d, 0)))
        dst.append(slice(max(-d, 0), n - max(d, 0)))
    out[tuple(dst)] = occ[tuple(src)]
    return out


def refined_cells(occ: np.ndarray) -> np.ndarray:
    """(3X, 3Y, 3Z) bool: refined cell 3*v + t is solid iff all voxels within
    its reach (per axis: low margin {-1, 0}, middle {0}, high margin {0, +1})
    are occupied."""
    shifted = {}
    cells = np.zeros(tuple(3 * n for n in occ.shape), dtype=bool)
    for t in itertools.product(range(3), repeat=3):
        m = occ.copy()
        for delta in itertools.product(*(_REACH[ti] for ti in t)):
            if any(delta):
                if delta not in shifted:
                    shifted[delta] = _shifted(occ, delta)
                m &= shifted[delta]
        cells[t[0] :: 3, t[1] :: 3, t[2] :: 3] = m
    return cells


def grid_lines(n: int, inset_vox: float) -> np.ndarray:
    """Refined grid coordinates (voxel units, padded frame) along one axis of n cells."""
    k = np.arange(n, dtype=float)[:, None]
    lines = (k + np.array([0.0, inset_vox, 1.0 - inset_vox])).ravel()
    return np.append(lines, float(n))


def cells_to_mesh(cells: np.ndarray, lines: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Boundary quads of a boolean cell array on a rectilinear grid, as a
    welded triangle mesh: (vertices (n, 3) in grid coordinates, faces (m, 3)).
    Cells on the array border must be empty."""
    shape = np.array(cells.shape) + 1  # grid points per axis
    quads = []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[a], hi[a] = slice(None, -1), slice(1, None)
        x0, x1 = cells[tuple(lo)], cells[tuple(hi)]
        for sign, mask in ((1, x0 & ~x1), (-1, ~x0 & x1)):
            idx = np.argwhere(mask)
            if not len(idx):
                continue
            base = idx.copy()
            base[:, a] += 1  # the grid plane between the two cells
            eb = np.zeros(3, np.int64)
            ec = np.zeros(3, np.int64)
            eb[b], ec[c] = 1, 1
            # counter-clockwise seen from the side the normal points to:
            # e_b x e_c = e_a, so (0, b, b+c, c) faces +a and the reverse faces -a
            corners = [base, base + eb, base + eb + ec, base + ec]
            if sign < 0:
                corners = corners[::-1]
            quads.append(np.stack(corners, 1))
    q = np.concatenate(quads)  # (n, 4, 3) grid indices
    flat = np.ravel_multi_index(tuple(q.reshape(-1, 3).T), tuple(shape))
    uniq, inv = np.unique(flat, return_inverse=True)
    inv = inv.reshape(-1, 4)
    pts = np.stack(np.unravel_index(uniq, tuple(shape)), 1)
    verts = np.stack([lines[i][pts[:, i]] for i in range(3)], 1)
    faces = np.concatenate([inv[:, [0, 1, 2]], inv[:, [0, 2, 3]]])
    return verts, faces


def inset_solid(
    voxels: np.ndarray, voxel_size_mm: float, inset_mm: float, z_mm: float | None = None
) -> SolidMesh:
    """The piece's voxels (local integer coordinates) as a closed mesh in mm
    with every exterior face moved inward by `inset_mm` (at least MIN_INSET_MM,
    less than half a voxel). `z_mm`: a voxel's height when it is not a cube
    (a planar puzzle's tile thickness; voxel v then spans [v_z, v_z + 1] * z_mm
    along z), None: voxel_size_mm. The inset is `inset_mm` on every face
    either way: the slabs of the refined grid are cut in mm, not in voxels."""
    s = float(voxel_size_mm)
    z = s if z_mm is None else float(z_mm)
    h = max(float(inset_mm), MIN_INSET_MM)
    if not h < min(s, z) / 2:
        raise ValueError(f"inset {h} mm is not below half the voxel size {min(s, z)} mm")
    occ = occupancy(voxels)
    cells = refined_cells(occ)
    if z_mm is None:  # cubes: the one scale (byte-identical to the solids before z_mm)
        lines = [grid_lines(n, h / s) for n in occ.shape]
        verts, faces = cells_to_mesh(cells, lines)
        return SolidMesh((verts - 1.0) * s, faces)  # undo the pad, voxel units -> mm
    pitch = np.array([s, s, z])
    lines = [grid_lines(n, h / p) for n, p in zip(occ.shape, pitch)]
    verts, faces = cells_to_mesh(cells, lines)
    return SolidMesh((verts - 1.0) * pitch, faces)


def to_manifold(mesh: SolidMesh):
    """A manifold3d.Manifold of the mesh; raises ValueError if it is not an
    oriented closed 2-manifold (a bug: every solid made here must be)."""
    import manifold3d as m3

    return manifold_of(
        m3.Mesh64(
            vert_properties=np.ascontiguousarray(mesh.vertices, dtype=np.float64),
            tri_verts=np.ascontiguousarray(mesh.faces, dtype=np.uint32),
        )
    )


def manifold_of(mesh64, merge: bool = False):
    """manifold3d.Manifold(mesh64), optionally after welding the vertices of
    its open edges (Mesh64.merge); raises ValueError if the result is not an
    oriented closed 2-manifold. Works with manifold3d 3.x and 4.x: in 3.x
    merge() merges in place (returns a bool) and the constructor reports a
    bad mesh in status(); in 4.x merge() returns a merged copy and the
    constructor raises ManifoldError."""
    import manifold3d as m3

    if merge:
        merged = mesh64.merge()
        if isinstance(merged, m3.Mesh64):
            mesh64 = merged
    try:
        m = m3.Manifold(mesh64)
    except getattr(m3, "ManifoldError", ()) as e:
        raise ValueError(f"mesh is not manifold ({e})") from None
    if m.status() != m3.Error.NoError:
        raise ValueError(f"mesh is not manifold ({m.status()})")
    return m


def from_manifold(m) -> SolidMesh:
    mesh = m.to_mesh64()
    return SolidMesh(
        np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3].copy(),
        np.asarray(mesh.tri_verts, dtype=np.int64).copy(),
    )


def face_area_by_direction(mesh: SolidMesh, direction, cos_limit: float = 0.7071):
    """Triangles whose outward normal is within acos(cos_limit) of `direction`
    (a unit vector): (areas (k,), triangle indices (k,))."""
    v = mesh.vertices[mesh.faces]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    area2 = np.linalg.norm(n, axis=1)
    ok = area2 > 0
    cosang = np.zeros(len(n))
    cosang[ok] = (n[ok] @ np.asarray(direction, float)) / area2[ok]
    sel = np.flatnonzero(cosang >= cos_limit)
    return area2[sel] / 2.0, sel
