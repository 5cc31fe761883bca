"""Preview pictures of designed puzzles (PNG): each form with its pieces
coloured, and every piece alone on a grid. Voxel units, +z up."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from dissect.core.puzzle import Puzzle

from .draw import Camera, piece_color, render, side_by_side, text_font

# a form one voxel thick (a planar puzzle's tiles on a table) is seen from above
FROM_ABOVE = Camera(0.0, 89.9)


def _camera(shape) -> Camera:
    return FROM_ABOVE if shape[2] == 1 else Camera()


def form_image(
    labels: np.ndarray, size=(520, 440), camera: Camera | None = None, grey_label: int | None = None
) -> Image.Image:
    colors = {int(v): piece_color(int(v)) for v in np.unique(labels) if v > 0}
    if grey_label is not None and grey_label in colors:
        colors[grey_label] = (175, 175, 175)
    return render(labels, colors, camera or _camera(labels.shape), size)


def pieces_image(puzzle: Puzzle, cell=(170, 150), columns: int = 6) -> Image.Image:
    """Every piece alone (in its form-0 orientation), labelled with its id."""
    n = len(puzzle.pieces)
    rows = (n + columns - 1) // columns
    out = Image.new("RGB", (cell[0] * columns, cell[1] * rows), "white")
    draw = ImageDraw.Draw(out)
    font = text_font(14)
    span = max(int(p.voxels.max()) + 1 for p in puzzle.pieces)
    flat = all(int(p.voxels[:, 2].max()) == 0 for p in puzzle.pieces)
    dims = (span, span, 1 if flat else span)
    for i, p in enumerate(puzzle.pieces):
        g = np.zeros(dims, np.int32)
        g[tuple(p.voxels.T)] = p.id
        img = render(g, {p.id: piece_color(p.id)}, _camera(dims), cell, bounds=((0, 0, 0), dims))
        x, y = (i % columns) * cell[0], (i // columns) * cell[1]
        out.paste(img, (x, y))
        draw.text((x + 6, y + 4), f"{p.id}  ({p.size})", fill=(30, 30, 30), font=font)
    return out


def _title(form) -> str:
    """A form's name, and its mesh's up axis when its source records one (solver.upaxis)."""
    up = form.source.get("up") if isinstance(form.source, dict) else None
    if not isinstance(up, str) or not up:
        return form.name
    shown = up if up[0] in "+-" else "+" + up
    return f"{form.name}  (up: mesh {shown}{', auto' if 'up_auto' in form.source else ''})"


def puzzle_overview(puzzle: Puzzle) -> Image.Image:
    forms = [form_image(f.labels) for f in puzzle.forms]
    top = side_by_side(forms, [_title(f) for f in puzzle.forms])
    pieces = pieces_image(puzzle, columns=max(3, top.width // 170))
    out = Image.new("RGB", (max(top.width, pieces.width), top.height + pieces.height), "white")
    out.paste(top, (0, 0))
    out.paste(pieces, (0, top.height))
    return out
