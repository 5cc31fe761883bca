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
    "and --seed give the same puzzle.json, whatever --time-limit.")


def configure(p):
    from dissect import options as opt
    p.add_argument("shape", metavar="SHAPE", type=opt.nonempty("shape"), help="mesh file, or cube:N / box:AxBxC (voxels)")
    p.add_argument("--pieces", "-m", type=opt.pieces, required=True, metavar="M", help="number of pieces (>= 2)")
    p.add_argument("--equal", action="store_true",
                   help="all pieces the same size or within one voxel of each other")
    p.add_argument("--model", choices=("generalized", "recursive"), default="generalized",
                   help="interlocking model: generalized (Tang et al. 2019) or recursive (Song et al. 2012)")
    p.add_argument("--method", choices=("auto", "exact", "tree"), default="auto",
                   help="search: exact (SAT), tree (the paper's construction tree), or auto "
                        "(exact for --equal, --model recursive and shapes up to 64 voxels)")
    p.add_argument("--seed", type=opt.seed, default=0, help="random seed (default 0); the same seed gives the same puzzle")
    p.add_argument("--time-limit", type=opt.seconds, default=600.0, metavar="SEC",
                   help="seconds for the search before giving up (exit 1)")
    p.add_argument("--resolution", "-r", type=opt.resolution, default=16, metavar="N",
                   help="mesh SHAPE only: voxels along the longest side (4..64)")
    p.add_argument("--up", type=opt.axis, default="z", metavar="AXIS",
                   help="mesh SHAPE only: the mesh axis that points up (x, y, z, -x, -y, -z)")
    p.add_argument("--voxel-size", type=opt.voxel_size, default=8.0, metavar="MM",
                   help="voxel edge in mm written to puzzle.json")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("-o", "--output", required=True, type=opt.nonempty("output folder name"), metavar="DIR", help="output directory")


# What to try after each kind of failure (interlock.failure_message says what failed).
HINTS = {
    "time": "try a longer --time-limit, another --seed, fewer --pieces or without --equal",
    "infeasible": "use fewer --pieces, drop --equal or try --model generalized",
    "exhausted": "try another --seed, --method exact or fewer --pieces",
}


def run(args) -> int:
    from dissect.errors import InputError, RunFailure
    from dissect.io import check_output_dir

    from .interlock import Request
    from .interlock_io import run_interlock

    if args.method == "tree" and args.model == "recursive":
        raise InputError("--method tree builds generalized interlocking only (the construction tree "
                         "checks generalized interlocking of each step); use --method exact or auto "
                         "for --model recursive")
    out = check_output_dir(args.output, inputs=[args.shape])
    req = Request(pieces=args.pieces, equal=args.equal, model=args.model, method=args.method,
                  seed=args.seed, time_limit=args.time_limit)
    res, message = run_interlock(args.shape, req, out, resolution=args.resolution, up=args.up,
                                 voxel_size_mm=args.voxel_size, quiet=args.quiet)
    if res.labels is None:
        hint = HINTS.get(res.failure, "")
        raise RunFailure(f"{message}; {hint + '; ' if hint else ''}see {out}/partial/report.json")
    if not args.quiet:
        sizes = res.report["piece_sizes"]
        v = res.report["verify"]
        kind = "recursive interlocking (key 1)" if v["recursive_interlocking"]["interlocking"] \
            and args.model == "recursive" else "generalized interlocking"
        print(f"cut {res.report['shape']} into {args.pieces} pieces ({min(sizes)}..{max(sizes)} voxels), "
              f"{kind}, in {res.seconds:.1f} s ({res.method} search)")
        print(f"wrote {out}/puzzle.json")
    return 0
