"""Laser-cut sheets of a planar (2D) puzzle: one SVG cut file per sheet.

A planar puzzle's pieces are tiles one cell thick (shared/puzzle-format.md, "Planar
(2D) puzzles"), cut from sheet material by a laser. Each tile's outline is traced
from its cells (piece voxels, local coordinates, x right and y up; a cell is
`voxel_mm` on a side) as closed rectilinear loops, outer loops counter-clockwise,
holes clockwise, where two cells of a tile meet only at a corner the loops stay
apart. Every edge of a loop moves outward by

    offset = kerf / 2 - clearance / 2

(the beam burns away half its kerf on each side of the path, so the path runs half
a kerf outside the tile; and, as the printed pieces are, every outer face moves in
by half the clearance so that mating tiles have that gap): on a rectilinear loop
the corners of the moved edges are v + offset (n_in + n_out) with n the edges'
outward normals, exact for 90-degree corners.

The tiles (their bounding boxes grown by `spacing_mm`) are nested on as few sheets
of `sheet_width_mm` x `sheet_height_mm` (minus a margin) as the plate packer
(fab.plates.pack, rectpack, 90-degree turns allowed) finds. A tile may be cut
either side up (a planar puzzle may turn its tiles over).

Each sheet_K.svg is in millimetres (width/height in mm, viewBox in mm, SVG's y
down) with two layers (Inkscape layers, also plain groups by id): `cut`, the
outlines as red (#ff0000) hairlines (0.1 mm stroke, no fill), and `engrave`, each
tile's id as filled blue (#0000ff) outlines of DejaVu Sans (matplotlib's TextPath,
so no font is needed on the laser's computer), centred on the cell furthest from
the tile's edge. Laser software maps the colours to cut and engrave.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from dissect.core.errors import InputError

from .plates import pack

CUT_COLOUR, ENGRAVE_COLOUR = "#ff0000", "#0000ff"
HAIRLINE_MM = 0.1
MARGIN_MM = 5.0
TEXT_HEIGHT = 0.45  # of a cell: the id's glyph height


@dataclass(frozen=True)
class LaserSettings:
    """Lengths in mm: the sheet, the beam's kerf, the fit's clearance, a cell's edge."""

    sheet_width_mm: float
    sheet_height_mm: float
    kerf_mm: float
    clearance_mm: float
    voxel_mm: float
    spacing_mm: float = 3.0
    labels: bool = True

    @property
    def offset_mm(self) -> float:
        return self.kerf_mm / 2 - self.clearance_mm / 2


def cells_of(voxels: np.ndarray, turned: bool = False) -> np.ndarray:
    """A tile's cells as a (w, h) bool grid from its local voxels (z = 0);
    turned: a quarter turn counter-clockwise, (x, y) -> (-y, x)."""
    v = np.asarray(voxels)[:, :2]
    if turned:
        v = np.stack([-v[:, 1], v[:, 0]], 1)
    v = v - v.min(0)
    g = np.zeros(tuple(v.max(0) + 1), bool)
    g[tuple(v.T)] = True
    return g


def loops(cells: np.ndarray) -> list[np.ndarray]:
    """The boundary loops of the cells (corner points, cell units, y up), material
    on the left (outer loops counter-clockwise, holes clockwise), collinear
    corners dropped. At a corner two loops share, each turns left (keeps to its cell)."""
    g = np.pad(cells.astype(bool), 1)
    out: dict[tuple, list[tuple]] = {}
    for x, y in np.argwhere(g):
        x0, y0 = x - 1, y - 1  # back to the unpadded cell
        if not g[x, y - 1]:
            out.setdefault((x0, y0), []).append((x0 + 1, y0))
        if not g[x + 1, y]:
            out.setdefault((x0 + 1, y0), []).append((x0 + 1, y0 + 1))
        if not g[x, y + 1]:
            out.setdefault((x0 + 1, y0 + 1), []).append((x0, y0 + 1))
        if not g[x - 1, y]:
            out.setdefault((x0, y0 + 1), []).append((x0, y0))
    result = []
    while out:
        start = min(out)
        pts, prev, cur = [start], None, start
        while True:
            nxt = out[cur]
            if len(nxt) == 1 or prev is None:
                q = nxt[0]
            else:  # two ways on: the left turn relative to the way in
                din = (cur[0] - prev[0], cur[1] - prev[1])
                q = max(nxt, key=lambda p: din[0] * (p[1] - cur[1]) - din[1] * (p[0] - cur[0]))
            nxt.remove(q)
            if not nxt:
                del out[cur]
            prev, cur = cur, q
            if cur == start:
                break
            pts.append(cur)
        result.append(_simplify(np.array(pts, float)))
    return result


def _simplify(p: np.ndarray) -> np.ndarray:
    a, b = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
    cross = (p[:, 0] - a[:, 0]) * (b[:, 1] - p[:, 1]) - (p[:, 1] - a[:, 1]) * (b[:, 0] - p[:, 0])
    return p[cross != 0]


def offset(loop: np.ndarray, d: float) -> np.ndarray:
    """Every edge of a rectilinear loop (material on its left) moved outward by d."""
    e_out = np.roll(loop, -1, axis=0) - loop
    e_in = loop - np.roll(loop, 1, axis=0)

    def normal(e):  # outward: the right-hand normal of an edge with material on its left
        u = e / np.linalg.norm(e, axis=1, keepdims=True)
        return np.stack([u[:, 1], -u[:, 0]], 1)

    return loop + d * (normal(e_in) + normal(e_out))


