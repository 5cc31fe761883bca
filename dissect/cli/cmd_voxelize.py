"""`dissect voxelize MESH_A [MESH_B ...] --resolution N [--up AXIS] [--json] -o DIR`."""

NAME = "voxelize"
HELP = "voxelize meshes into solid voxel models (two or more: equal volume, one pitch)"
DESCRIPTION = (
    "Voxelize meshes (OBJ, STL, PLY, OFF, GLB) into solid voxel models. A voxel belongs to the "
    "model when its centre is inside the mesh (generalized winding number > 0.5). With two or "
    "more meshes all are scaled to the same volume and voxelized at one pitch so the larger grid has about "
    "--resolution voxels along its longest side; their voxel counts are matched within 5%. "
    "Writes DIR/voxelization.json, DIR/<form>.npz (occupancy, noticeability) and DIR/<form>.png."
)


# the meshes' up axes are set by the one --up option, given once or once per mesh
FLAGS = {"up_a": "--up", "up_b": "--up", "up_more": "--up", "up": "--up"}


def configure(p):
    from . import options as opt

    opt.positional(
        p, "meshes", "mesh file name", "one mesh file, or two or more", "MESH", nargs="+"
    )
    opt.resolution(p, "voxels along the longest side of the larger grid")
    opt.up(
        p,
        "--up",
        "up",
        "the mesh axis that points up (auto, x, y, z, -x, -y, -z); it becomes +z. "
        "Give once for both meshes or once per mesh. Default: {default} (glTF is +y, other "
        "formats their usual axis if the shape stands on it, else the most stable pose)",
        action="append",
        default=None,
    )
    p.add_argument(
        "--json",
        action="store_true",
        help='print {"pitch", "forms": [{"name", "dims", "voxels", "boundary_voxels"}]}',
    )
    opt.output(p)


def run(args) -> int:
    import json
    import sys

    import numpy as np

    from dissect.core.errors import InputError
    from dissect.core.io import check_output_dir, replaced_dir, write_json_atomic
    from dissect.core.progress import warn
    from dissect.render.draw import render_occupancy
    from dissect.solver.design.params import ShapeParams
    from dissect.solver.voxelize import form_names, voxelize_models, voxelize_one

    ups = args.up or [ShapeParams.up_a]
    if len(ups) == 1:
        ups = ups * len(args.meshes)
    if len(ups) != len(args.meshes):
        raise InputError(f"--up given {len(ups)} times for {len(args.meshes)} meshes")
    out = check_output_dir(args.output, inputs=args.meshes)
    if len(args.meshes) == 1:
        models = [voxelize_one(args.meshes[0], args.resolution, ups[0])]
        params = {"resolution": args.resolution, "pitch": models[0].pitch}
    else:
        models, params = voxelize_models(
            args.meshes, args.resolution, ups=ups, names=form_names(*args.meshes)
        )
    for m in models:
        for w in m.mesh.warnings:
            warn(w)
    summary = {"pitch": float(params["pitch"]), "forms": []}
    with replaced_dir(out) as tmp:
        for m in models:
            np.savez_compressed(
                tmp / f"{m.name}.npz",
                occupancy=m.occupancy.astype(np.uint8),
                noticeability=m.noticeability,
            )
            render_occupancy(m.occupancy).save(tmp / f"{m.name}.png")
            summary["forms"].append(
                {
                    "name": m.name,
                    "dims": list(m.occupancy.shape),
                    "voxels": m.voxels,
                    "boundary_voxels": m.boundary_voxels,
                }
            )
        detail = dict(summary)
        detail["parameters"] = params
        detail["forms"] = [
            dict(
                f,
                mesh=m.mesh.path,
                triangles=m.mesh.triangles,
                watertight=m.mesh.watertight_as_loaded,
                repaired=m.mesh.repaired,
                warnings=m.mesh.warnings,
                source=m.source(),
                files={"grid": f"{m.name}.npz", "preview": f"{m.name}.png"},
            )
            for f, m in zip(summary["forms"], models)
        ]
        write_json_atomic(tmp / "voxelization.json", detail)
    if args.json:
        print(json.dumps(summary))
    else:
        for f in summary["forms"]:
            print(
                f"{f['name']}: {f['dims'][0]}x{f['dims'][1]}x{f['dims'][2]} grid, {f['voxels']} voxels "
                f"({f['boundary_voxels']} on the boundary)"
            )
        for m in models:
            print(m.mesh.up.note(m.name))
        print(
            f"pitch {summary['pitch']:.6g} (mesh units of {models[0].name}); wrote {out}/",
            file=sys.stdout,
        )
    return 0
