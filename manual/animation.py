"""`--gif`: an animation of the reconfiguration.

The pieces of form k slide out one by one along their removal directions (in
its disassembly order), then the pieces of form k+1 slide in along their
insertion directions (the reverse order), all from one fixed camera so the
reader sees the whole change. A one-form puzzle is taken apart and rebuilt.
Motion is in voxel units; frame durations in milliseconds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from dissect.core.grid import DIR_INDEX, DIR_VECTORS
from dissect.core.progress import Progress
from dissect.core.puzzle import Puzzle
from dissect.render.draw import piece_color

from .scene import (
    DEFAULT_CAMERA,
    TOP,
    Faces,
    bold_font,
    clear_shift,
    flat,
    gap_voxels,
    paint,
    piece_faces,
    static_faces,
    union_bounds,
)
from .sequence import Section, build_section, takeapart_section

MOVE_MS, HOLD_MS, END_MS = 60, 700, 1500


def _sequence(puzzle, sections: list[Section]) -> list[Section]:
    if len(puzzle.forms) > 1:
        return list(sections[1:])
    return [takeapart_section(puzzle.forms[0], 0), build_section(puzzle.forms[0], 0)]


def _ease(t: float) -> float:
    return 0.5 - 0.5 * np.cos(np.pi * t)


def _shift(labels, move) -> np.ndarray:
    piece_vox = np.argwhere(labels == move.piece)
    rest_vox = np.argwhere(np.isin(labels, list(move.present)))
    # half the manual's gap: one fixed framing must hold every slid-out piece
    s = clear_shift(piece_vox, rest_vox, move.removal, max(1, gap_voxels(labels.shape) // 2))
    return DIR_VECTORS[DIR_INDEX[move.removal]] * s


def _caption(img: Image.Image, text: str) -> Image.Image:
    d = ImageDraw.Draw(img)
    d.text((10, 8), text, fill=(40, 40, 40), font=bold_font(max(10, img.width // 36)))
    return img


def write_gif(
    puzzle: Puzzle,
    sections: list[Section],
    path,
    size=(480, 380),
    frames_per_move: int = 8,
    progress: Progress | None = None,
) -> int:
    """Write the animation to `path` (frames of `size` pixels, `frames_per_move`
    per move); returns the number of frames. `progress(moves done, moves, note)`
    follows the moves."""
    seq = _sequence(puzzle, sections)
    colors = {p.id: piece_color(p.id) for p in puzzle.pieces}
    # One framing for the whole film: every form box and every slid-out piece.
    boxes, plans = [], []
    for sec in seq:
        labels = puzzle.forms[sec.form].labels
        boxes.append((np.zeros(3), np.array(labels.shape, float)))
        for m in sec.moves:
            if m.removal is None:
                plans.append((sec, m, None, None))
                continue
            sh = _shift(labels, m)
            pf = piece_faces(labels, m.piece)
            boxes.append(pf.shifted(sh).bounds())
            plans.append((sec, m, pf, sh))
    bounds = union_bounds(*boxes)

    frames: list[Image.Image] = []
    durations: list[int] = []

    # a planar puzzle's film is seen from above, as its pages are
    camera = TOP if all(flat(f.labels) for f in puzzle.forms) else DEFAULT_CAMERA

    def frame(faces: Faces, text: str, ms: int):
        img, _ = paint(faces, colors, camera, bounds, size, supersample=2)
        # Flat-shaded faces need no dithering; the fast octree keeps a
        # 400-frame film to a few seconds (median cut is ten times slower).
        frames.append(
            _caption(img, text).quantize(
                255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
            )
        )
        durations.append(ms)

    names = [f.name for f in puzzle.forms]
    for j, (sec, m, pf, sh) in enumerate(plans):
        labels = puzzle.forms[sec.form].labels
        name = names[sec.form]
        rest = static_faces(labels, m.present)
        if m.kind == "place":
            frame(rest + piece_faces(labels, m.piece), f"Building {name}", HOLD_MS)
            continue
        verb = "out" if m.kind == "remove" else "in"
        text = (
            f"{'Taking apart' if m.kind == 'remove' else 'Building'} {name}: piece {m.piece} {verb} "
            f"along {m.motion.replace('-', chr(0x2212))}"
        )
        if m.kind == "remove" and m.number == 1:
            frame(rest + pf, f"{name}", HOLD_MS)
        for i in range(1, frames_per_move + 1):
            t = _ease(i / frames_per_move)
            frac = t if m.kind == "remove" else 1.0 - t
            frame(rest + pf.shifted(sh * frac), text, MOVE_MS)
        if m.kind == "insert" and m.number == m.of:
            frame(rest + pf, f"{name}: done", END_MS)
        if progress is not None:
            progress(j + 1, len(plans), f"animation {j + 1}/{len(plans)} moves")
    frames[0].save(Path(path), save_all=True, append_images=frames[1:], duration=durations, loop=0)
    return len(frames)