def _path_d(rings, to_svg) -> str:
    parts = []
    for r in rings:
        q = to_svg(r)
        parts.append("M " + " L ".join(f"{x:.3f} {y:.3f}" for x, y in q) + " Z")
    return " ".join(parts)


def _label(text: str, centre_mm, height_mm: float, to_svg) -> str:
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import TextPath

    from dissect.render.draw import font_path

    tp = TextPath((0, 0), text, size=10.0, prop=FontProperties(fname=str(font_path())))
    polys = [np.asarray(p, float) for p in tp.to_polygons() if len(p) >= 3]
    allp = np.concatenate(polys)
    lo, hi = allp.min(0), allp.max(0)
    k = height_mm / max(hi[1] - lo[1], 1e-9)
    c = (lo + hi) / 2
    return _path_d([(p - c) * k + np.asarray(centre_mm) for p in polys], to_svg)


def write_sheets(pieces, st: LaserSettings, out_dir: Path) -> dict:
    """Nest the tiles of `pieces` (dissect.core.puzzle.Piece) on sheets and write
    out_dir/sheet_K.svg; returns the manifest's `laser` entry. InputError when a
    tile does not fit a sheet."""
    s, d = st.voxel_mm, st.offset_mm
    usable = (st.sheet_width_mm - 2 * MARGIN_MM, st.sheet_height_mm - 2 * MARGIN_MM)
    if min(usable) <= 0:
        raise InputError(f"the sheet must be larger than twice its {MARGIN_MM:g} mm margin")
    boxes = []
    for p in pieces:
        g = cells_of(p.voxels)
        w, h = g.shape[0] * s + 2 * d, g.shape[1] * s + 2 * d
        if not ((w <= usable[0] and h <= usable[1]) or (h <= usable[0] and w <= usable[1])):
            raise InputError(
                f"piece {p.id} ({w:.1f} x {h:.1f} mm) does not fit a sheet of "
                f"{st.sheet_width_mm:g} x {st.sheet_height_mm:g} mm less its margin; "
                "give a larger `sheet_width_mm` / `sheet_height_mm` or a smaller `voxel_size_mm`"
            )
        boxes.append((w, h))
    slots = pack(boxes, usable, st.spacing_mm)
    nsheets = max(sl.plate for sl in slots)
    out_dir.mkdir(parents=True, exist_ok=True)
    sheets = []
    for k in range(1, nsheets + 1):
        cut, engrave, ids = [], [], []
        for p, sl in zip(pieces, slots):
            if sl.plate != k:
                continue
            g = cells_of(p.voxels, sl.turned)
            x0, y0 = MARGIN_MM + sl.x_mm + d, MARGIN_MM + sl.y_mm + d

            def to_svg(r, x0=x0, y0=y0):  # tile mm (y up) -> sheet mm (SVG: y down)
                return np.stack([x0 + r[:, 0], st.sheet_height_mm - (y0 + r[:, 1])], 1)

            rings = [offset(lp * s, d) for lp in loops(g)]
            cut.append(f'<path id="piece-{p.id}" d="{_path_d(rings, to_svg)}"/>')
            if st.labels:
                depth = ndimage.distance_transform_edt(np.pad(g, 1))[1:-1, 1:-1]
                cx, cy = np.unravel_index(int(np.argmax(depth)), g.shape)
                text = _label(str(p.id), ((cx + 0.5) * s, (cy + 0.5) * s), TEXT_HEIGHT * s, to_svg)
                engrave.append(f'<path id="label-{p.id}" d="{text}"/>')
            ids.append(p.id)
        name = f"sheet_{k}.svg"
        (out_dir / name).write_text(_svg(st, cut, engrave), encoding="utf-8")
        sheets.append({"file": f"{out_dir.name}/{name}", "pieces": ids})
    return {
        "sheet_mm": [st.sheet_width_mm, st.sheet_height_mm],
        "kerf_mm": st.kerf_mm,
        "clearance_mm": st.clearance_mm,
        "offset_mm": round(d, 6),
        "cell_mm": s,
        "layers": {"cut": CUT_COLOUR, "engrave": ENGRAVE_COLOUR},
        "sheets": sheets,
    }


def _svg(st: LaserSettings, cut: list[str], engrave: list[str]) -> str:
    w, h = st.sheet_width_mm, st.sheet_height_mm
    ink = 'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape"'
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" {ink} width="{w:g}mm" height="{h:g}mm" '
        f'viewBox="0 0 {w:g} {h:g}">',
        f'<g id="cut" inkscape:groupmode="layer" inkscape:label="cut" fill="none" '
        f'stroke="{CUT_COLOUR}" stroke-width="{HAIRLINE_MM:g}">',
        *cut,
        "</g>",
        f'<g id="engrave" inkscape:groupmode="layer" inkscape:label="engrave" '
        f'fill="{ENGRAVE_COLOUR}" fill-rule="evenodd" stroke="none">',
        *engrave,
        "</g>",
        "</svg>",
        "",
    ]
    return "\n".join(lines)
