"""Running a design and writing its outputs (used by `design` and `build`)."""

from __future__ import annotations

import math

import numpy as np

from dissect.core import steadiness
from dissect.core.errors import InputError
from dissect.core.io import write_json_atomic
from dissect.core.progress import Progress, ProgressBar, warn
from dissect.render.preview import form_image
from dissect.solver.outputs import write_run
from dissect.solver.planar_input import check_pair, rasterize_pair
from dissect.solver.voxelize import form_names, voxelize_models

from .designer import DesignResult, check_forms, check_request, design_models
from .params import Params
from .portfolio import PortfolioParams
from .state import DELETED, Stats


def run_design(
    mesh_a,
    mesh_b,
    params: Params,
    *,
    resolution: int,
    up_a: str,
    up_b: str,
    voxel_size_mm: float,
    out_dir,
    quiet: bool = False,
    progress: Progress | None = None,
    portfolio: PortfolioParams | None = None,
    voxelized=None,
    more_meshes=(),
    up_more=(),
) -> DesignResult:
    """Voxelize, design and write DIR/puzzle.json, report.json and previews
    (or DIR/partial/ on failure). Raises InputError for bad input.

    `portfolio` with more than one job or a Ray cluster: seeds params.seed ..
    params.seed + jobs - 1 in parallel, one answer by its rule
    (design.portfolio). `voxelized`: the (a, b, vparams) of voxelize_pair when
    the caller has them (the meshes are then not read). `more_meshes`: a third,
    fourth ... shape (the planned design only), with the up axes `up_more` (one per
    mesh; missing ones: ShapeParams' default)."""
    check_values(voxel_size_mm=voxel_size_mm, time_limit_s=params.time_limit_s)
    meshes = [mesh_a, mesh_b, *more_meshes]
    ups = [up_a, up_b, *up_axes(up_more, len(more_meshes))]
    check_forms(len(meshes), params.method)
    if voxelized is None and check_pair(mesh_a, mesh_b):  # 2D inputs: a planar puzzle
        if more_meshes:
            raise InputError(
                f"{more_meshes[0]}: a planar (2D) puzzle has two forms; give two 2D inputs"
            )
        voxelized = rasterize_pair(mesh_a, mesh_b, resolution)
    if voxelized:
        a, b, vparams = voxelized[:3]
        models = [a, b, *voxelized[3:]]
    else:
        models, vparams = voxelize_models(meshes, resolution, ups=ups, names=form_names(*meshes))
    a, b, more = models[0], models[1], tuple(models[2:])
    for m in models:
        for w in m.mesh.warnings:
            warn(w)
    check_request(min(m.voxels for m in models), params.pieces)
    meta = {
        "voxelization": {k: v for k, v in vparams.items() if k != "count_search"},
        "meshes": [str(p) for p in meshes],
        "resolution": resolution,
        "up": ups,
    }
    if portfolio is not None and portfolio.many:
        from .portfolio import design_portfolio

        res = design_portfolio(
            a,
            b,
            params,
            portfolio,
            voxel_size_mm=voxel_size_mm,
            extra_meta=meta,
            quiet=quiet,
            progress=progress,
            more=more,
        )
        return _finish(res, models, vparams, params, out_dir)
    bar = ProgressBar("design", total=params.pieces, quiet=quiet)

    def on_progress(depth, stats):
        # the tree reports its statistics, the planned design a note on its phase (PlanProgress)
        tree = isinstance(stats, Stats)
        note = (
            f"backtracks {stats.backtracks} candidates {stats.candidates}" if tree else str(stats)
        )
        bar.update(depth, note=note)
        if progress:
            progress(
                depth,
                params.pieces,
                f"{depth} of {params.pieces} pieces" if tree else note,
            )

    res = design_models(
        a, b, params, voxel_size_mm=voxel_size_mm, progress=on_progress, extra_meta=meta, more=more
    )
    bar.close("done" if res.puzzle is not None else "failed")
    return _finish(res, models, vparams, params, out_dir)


def up_axes(given, n: int) -> list[str]:
    """The up axes of the meshes after the first two: `given`, one per mesh; a
    missing one is ShapeParams' default; more than n is an InputError."""
    from dissect.core.specs import default_of

    from .params import ShapeParams

    given = list(given or ())
    if len(given) > n:
        raise InputError(f"`up_more` gives {len(given)} up axes for {n} further meshes")
    return given + [default_of(ShapeParams, "up_a")] * (n - len(given))


def _finish(res: DesignResult, models, vparams: dict, params: Params, out_dir) -> DesignResult:
    res.report["voxelization"] = vparams
    # 2D inputs (solver.planar_input) lie in the plane: no up axis to report
    res.report["up"] = [up_entry(m) for m in models if m.mesh.up is not None]
    warnings = [w for m in models for w in m.mesh.warnings]
    if warnings:  # repairs, and forms that cannot stand on a table (solver.stance)
        res.report["warnings"] = warnings
    if res.puzzle is not None and "steadiness" not in res.report:
        res.report["steadiness"] = steadiness.summary(None)  # nothing checked: say so
    write_run(
        out_dir,
        res.puzzle,
        res.report,
        None
        if res.partial is None
        else lambda part: _write_partial(res.partial, models, part, params.pieces),
    )
    return res


def up_entry(model) -> dict:
    """report.json's record of a form's up axis: {form, axis (+x .. -z), rule, why, line}
    (`line` is what the command prints; rule "given" when the caller named the axis)."""
    up = model.mesh.up
    return {
        "form": model.name,
        "axis": up.signed,
        "rule": up.rule,
        "why": up.why,
        "line": up.note(model.name),
    }


def check_values(**values) -> None:
    """Positive finite numbers (a puzzle.json with voxel_size_mm null, or a
    search that never ends, would come of anything else)."""
    for name, v in values.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise InputError(f"`{name}` must be a positive finite number, got {v!r}")


def _write_partial(state, models, part, m: int) -> None:
    """The deepest partial construction: label grids of both models with the
    remaining volume as label m+1 (grey in the pictures) and deleted voxels 0."""
    forms = []
    for k, model in enumerate(models):
        lab = state.lab[k]
        g = np.where(lab > 0, lab, 0)
        g[lab == 0] = m + 1
        forms.append(
            {
                "name": model.name,
                "dims": list(g.shape),
                "labels": g.ravel().tolist(),
                "remaining_label": m + 1,
                "deleted": int((lab == DELETED).sum()),
            }
        )
        form_image(g, grey_label=m + 1).save(part / f"{model.name}.png")
    write_json_atomic(
        part / "partial.json",
        {
            "format": "steady-dissection-partial",
            "pieces_done": state.n,
            "pieces_wanted": m,
            "pieces": [
                {
                    "id": r.id,
                    "rotation": r.T.rot.tolist(),
                    "translation": r.T.t.tolist(),
                    "directions": [int(d) for d in r.dirs],
                }
                for r in state.pieces
            ],
            "forms": forms,
        },
    )
