"""`dissect design MESH_A MESH_B --pieces M ... -o DIR`: two meshes to a steady dissection puzzle."""

NAME = "design"
HELP = "design a steady dissection puzzle from two meshes"
DESCRIPTION = (
    "Design a common set of pieces that assembles into either shape, every form generalized "
    "interlocking. Writes DIR/puzzle.json (checked by `dissect verify`), DIR/report.json "
    "(parameters, seconds per phase, piece sizes, holes before/after post-processing, search "
    "statistics) and DIR/<form>.png, DIR/overview.png. Exit 1 when no puzzle was found in time "
    "(the deepest partial result goes to DIR/partial/), 2 on bad input."
)


def add_solver_options(p, pieces_required=True):
    """Options shared by `design` and `build`."""
    from dissect.cli import options as opt

    p.add_argument(
        "--pieces",
        "-m",
        type=opt.pieces,
        required=pieces_required,
        metavar="M",
        help="number of pieces (>= 2)",
    )
    p.add_argument(
        "--resolution",
        "-r",
        type=opt.resolution,
        default=16,
        metavar="N",
        help="voxels along the longest side of the larger model (4..64)",
    )
    p.add_argument(
        "--up-a",
        type=opt.axis,
        default="z",
        metavar="AXIS",
        help="up axis of MESH_A (x, y, z, -x, -y, -z)",
    )
    p.add_argument("--up-b", type=opt.axis, default="z", metavar="AXIS", help="up axis of MESH_B")
    p.add_argument(
        "--seed", type=opt.seed, default=0, help="random seed; the same seed gives the same puzzle"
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
        "--voxel-size",
        dest="voxel_size_mm",
        type=opt.voxel_size,
        default=8.0,
        metavar="MM",
        help="voxel edge in mm written to puzzle.json (fab's default size; at most 1000)",
    )
    p.add_argument(
        "--method",
        choices=("plan", "paper"),
        default="plan",
        help="plan: a global plan of common chunks, then the whole puzzle solved exactly "
        "(default); paper: the construction tree of Tang et al. 2019 (docs/solver.md)",
    )
    add_portfolio_options(p)
    p.add_argument("--quiet", action="store_true", help="no progress display")


def jobs_arg(text: str) -> int:
    """--jobs N or auto (0: one per usable core, or per CPU of the cluster)."""
    import argparse

    if text == "auto":
        return 0
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a number of jobs or auto") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text}: at least 1 (or auto)")
    return n


def add_portfolio_options(p):
    p.add_argument(
        "--jobs",
        "-j",
        type=jobs_arg,
        default=1,
        metavar="N",
        help="seeds run in parallel: --seed S .. S+N-1 (auto: one per usable core, "
        "or per CPU of the --cluster)",
    )
    p.add_argument(
        "--portfolio",
        dest="rule",
        choices=("first", "best"),
        default="first",
        help="with --jobs: keep the puzzle found in the fewest search steps (first: stops the "
        "other seeds), or run every seed to its end and keep the one that deletes the "
        "fewest boundary voxels (best)",
    )
    p.add_argument(
        "--cluster",
        metavar="ADDRESS",
        default=None,
        help="run the seeds as Ray tasks on the Ray cluster at ADDRESS (HOST:PORT of "
        "`ray start --head`, or auto); needs pip install 'dissect[cluster]'",
    )


def configure(p):
    from dissect.cli.options import nonempty

    p.add_argument(
        "mesh_a",
        metavar="MESH_A",
        type=nonempty("mesh file name"),
        help="first model (OBJ, STL, PLY, OFF, GLB)",
    )
    p.add_argument("mesh_b", metavar="MESH_B", type=nonempty("mesh file name"), help="second model")
    add_solver_options(p)
    p.add_argument(
        "-o",
        "--output",
        required=True,
        type=nonempty("output folder name"),
        metavar="DIR",
        help="output directory",
    )


def params_from_args(args):
    from dissect.solver.design.params import Params

    return Params.default(
        pieces=args.pieces, seed=args.seed, time_limit_s=args.time_limit_s, method=args.method
    )


def portfolio_from_args(args):
    from dissect.solver.design.portfolio import PortfolioParams

    return PortfolioParams(jobs=args.jobs, rule=args.rule, cluster=args.cluster)


def run(args) -> int:
    from dissect.core.errors import RunFailure
    from dissect.core.io import check_output_dir
    from dissect.solver.design.run import run_design

    out = check_output_dir(args.output, inputs=[args.mesh_a, args.mesh_b])
    res = run_design(
        args.mesh_a,
        args.mesh_b,
        params_from_args(args),
        resolution=args.resolution,
        up_a=args.up_a,
        up_b=args.up_b,
        voxel_size_mm=args.voxel_size_mm,
        out_dir=out,
        quiet=args.quiet,
        portfolio=portfolio_from_args(args),
    )
    if res.puzzle is None:
        where = (
            f"; the deepest partial result is in {out}/partial/" if res.partial is not None else ""
        )
        raise RunFailure(
            f"no puzzle: {res.failure}{where} "
            "(try another --seed, more --pieces, a higher --resolution or a longer --time-limit)"
        )
    if not args.quiet:
        s = res.report
        print(
            f"designed {len(res.puzzle.pieces)} pieces in {s['seconds']['construction'] + s['seconds']['postprocess']:.1f} s "
            f"(construction {s['seconds']['construction']:.1f} s, post-processing {s['seconds']['postprocess']:.1f} s)"
        )
        for f in s["appearance"]:
            a, b = f["before_postprocess"], f["after_postprocess"]
            print(
                f"  {f['form']}: deleted boundary voxels {a['deleted_boundary']} -> {b['deleted_boundary']} "
                f"of {b['boundary_voxels']} ({100 * b['deleted_boundary'] / max(1, b['boundary_voxels']):.1f} %)"
            )
        pf = s.get("portfolio")
        if pf:
            print(
                f"  seed {pf['winner']} made it ({pf['rule']} of seeds {pf['seeds'][0]}.."
                f"{pf['seeds'][-1]}, {pf['seconds']:.1f} s wall)"
            )
        print(f"wrote {out}/puzzle.json")
    return 0
