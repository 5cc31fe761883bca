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
    from . import options as opt

    p.add_argument(
        "shape",
        metavar="SHAPE",
        type=opt.nonempty("shape"),
        help="mesh file, or cube:N / box:AxBxC (voxels)",
    )
    p.add_argument(
        "--pieces",
        "-m",
        type=opt.pieces,
        required=True,
        metavar="M",
        help="number of pieces (>= 2)",
    )
    p.add_argument(
        "--equal",
        action="store_true",
        help="all pieces the same size or within one voxel of each other",
    )
    p.add_argument(
        "--model",
        choices=("generalized", "recursive"),
        default="generalized",
        help="interlocking model: generalized (Tang et al. 2019) or recursive (Song et al. 2012)",
    )
    p.add_argument(
        "--method",
        choices=("auto", "exact", "tree"),
        default="auto",
        help="search: exact (SAT), tree (the paper's construction tree), or auto "
        "(exact for --equal, --model recursive and shapes up to 64 voxels)",
    )
    p.add_argument(
        "--seed",
        type=opt.seed,
        default=0,
        help="random seed (default 0); the same seed gives the same puzzle",
    )
    p.add_argument(
        "--time-limit",
        dest="time_limit_s",
        type=opt.seconds,
        default=600.0,
        metavar="SEC",
        help="seconds for the search before giving up (exit 1)",
    )
    p.add_argument(
        "--resolution",
        "-r",
        type=opt.resolution,
        default=16,
        metavar="N",
        help="mesh SHAPE only: voxels along the longest side (4..64)",
    )
    p.add_argument(
        "--up",
        type=opt.axis,
        default="z",
        metavar="AXIS",
        help="mesh SHAPE only: the mesh axis that points up (x, y, z, -x, -y, -z)",
    )
    p.add_argument(
        "--voxel-size",
        dest="voxel_size_mm",
        type=opt.voxel_size,
        default=8.0,
        metavar="MM",
        help="voxel edge in mm written to puzzle.json",
    )
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        type=opt.nonempty("output folder name"),
        metavar="DIR",
        help="output directory",
    )


def run(args) -> int:
    from dissect.core.errors import RunFailure
    from dissect.core.io import check_output_dir
    from dissect.solver.interlock.run import run_interlock
    from dissect.solver.interlock.search import Request

    # the request checks its choices (--method tree with --model recursive) before any work
    req = Request(
        pieces=args.pieces,
        equal=args.equal,
        model=args.model,
        method=args.method,
        seed=args.seed,
        time_limit_s=args.time_limit_s,
    )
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
