"""write_manual: puzzle (+ fab manifest, + sim report) -> DIR/manual.pdf,
DIR/manual.html, DIR/images/*.png, DIR/viewer/ (the HTML's 3D view: three.js
and viewer.js), DIR/manual.json [, DIR/reconfigure.gif].

The whole folder is built beside DIR and swapped in for it only when the
manual is complete (dissect.core.io.replaced_dir), so a failure leaves DIR
as it was and a success leaves nothing of an earlier manual. `manual.json`
indexes the pages and, per step, the camera, the arrow (image pixels and
voxel coordinates) and the view scores.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from dissect.core import jsonfmt
from dissect.core.errors import InputError
from dissect.core.io import check_output_dir, replaced_dir
from dissect.core.progress import Progress
from dissect.core.puzzle import Puzzle, load

from . import compose as C
from .assets import THREE_VERSION, copy_viewer
from .document import Viewer
from .html import write_html
from .inputs import read_fab, read_sim
from .model3d import scene_data
from .pdf import missing_glyphs, write_pdf
from .scene import common_scale, render_form, render_piece, shoot_move, view_name
from .sequence import plan

STEP_ASPECT = 0.76
COVER_ASPECT = 0.8
PART_ASPECT = 0.7


def _cross_check(puzzle, fab, sim) -> list[str]:
    """Mismatches between the optional inputs and the puzzle (shown, not fatal)."""
    out = []
    if fab is not None and fab.pieces:
        ids = set(puzzle.ids)
        if set(fab.pieces) != ids:
            out.append(
                f"the fab manifest lists pieces {sorted(fab.pieces)[:8]}, the puzzle has "
                f"{len(ids)} pieces {sorted(ids)[:8]}: was it made from this puzzle?"
            )
    if sim is not None and sim.forms:
        names = {f.name for f in puzzle.forms}
        unknown = [f.name for f in sim.forms if f.name not in names]
        if unknown:
            out.append(f"the sim report names forms {unknown[:4]} that are not in the puzzle")
    return out


def write_manual(
    puzzle: Puzzle | str | Path,
    out_dir,
    fab_dir=None,
    sim_report=None,
    gif: bool = False,
    progress: Progress | None = None,
    title: str | None = None,
    image_width: int = 1000,
    count: dict | None = None,
) -> dict:
    """Write the manual of `puzzle` (a dissect.core.puzzle.Puzzle or a path) into `out_dir`.

    fab_dir: the output directory of `dissect fab` (reads its manifest.json).
    sim_report: path to the `dissect sim` JSON, or the parsed dict.
    gif: also DIR/reconfigure.gif. progress: called after each page and picture.
    title: the cover's and footers' (default: the puzzle's meta title or name,
    else its form names). image_width: step pictures are image_width x 0.76
    image_width pixels (300..4000). count: the puzzle's assemblies counted
    (dissect.solver.count.count_puzzle's dict; the cover says them).
    Returns {"pdf", "html", "gif", "viewer", "index", "images", "pages", "steps",
    "valid", "warnings", "dir"}: the written paths (viewer: the 3D view's
    scripts), the page count and per-step details."""
    from dissect.core.verify import verify

    inputs = [sim_report if not isinstance(sim_report, dict) else None, fab_dir]
    if not isinstance(puzzle, Puzzle):
        inputs.append(puzzle)
        puzzle = load(puzzle)
    if not (300 <= int(image_width) <= 4000):
        raise InputError(f"image width {image_width} px is outside 300..4000")
    out_dir = check_output_dir(out_dir, inputs=inputs)
    fab = read_fab(fab_dir) if fab_dir is not None else None
    sim = read_sim(sim_report) if sim_report is not None else None
    sections = plan(puzzle)
    title = title or C.default_title(puzzle)
    warnings = _cross_check(puzzle, fab, sim)
    blocked = C.blocked_steps(puzzle, sections)
    for si, sec in enumerate(sections):
        for m, b in zip(sec.moves, blocked[si]):
            if b:
                warnings.append(
                    f"{C.section_title(puzzle, sec)}, step {m.number}: piece {m.piece} is blocked "
                    f"along {m.removal}"
                )
    report = verify(puzzle)

    n_steps = sum(len(s.moves) for s in sections)
    total = len(puzzle.forms) + len(puzzle.pieces) + n_steps + 4 + (1 if gif else 0)
    done = [0]

    def tick(note: str):
        done[0] += 1
        if progress is not None:
            progress(done[0], total, note)

    w = int(image_width)
    step_size = (w, int(round(w * STEP_ASPECT)))
    written: list[str] = []
    with replaced_dir(out_dir) as tmp:
        (tmp / "images").mkdir()

        def save(img, name: str) -> str:
            rel = f"images/{name}"
            img.save(tmp / rel, optimize=False)
            written.append(name)
            return rel

        cover = []
        for k, form in enumerate(puzzle.forms):
            cw = max(300, int(w * 0.8))
            cover.append(
                save(
                    render_form(form.labels, (cw, int(round(cw * COVER_ASPECT)))),
                    f"form-{k + 1}.png",
                )
            )
            tick(f"cover {form.name}")
        pw = max(240, int(w * 0.48))
        part_size = (pw, int(round(pw * PART_ASPECT)))
        scale = common_scale([p.placed(0) for p in puzzle.pieces], part_size)
        parts = {}
        for p in puzzle.pieces:
            parts[p.id] = save(
                render_piece(p.placed(0), p.id, part_size, scale=scale), f"part-{p.id:02d}.png"
            )
            tick(f"piece {p.id}")

        shots, steps_index, anchors, cameras = [], [], [], []
        page = 1 + math.ceil(len(puzzle.pieces) / C.PARTS_PER_PAGE)
        prev = None
        for si, sec in enumerate(sections):
            labels = puzzle.forms[sec.form].labels
            row, recs = [], []
            anchors.append([C.step_anchor(si, m) for m in sec.moves])
            cameras.append([])
            for m, b in zip(sec.moves, blocked[si]):
                shot = shoot_move(labels, m, step_size, previous=prev)
                prev = shot.camera
                cameras[-1].append(shot.camera)
                page += 1
                src = save(shot.image, f"step-{si + 1:02d}-{m.number:02d}.png")
                row.append(
                    {
                        "src": src,
                        "aspect": step_size[1] / step_size[0],
                        "view": view_name(shot.camera),
                        "blocked": b,
                    }
                )
                recs.append(
                    {
                        "page": page,
                        "image": src,
                        "view_3d": anchors[-1][len(recs)],
                        "kind": m.kind,
                        "piece": m.piece,
                        "removal": m.removal,
                        "motion": m.motion,
                        "present": list(m.present),
                        "number": m.number,
                        "of": m.of,
                        "camera": {
                            "azimuth": shot.camera.azimuth,
                            "elevation": shot.camera.elevation,
                        },
                        "view": view_name(shot.camera),
                        "arrow_px": None
                        if shot.arrow_px is None
                        else np.round(shot.arrow_px, 2).tolist(),
                        "arrow_voxels": shot.arrow_3d,
                        "shift_voxels": shot.shift.astype(int).tolist(),
                        "tag_px": shot.tag_px,
                        "view_scores": shot.scores,
                        "blocked": b,
                    }
                )
                tick(f"{sec.kind} {puzzle.forms[sec.form].name} step {m.number}/{m.of}")
            shots.append(row)
            steps_index.append(
                {
                    "kind": sec.kind,
                    "form": puzzle.forms[sec.form].name,
                    "title": C.section_title(puzzle, sec),
                    "steps": recs,
                }
            )

        gif_name = None
        if gif:
            from .animation import write_gif

            gif_name = "reconfigure.gif"
            gw = max(320, w // 2)
            write_gif(
                puzzle,
                sections,
                tmp / gif_name,
                size=(gw, int(round(gw * 0.8))),
                progress=None
                if progress is None
                else (lambda j, n, note: progress(done[0], total, note)),
            )
            tick("reconfigure.gif")
        doc = C.compose(
            puzzle,
            title,
            sections,
            {
                "cover": cover,
                "cover_aspect": COVER_ASPECT,
                "parts": parts,
                "part_aspect": PART_ASPECT,
                "steps": shots,
                "gif": gif_name,
            },
            report,
            fab,
            sim,
            warnings,
            count=count,
        )
        scripts = copy_viewer(tmp)
        doc.viewer = Viewer(
            scene_data(
                puzzle,
                sections,
                anchors,
                cameras,
                {"step": step_size[1] / step_size[0], "cover": COVER_ASPECT},
            ),
            scripts,
        )
        tick("3D view")
        missing = missing_glyphs(doc)
        if missing:
            warnings.append(
                f"the PDF font (DejaVu Sans: Latin, Greek, Cyrillic) has no glyph for "
                f"{' '.join(missing[:12])}{' …' if len(missing) > 12 else ''}; the PDF leaves "
                "them out, manual.html shows them"
            )
        pages = write_pdf(doc, tmp)
        tick("manual.pdf")
        write_html(doc, tmp)
        tick("manual.html")
        index = {
            "title": title,
            "pages": pages,
            "pdf": "manual.pdf",
            "html": "manual.html",
            "gif": gif_name,
            "viewer": {"scripts": scripts, "three_js": THREE_VERSION},
            "valid": report["valid"],
            "inputs": {
                "fab": None if fab is None else fab.path,
                "sim": None if sim is None else sim.source,
            },
            "sections": steps_index,
            "warnings": warnings,
        }
        (tmp / "manual.json").write_text(jsonfmt.dumps(index), encoding="utf-8")
        tick("manual.json")

    def full(rel):
        return None if rel is None else str(out_dir / rel)

    steps = [
        dict(r, image=full(r["image"]), section=s["title"]) for s in steps_index for r in s["steps"]
    ]
    return {
        "dir": str(out_dir),
        "pdf": full("manual.pdf"),
        "html": full("manual.html"),
        "gif": full(gif_name),
        "viewer": [full(s) for s in scripts],
        "index": full("manual.json"),
        "images": [full(f"images/{n}") for n in written],
        "pages": pages,
        "steps": steps,
        "valid": report["valid"],
        "warnings": warnings,
    }
