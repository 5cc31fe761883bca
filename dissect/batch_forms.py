"""The shapes of a batch job (dissect.batch): two under `mesh_a`, `mesh_b`
(with `up_a`, `up_b`), or two or more under `meshes` (with `up`: one axis for
every shape, or a list of one per shape); 3D meshes, or the 2D inputs of a
planar puzzle (SVG/PNG/JPEG files and the primitives square:N, rect:WxH,
disk:N of solver.planar_input), and the planar tiles' `tile_thickness` (mm).

They are checked when the jobs are read, before any job runs, with the build's
rules (InputError; dissect.batch prefixes the job and names the TOML keys); on a
cluster the driver voxelizes them here, as the build would.
"""

from __future__ import annotations

import re
from pathlib import Path

from dissect.core.errors import InputError

PAIR_KEYS = ("mesh_a", "mesh_b", "up_a", "up_b")  # the two-shape form
LIST_KEYS = ("meshes", "up")  # the list form


def listed(table: dict, where: str) -> bool:
    """True when a job (its [defaults] merged in) gives its shapes as `meshes`;
    InputError when it mixes the two forms."""
    pair = [k for k in PAIR_KEYS if k in table]
    given = [k for k in LIST_KEYS if k in table]
    if pair and given:
        raise InputError(
            f"{where}: {given[0]} and {pair[0]} are both given: list the shapes as `meshes` "
            "(with `up`) or as `mesh_a`, `mesh_b` (with `up_a`, `up_b`), not both"
        )
    return bool(given)


def is_primitive(spec) -> bool:
    """A 2D primitive (square:N, rect:WxH, disk:N): not a file."""
    from dissect.solver.planar_input import PRIMITIVES

    s = str(spec).strip().lower()
    return ":" in s and s.split(":", 1)[0] in PRIMITIVES


def _resolved(spec: str, base: Path) -> str:
    """A file path relative to the TOML file made absolute; a primitive as given
    (and so a `word:...` that is no file there: the build names it an unknown primitive)."""
    p = Path(spec).expanduser()
    if is_primitive(spec) or (
        re.fullmatch(r"[A-Za-z]+:.*", spec.strip()) and not (base / p).exists()
    ):
        return spec
    return str(p if p.is_absolute() else (base / p).resolve())


def read_list(job: dict, where: str, base: Path) -> None:
    """Type-check `meshes` and `up` of a list-form job in place: the shapes
    resolved (files relative to `base`), `up` a list of one axis per shape
    (a single string: that axis for every shape)."""
    from dissect.core.specs import spec_of
    from dissect.solver.design.params import ShapeParams

    m = job["meshes"]
    if not isinstance(m, list) or not all(isinstance(s, str) for s in m):
        raise InputError(
            f"{where}: meshes = {m!r} should be a list of mesh files or 2D shapes, "
            'e.g. ["a.stl", "b.stl", "c.stl"]'
        )
    n = len(m)
    if n < 2:
        raise InputError(
            f"{where}: meshes lists {n} shape{'s' if n != 1 else ''}; "
            "a dissection puzzle needs 2 or more"
        )
    up = job["up"]
    if isinstance(up, str):
        ups = [up] * n
    elif isinstance(up, list) and all(isinstance(a, str) for a in up):
        if len(up) != n:
            raise InputError(
                f"{where}: up lists {len(up)} axes for the {n} shapes of meshes "
                f"(give one string for all, or a list of {n})"
            )
        ups = list(up)
    else:
        raise InputError(f"{where}: up = {up!r} should be an axis or a list of axes")
    spec = spec_of(ShapeParams, "up_a")
    for ax in ups:
        if not spec.accepts(ax):
            raise InputError(
                f"{where}: up = {up!r}: {ax!r} is not an axis; use one of {spec.named()}"
            )
    job["meshes"] = [_resolved(s, base) for s in m]
    job["up"] = ups


def resolve_pair(job: dict, base: Path) -> None:
    """mesh_a, mesh_b of a two-shape job made absolute (a primitive as given)."""
    for key in ("mesh_a", "mesh_b"):
        job[key] = _resolved(job[key], base)


