"""`dissect interlock SHAPE --pieces M [--equal] [--model generalized|recursive] ... -o DIR`."""

NAME = "interlock"
HELP = "cut one shape into M interlocking pieces (generalized or recursive interlocking)"
DESCRIPTION = (
    "Cut ONE shape into M pieces whose assembly is generalized interlocking (Tang et al. 2019) "
    "or, with --model recursive, recursive interlocking (Song et al. 2012: every intermediate "
    "assembly along the disassembly order is interlocking with a single key). SHAPE is a mesh "
    "file (OBJ, STL, PLY, OFF, GLB; voxelized as by `dissect voxelize`) or a primitive: cube:N or "
    "box:AxBxC (sides in voxels, C along +z). Writes DIR/puzzle.json (one form, checked by "
    "`dissect verify`), DIR/report.json (method, seconds, search statistics, the checker's "
    "interlocking report) and DIR/<shape>.png, DIR/overview.png. Exit 1 when no puzzle was found "
    "(DIR/partial/ says why; DIR/puzzle.json is not written), 2 on bad input. The same inputs "
    "and --seed give the same puzzle.json, whatever --time-limit."
)


def configure(p):
    from dissect.solver.interlock.request import Request

    from . import options as opt

    opt.positional(p, "shape", "shape", "mesh file, or cube:N / box:AxBxC (voxels)", "SHAPE")
    opt.pieces(p)
    p.add_argument(
        "--equal",
        action="store_true",
        help="all pieces the same size or within one voxel of each other",
    )
    opt.choice_option(
        p,
        Request,
        "model",
        "--model",
        help="interlocking model: generalized (Tang et al. 2019) or recursive (Song et al. 2012)",
    )
    opt.choice_option(
        p,
        Request,
        "method",
        "--method",
        help="search: exact (SAT), tree (the paper's construction tree), or auto "
        "(exact for --equal, --model recursive and shapes up to 64 voxels)",
    )
    opt.seed(p, "random seed (default {default}); the same seed gives the same puzzle")
    opt.time_limit(p)
    opt.resolution(p, "mesh SHAPE only: voxels along the longest side")
    opt.up(
        p,
        "--up",
        "up",
        "mesh SHAPE only: the mesh axis that points up (auto, x, y, z, -x, -y, -z; "
        "auto: glTF is +y, other formats their usual axis if the shape stands "
        "on it, else the most stable pose)",
    )
    opt.voxel_size(p, "voxel edge in mm written to puzzle.json")
    opt.quiet(p)
    opt.output(p)


def run(args) -> int:
    from dissect.core.errors import RunFailure
    from dissect.core.io import check_output_dir
    from dissect.solver.interlock import Request, run_interlock

    from .options import args_for

    # the request checks its choices (--method tree with --model recursive) before any work
    req = Request(**args_for(Request, args))
    out = check_output_dir(args.output, inputs=[args.shape])
    res, message = run_interlock(
        args.shape,
        req,
        out,
        resolution=args.resolution,
        up=args.up,
        voxel_size_mm=args.voxel_size_mm,
        quiet=args.quiet,
    )
    up = res.report.get("up")
    if up and up["rule"] != "given" and not args.quiet:
        print(f"up of {res.report['shape']}: {up['axis']} (auto: {up['why']})")
    if res.labels is None:
        raise RunFailure(f"{message}; see {out}/partial/report.json")
    if not args.quiet:
        sizes = res.report["piece_sizes"]
        v = res.report["verify"]
        kind = (
            "recursive interlocking (key 1)"
            if v["recursive_interlocking"]["interlocking"] and args.model == "recursive"
            else "generalized interlocking"
        )
        print(
            f"cut {res.report['shape']} into {args.pieces} pieces ({min(sizes)}..{max(sizes)} voxels), "
            f"{kind}, in {res.seconds:.1f} s ({res.method} search)"
        )
        print(f"wrote {out}/puzzle.json")
    return 0
