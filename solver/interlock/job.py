"""Running `dissect interlock` and writing its outputs.

DIR/puzzle.json (one form), DIR/report.json, DIR/<shape>.png and
DIR/overview.png on success; DIR/partial/ (report.json, and for the tree its
deepest partial construction: partial.json + picture) on failure, never
DIR/puzzle.json. Everything is staged and moved into place only at the end
(solver.outputs.write_run).
"""

from __future__ import annotations

import numpy as np

from dissect.core.io import write_json_atomic
from dissect.core.progress import ProgressBar, warn
from dissect.solver.design.params import ShapeParams
from dissect.solver.outputs import write_run

from .methods import Result, failure_message, interlock, piece_sizes, summary, to_puzzle
from .request import Request
from .shape import load_shape


def run_interlock(
    spec: str,
    req: Request,
    out_dir,
    resolution: int = ShapeParams.resolution,
    up: str = ShapeParams.up_a,
    voxel_size_mm: float = ShapeParams.voxel_size_mm,
    quiet: bool = False,
) -> tuple[Result, str]:
    """Cut the shape `spec` (a mesh file, voxelized at `resolution` with its
    axis `up` up, or cube:N / box:AxBxC) as `req` asks and write the run into
    `out_dir` (the module doc), voxels of `voxel_size_mm` mm. Returns (result,
    failure message or ""). Raises InputError on bad input."""
    from dissect.core.verify import verify
    from dissect.solver.design.run import check_values

    from .methods import check_request

    check_values(voxel_size_mm=voxel_size_mm, time_limit_s=req.time_limit_s)
    shape = load_shape(spec, resolution, up)
    for w in shape.warnings:
        warn(w)
    check_request(shape.voxels, req)
    bar = ProgressBar("interlock", total=req.pieces, quiet=quiet)
    res = interlock(shape.occupancy, req, bar)
    bar.close("done" if res.labels is not None else "failed")
    res.report["shape"] = shape.name
    if shape.up is not None:
        res.report["up"] = {"axis": shape.up.signed, "rule": shape.up.rule, "why": shape.up.why}
    message = ""
    puzzle = None
    if res.labels is not None:
        meta = {
            "seed": req.seed,
            "generator": "dissect interlock",
            "parameters": {
                "pieces": req.pieces,
                "equal": req.equal,
                "model": req.model,
                "method": res.method,
                "shape": spec if shape.source.get("primitive") else shape.source.get("mesh"),
            },
            "tool_version": _version(),
        }
        if not shape.source.get("primitive"):
            meta["parameters"].update(resolution=resolution, up=up)
        puzzle = to_puzzle(shape, res.labels, res.directions, voxel_size_mm, meta)
        check = verify(puzzle)
        res.report["verify"] = summary(check)
        res.report["piece_sizes"] = piece_sizes(res.labels)
        if not check["valid"]:
            # never hand out an invalid puzzle (a bug if it happens: both methods check their result)
            message = "the puzzle failed the checker: " + check["reasons"][0]
            res.partial, res.labels, res.failure = res.labels, None, "invalid"
    else:
        message = failure_message(res, req)
    res.report["failure"] = message or None
    write_run(
        out_dir,
        puzzle if res.labels is not None else None,
        res.report,
        None
        if res.partial is None
        else lambda part: _write_partial(res.partial, shape, req.pieces, part),
    )
    return res, message


def _write_partial(labels: np.ndarray, shape, m: int, part) -> None:
    """The deepest partial construction of the tree: pieces 1..k, the
    remaining volume as label m + 1 (grey in the picture)."""
    from dissect.render.preview import form_image

    done = sorted(set(np.unique(labels).tolist()) - {0, m + 1})
    write_json_atomic(
        part / "partial.json",
        {
            "format": "steady-dissection-partial",
            "pieces_done": len(done),
            "pieces_wanted": m,
            "forms": [
                {
                    "name": shape.name,
                    "dims": list(labels.shape),
                    "labels": labels.ravel().tolist(),
                    "remaining_label": m + 1,
                }
            ],
        },
    )
    form_image(labels, grey_label=m + 1).save(part / f"{shape.name}.png")


def _version() -> str:
    from dissect import __version__

    return __version__