def shapes(job: dict) -> tuple[list[str], list[str]]:
    """The job's shapes and their up axes, in order."""
    if "meshes" in job:
        return list(job["meshes"]), list(job["up"])
    return [job["mesh_a"], job["mesh_b"]], [job["up_a"], job["up_b"]]


def files(job: dict) -> list[str]:
    """The files the job reads (not its primitives)."""
    return [s for s in shapes(job)[0] if not is_primitive(s)]


def default_name(job: dict) -> str:
    """The shapes' stems joined (a primitive's form name: square:6 -> square6)."""
    from dissect.solver.planar_input import form_name

    return "-".join(form_name(s) for s in shapes(job)[0])


def build_ups(job: dict) -> dict:
    """BuildParams' up_a, up_b, up_more of a list-form job ({} for a two-shape one)."""
    if "meshes" not in job:
        return {}
    ups = job["up"]
    return {"up_a": ups[0], "up_b": ups[1], "up_more": tuple(ups[2:])}


def check(job: dict) -> None:
    """The build's rules on the shapes, before any job runs (InputError, keys
    as the library's `parameters`): 2 or more shapes, more than 2 only with the
    planned design; all 2D or all 3D, and 2D ones two; `tile_thickness_mm` for
    2D inputs only, thick enough for the clearance on the job's printer."""
    from dissect.solver.design.designer import check_forms
    from dissect.solver.planar_input import check_pair, is_planar_input

    specs = shapes(job)[0]
    key = "meshes" if "meshes" in job else "mesh_a, mesh_b"
    check_forms(len(specs), job["method"])
    try:
        for s in specs[1:]:
            check_pair(specs[0], s)
    except InputError as exc:
        raise InputError(f"{key}: {exc}") from None
    planar = is_planar_input(specs[0])
    if planar and len(specs) > 2:
        raise InputError(
            f"meshes: a planar (2D) puzzle has two forms, {len(specs)} 2D shapes are given"
        )
    t = job.get("tile_thickness")
    if t is None:
        return
    if not planar:
        first = "the first shape of meshes" if "meshes" in job else "mesh_a"
        raise InputError(
            f"`tile_thickness_mm` ({t:g} mm) is for planar puzzles (2D inputs), "
            f"and {first}, {specs[0]}, is a mesh"
        )
    from dissect.fab.fabparams import FabParams, settle
    from dissect.fab.profiles import load as load_printer

    # the build's check (dissect.pipeline.build) before its design: clearance and labels in the tile
    fp = FabParams(
        voxel_size_mm=job["voxel_size"], clearance_mm=job["clearance"], tile_thickness_mm=t
    )
    settle(fp, job["voxel_size"], load_printer(job["printer"]), planar=True)


def voxelize(job: dict):
    """The voxel models of a job as `build(voxelized=...)` takes them (the
    driver of a cluster batch): (a, b, parameters, *more), made as the build
    would make them from the files."""
    from dissect.solver.planar_input import is_planar_input, rasterize_pair
    from dissect.solver.voxelize import form_names, voxelize_models, voxelize_pair

    specs, ups = shapes(job)
    r = job["resolution"]
    if is_planar_input(specs[0]):  # a planar puzzle: two 2D inputs (check)
        return rasterize_pair(specs[0], specs[1], r)
    if len(specs) == 2:
        return voxelize_pair(*specs, r, up_a=ups[0], up_b=ups[1], names=tuple(form_names(*specs)))
    models, params = voxelize_models(specs, r, ups=ups, names=form_names(*specs))
    return (models[0], models[1], params, *models[2:])


def columns(base: list[str], n: int) -> list[str]:
    """summary.csv's columns for jobs of up to n forms: a third, fourth ...
    form adds form_c, holes_c_percent, ... after holes_b_percent."""
    i = base.index("holes_b_percent") + 1
    more = [c for k in range(2, n) for c in (f"form_{_letter(k)}", f"holes_{_letter(k)}_percent")]
    return base[:i] + more + base[i:]


def _letter(k: int) -> str:
    return chr(ord("a") + k) if k < 26 else f"{k + 1}"
