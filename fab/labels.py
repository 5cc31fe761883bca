"""Engraved piece labels: the piece id cut into one voxel face.

The text is cadquery's (OpenCascade) outline of DejaVuSans.ttf, the font that
ships inside matplotlib (`dissect.render.draw.font_path()`), so no system font is
needed. It is sized to the face's flat square (the voxel face minus the
clearance inset on both sides), centred on it and cut `depth_mm` deep, and it
reads correctly seen from outside the face: text right x text up = outward
normal. On a side wall the text stands upright in print orientation; on a top
face or a bed face its up is print +y (so a bed label is mirrored as seen from
above the bed, and reads correctly on the finished piece).

Ids that read as another id when turned upside down (6, 9, 16, 61, ...) get
a trailing dot, the usual way of telling 6 from 9 on dice and pool balls.
Coordinates: piece-local millimetres (see fab.solid).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.grid import DIR_NAMES, DIR_VECTORS

from .solid import SolidMesh, from_manifold, manifold_of, to_manifold

FILL = 0.72  # the text's bounding box fills at most this share of the flat square
OVERSHOOT = 0.5  # the cutter rises this far (mm) above the face, so no coplanar cut
MIN_DEPTH_MM = 0.2  # shallower than this an engraving does not print; no label then

_UPSIDE_DOWN = {"0": "0", "1": "1", "6": "9", "8": "8", "9": "6"}


def label_text(pid: int) -> str:
    """The engraved text of piece `pid`: its id, plus a dot when the id turned
    by 180 degrees reads as a different number."""
    s = str(int(pid))
    if all(c in _UPSIDE_DOWN for c in s):
        turned = "".join(_UPSIDE_DOWN[c] for c in reversed(s))
        if turned != s and not turned.startswith("0"):
            return s + "."
    return s


@dataclass
class LabelPlacement:
    """Where a label goes, in piece-local coordinates."""

    text: str
    kind: str  # "hidden" | "bed" | "exterior"
    voxel: tuple  # local voxel (x, y, z)
    direction: int  # outward face direction index (DIR_NAMES)
    up: int  # direction index of the text's up (DIR_NAMES), perpendicular to `direction`
    depth_mm: float
    height_mm: float = 0.0  # text height, filled in by `engrave`
    width_mm: float = 0.0

    def frame(self, voxel_size_mm: float, inset_mm: float, z_mm: float | None = None):
        """(centre on the inset face (3,), right, up, normal) unit vectors, mm;
        `z_mm`: a voxel's height when not a cube (a planar tile's thickness)."""
        s = voxel_size_mm if z_mm is None else np.array([voxel_size_mm, voxel_size_mm, z_mm])
        n = DIR_VECTORS[self.direction].astype(float)
        up = DIR_VECTORS[self.up].astype(float)
        right = np.cross(up, n)
        centre = (np.asarray(self.voxel, float) + 0.5 + 0.5 * n) * s - inset_mm * n
        return centre, right, up, n

    def to_dict(self) -> dict:
        return {
            "text": self.text,
            "kind": self.kind,
            "voxel": [int(c) for c in self.voxel],
            "direction": DIR_NAMES[self.direction],
            "up": DIR_NAMES[self.up],
            "depth_mm": round(self.depth_mm, 3),
            "height_mm": round(self.height_mm, 3),
        }


def up_direction(face_dir_print: int) -> int:
    """Text up in print coordinates: +z on a side wall, +y on a top or bed face."""
    return 2 if face_dir_print in (4, 5) else 4


class TextCutter:
    """Makes text solids with cadquery, one per distinct string (cadquery is
    slow to import and to outline, so the unit solids are cached here)."""

    def __init__(self, font_path=None):
        if font_path is None:
            from dissect.render.draw import font_path as _fp

            font_path = _fp()
        self.font_path = str(font_path)
        self._unit: dict[str, SolidMesh] = {}

    def unit_text(self, text: str) -> SolidMesh:
        """The text as a closed mesh: its outline's bounding box centred on the
        origin in x and y, z from 0 to 1 (mm; fontsize 10)."""
        if text not in self._unit:
            import cadquery as cq

            shape = (
                cq.Workplane("XY")
                .text(
                    text,
                    10.0,
                    1.0,
                    fontPath=self.font_path,
                    kind="regular",
                    halign="center",
                    valign="center",
                    combine=False,
                )
                .val()
            )
            verts, tris = shape.tessellate(0.005, 0.2)
            v = np.array([(p.x, p.y, p.z) for p in verts], dtype=float)
            f = np.asarray(tris, dtype=np.int64)
            lo, hi = v.min(0), v.max(0)
            v[:, :2] -= (lo[:2] + hi[:2]) / 2
            # welding: OpenCascade tessellates each face separately
            import manifold3d as m3

            mesh = m3.Mesh64(vert_properties=v, tri_verts=f.astype(np.uint32))
            try:
                m = manifold_of(mesh, merge=True)
            except ValueError as e:
                raise RuntimeError(
                    f"the outline of text {text!r} is not a closed solid ({e})"
                ) from None
            self._unit[text] = from_manifold(m)
        return self._unit[text]

    def cutter(
        self,
        label: LabelPlacement,
        voxel_size_mm: float,
        inset_mm: float,
        z_mm: float | None = None,
    ) -> SolidMesh:
        """The solid to subtract: the text sized to the face's flat rectangle
        (a square for cubic voxels; `z_mm`, a planar tile's thickness, is the
        height of its side faces), from `depth_mm` below the face to
        OVERSHOOT above it. Sets label.height_mm / width_mm."""
        frame = label.frame(voxel_size_mm, inset_mm, z_mm)
        if z_mm is None:
            flat_w = flat_h = voxel_size_mm - 2 * inset_mm
        else:  # the face's extent along the text's right and up (mm)
            pitch = np.array([voxel_size_mm, voxel_size_mm, z_mm], float)
            flat_w = float(np.abs(frame[1]) @ pitch) - 2 * inset_mm
            flat_h = float(np.abs(frame[2]) @ pitch) - 2 * inset_mm
        mesh, label.width_mm, label.height_mm = self.text_solid(
            label.text, frame, (FILL * flat_w, FILL * flat_h), label.depth_mm
        )
        return mesh

    def text_solid(self, text: str, frame, box_mm, depth_mm: float):
        """The solid that engraves `text` into a face: (mesh, width mm, height mm).
        `frame` = (centre on the face (3,), right, up, outward normal) in mm and
        unit vectors; the text's bounding box is scaled to fit `box_mm` (width
        along right, height along up), centred on the centre, from `depth_mm`
        below the face to OVERSHOOT above it."""
        unit = self.unit_text(text)
        lo, hi = unit.vertices.min(0), unit.vertices.max(0)
        w, h = hi[0] - lo[0], hi[1] - lo[1]
        k = min(box_mm[0] / w, box_mm[1] / h)
        v = unit.vertices * np.array([k, k, depth_mm + OVERSHOOT])
        v[:, 2] -= depth_mm
        centre, right, up, n = frame
        axes = np.stack([right, up, n], 1)  # columns: text x, y, z in piece coordinates
        return SolidMesh(v @ axes.T + centre, unit.faces.copy()), float(w * k), float(h * k)


def engrave(solid, cutter_mesh: SolidMesh):
    """solid (manifold3d.Manifold) minus the text cutter."""
    return solid - to_manifold(cutter_mesh)
