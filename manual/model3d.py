"""The interactive 3D view's data: the pieces of every form as voxel boxes
and, per manual step, which piece moves and along which path (plain data,
written as JSON into manual.html for manual/viewer/viewer.js).

Coordinates are voxel units of each form's grid (voxel (x, y, z) spans
[x, x+1] x [y, y+1] x [z, z+1]), +z up, as in puzzle.json; a box is
[x0, y0, z0, x1, y1, z1] with the upper corner excluded
(dissect.core.boxes.merge_boxes: the cover the simulator uses too).
Cameras are the pictures' (dissect.render.draw.Camera: azimuth 0 looks
along +y from the -y "front" side, elevation above the horizon, degrees),
so each live view opens where its picture was taken.

- `forms[k].pieces[j].explode`: the offset (voxels) of the piece in the form's
  exploded view: away from the form's centre, the piece's centroid distance
  times the smallest factor of EXPLODE_FACTORS at which no two pieces' boxes
  overlap (the largest when none is clear).
- `steps[i].path`: for an insertion or removal, the offset (voxels) between
  the piece in place and the piece slid clear of the rest along its removal
  direction (the distance the step picture draws it out,
  dissect.manual.scene.clear_shift); an insertion travels from `path` to 0,
  a removal from 0 to `path`. A first piece has none.
"""

from __future__ import annotations

import numpy as np

from dissect.core.boxes import merge_boxes
from dissect.core.grid import DIR_INDEX, DIR_VECTORS
from dissect.core.puzzle import Puzzle
from dissect.render.draw import Camera, mute, piece_color

from .compose import cover_view
from .scene import DEFAULT_CAMERA, MUTE, clear_shift, gap_voxels

FORMAT = "dissect-manual-3d"
VERSION = 1
EXPLODE_FACTORS = (0.6, 0.8, 1.0, 1.3, 1.6, 2.0, 2.5, 3.0)


def _hex(rgb) -> str:
    return "#%02x%02x%02x" % tuple(int(c) for c in rgb)


def _boxes(voxels: np.ndarray) -> list[list[int]]:
    return [[*map(int, b[0]), *map(int, b[1])] for b in merge_boxes(voxels)]


def _overlap(boxes: list[np.ndarray], offsets: np.ndarray) -> bool:
    """Whether two pieces' boxes, each piece moved by its offset, overlap (by
    more than 1e-6 voxels along every axis)."""
    lo = np.concatenate([b[:, 0] + o for b, o in zip(boxes, offsets)])
    hi = np.concatenate([b[:, 1] + o for b, o in zip(boxes, offsets)])
    owner = np.concatenate([np.full(len(b), i) for i, b in enumerate(boxes)])
    sep = (lo[:, None, :] >= hi[None, :, :] - 1e-6) | (hi[:, None, :] <= lo[None, :, :] + 1e-6)
    touching = ~sep.any(-1) & (owner[:, None] != owner[None, :])
    return bool(touching.any())


def explode_offsets(labels: np.ndarray, ids: list[int]) -> dict[int, list[float]]:
    """Each piece's offset (voxels) in the exploded view of a form (module doc)."""
    vox = {pid: np.argwhere(labels == pid) for pid in ids}
    centre = np.argwhere(labels > 0).mean(0)
    away = np.array([vox[p].mean(0) - centre for p in ids])
    boxes = [merge_boxes(vox[p]).astype(float) for p in ids]
    factor = EXPLODE_FACTORS[-1]
    for f in EXPLODE_FACTORS:
        if not _overlap(boxes, f * away):
            factor = f
            break
    return {p: np.round(factor * a, 3).tolist() for p, a in zip(ids, away)}


def step_path(labels: np.ndarray, move) -> list[int] | None:
    """The offset between the moving piece in place and slid clear (module doc)."""
    if move.removal is None:
        return None
    piece_vox = np.argwhere(labels == move.piece)
    rest = (
        np.argwhere(np.isin(labels, list(move.present))) if move.present else np.zeros((0, 3), int)
    )
    s = clear_shift(piece_vox, rest, move.removal, gap_voxels(labels.shape))
    return (DIR_VECTORS[DIR_INDEX[move.removal]] * s).astype(int).tolist()


def _camera(c: Camera) -> dict:
    return {"azimuth": float(c.azimuth), "elevation": float(c.elevation)}


def scene_data(
    puzzle: Puzzle,
    sections,
    anchors: list[list[str]],
    cameras: list[list[Camera]],
    aspects: dict,
) -> dict:
    """The view's data for `puzzle` and its plan (`sections`, sequence.plan):
    `anchors` / `cameras` per section and move (the step pages' anchors and
    their pictures' cameras); `aspects` = {"step": h/w, "cover": h/w} of the
    pictures the views replace."""
    forms = []
    for form in puzzle.forms:
        ids = sorted(int(v) for v in np.unique(form.labels) if v > 0)
        offsets = explode_offsets(form.labels, ids)
        forms.append(
            {
                "name": form.name,
                "dims": [int(d) for d in form.dims],
                "pieces": [
                    {
                        "id": p,
                        "boxes": _boxes(np.argwhere(form.labels == p)),
                        "explode": offsets[p],
                    }
                    for p in ids
                ],
            }
        )
    steps = []
    for sec, sec_anchors, sec_cameras in zip(sections, anchors, cameras):
        labels = puzzle.forms[sec.form].labels
        for m, anchor, cam in zip(sec.moves, sec_anchors, sec_cameras):
            steps.append(
                {
                    "view": anchor,
                    "form": sec.form,
                    "piece": m.piece,
                    "kind": m.kind,
                    "present": list(m.present),
                    "removal": m.removal,
                    "motion": m.motion,
                    "path": step_path(labels, m),
                    "camera": _camera(cam),
                }
            )
    return {
        "format": FORMAT,
        "version": VERSION,
        "units": "voxels",
        "up": "+z",
        "colors": {
            str(p.id): {
                "piece": _hex(piece_color(p.id)),
                "muted": _hex(mute(piece_color(p.id), MUTE)),
            }
            for p in puzzle.pieces
        },
        "aspect": {"step": float(aspects["step"]), "cover": float(aspects["cover"])},
        "forms": forms,
        "covers": [
            {"view": cover_view(k), "form": k, "camera": _camera(DEFAULT_CAMERA)}
            for k in range(len(puzzle.forms))
        ],
        "steps": steps,
    }
