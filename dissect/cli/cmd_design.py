"""`dissect design MESH_A MESH_B [MESH_C ...] --pieces M ... -o DIR`: two (or more) meshes
to a steady dissection puzzle."""

NAME = "design"
HELP = "design a steady dissection puzzle from two (or more) meshes"
# the up axes of the meshes after the first two are set by --up (a list of one per mesh)
FLAGS = {"up_more": "--up"}
DESCRIPTION = (
    "Design a common set of pieces that assembles into every shape (two, or three or more with "
    "--method plan), every form generalized interlocking. Writes DIR/puzzle.json (checked by `dissect verify`), DIR/report.json "
    "(parameters, seconds per phase, piece sizes, holes before/after post-processing, search "
    "statistics) and DIR/<form>.png, DIR/overview.png. Exit 1 when no puzzle was found in time "
    "(the deepest partial result goes to DIR/partial/), 2 on bad input."
)


def add_solver_options(p):
    """Options shared by `design` and `build`."""
    from dissect.cli import options as opt
    from dissect.solver.design.params import DEFAULT_METHOD, Params

    opt.pieces(p)
    opt.resolution(p, "voxels along the longest side of the larger model")
    opt.up(
        p,
        "--up-a",
        "up_a",
        "up axis of MESH_A (auto, x, y, z, -x, -y, -z; auto: glTF is +y, other "
        "formats their usual axis if the shape stands on it, else the most stable; "
        "before auto the default was z)",
    )
    opt.up(p, "--up-b", "up_b", "up axis of MESH_B (the same choices)")
    opt.up_list(p)
    opt.seed(p, "random seed; the same seed gives the same puzzle")
    opt.time_limit(p)
    opt.voxel_size(p, "voxel edge in mm written to puzzle.json (fab's default size; at most 1000)")
    opt.choice_option(
        p,
        Params,
        "method",
        "--method",
        default=DEFAULT_METHOD,
        help="plan: a global plan of common chunks, then the whole puzzle solved exactly "
        "(default); paper: the construction tree of Tang et al. 2019 (docs/solver.md)",
    )
    opt.jobs(
        p,
        "seeds run in parallel: --seed S .. S+N-1 (auto: one per usable core, "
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
    opt.cluster(p, "the seeds", ", or auto")
    opt.quiet(p)


def add_meshes(p):
    """The two positional meshes of `design` and `build`."""
    from dissect.cli.options import positional

    positional(
        p,
        "mesh_a",
        "mesh file name",
        "first model (OBJ, STL, PLY, OFF, GLB); or a 2D shape for a planar puzzle (SVG, PNG, "
        "JPEG, square:N, rect:WxH, disk:N; docs/planar.md)",
        "MESH_A",
    )
    positional(p, "mesh_b", "mesh file name", "second model (2D if the first is)", "MESH_B")
    positional(
        p,
        "more_meshes",
        "mesh file name",
        "third, fourth ... model (three or more forms; --method plan)",
        "MESH_C",
        nargs="*",
    )


def meshes_of(args) -> list:
    """Every mesh given, in order (MESH_A, MESH_B, MESH_C ...)."""
    return [args.mesh_a, args.mesh_b, *(args.more_meshes or ())]


def resolve_up(args) -> None:
    """Set args.up_a, up_b and up_more (ShapeParams' fields) from --up AXES when given:
    one axis for every mesh, or one per mesh in order."""
    from dissect.core.errors import InputError
    from dissect.core.specs import default_of
    from dissect.solver.design.params import ShapeParams

    n = len(meshes_of(args))
    given = args.up_list
    if given is None:
        return
    if len(given) not in (1, n):
        raise InputError(f"--up gives {len(given)} axes for {n} meshes (give 1 or {n})")
    default = default_of(ShapeParams, "up_a")
    if args.up_a != default or args.up_b != default:
        raise InputError("give either --up or --up-a/--up-b, not both")
    ups = list(given) * n if len(given) == 1 else list(given)
    args.up_a, args.up_b, args.up_more = ups[0], ups[1], tuple(ups[2:])


def configure(p):
    from dissect.cli import options as opt

    add_meshes(p)
    add_solver_options(p)
    opt.output(p)


def params_from_args(args):
    from dissect.cli.options import args_for
    from dissect.solver.design.params import Params

    return Params.default(**args_for(Params, args))


def portfolio_from_args(args):
    from dissect.cli.options import args_for
    from dissect.solver.design.portfolio import PortfolioParams

    return PortfolioParams(**args_for(PortfolioParams, args))


def print_up(report: dict) -> None:
    """The up axes "auto" chose (report.json's `up`), one line each."""
    for entry in report.get("up", []):
        if entry["rule"] != "given":
            print(entry["line"])


def run(args) -> int:
    from dissect.cli.options import args_for
    from dissect.core.errors import RunFailure
    from dissect.core.io import check_output_dir
    from dissect.solver.design import ShapeParams, design

    resolve_up(args)
    params = params_from_args(args)
    from dissect.solver.design.designer import check_forms

    check_forms(len(meshes_of(args)), params.method)
    out = check_output_dir(args.output, inputs=meshes_of(args))
    res = design(
        args.mesh_a,
        args.mesh_b,
        params,
        **args_for(ShapeParams, args),
        out_dir=out,
        quiet=args.quiet,
        portfolio=portfolio_from_args(args),
        more_meshes=tuple(args.more_meshes or ()),
    )
    if not args.quiet:
        print_up(res.report)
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
