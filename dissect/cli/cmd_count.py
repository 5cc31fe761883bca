"""`dissect count PUZZLE.json [--time-limit SEC] [--json]`: how many ways each form goes together."""

NAME = "count"
HELP = "count the distinct assemblies of each form (is the designed one the only one?)"
DESCRIPTION = (
    "For each form, count the distinct ways the pieces fill it: rotations of the whole form counted "
    'once, congruent pieces interchangeable, no mirror images (docs/export.md, "Counting the '
    'assemblies"). Prints `unique`, `N solutions` or `at least N, search stopped at T s` per form. '
    "Exit 0 when counted (whatever the count), 2 on bad input."
)


def configure(p):
    from dissect.solver.countparams import CountParams

    from . import options as opt
    from .puzzle_input import add_puzzle_input

    opt.field_option(
        p,
        CountParams,
        "count_time_limit_s",
        "--time-limit",
        metavar="SEC",
        help="seconds each form's search may take; a search stopped by it reports a lower bound",
    )
    p.add_argument("--json", action="store_true", help="print the whole count as JSON on stdout")
    opt.quiet(p, "no progress on stderr")
    add_puzzle_input(p)


def run(args) -> int:
    from dissect.core import jsonfmt
    from dissect.core.progress import ProgressBar
    from dissect.solver.count import count_puzzle, summary_line
    from dissect.solver.countparams import CountParams

    from .options import args_for
    from .puzzle_input import load_checked

    params = CountParams(**args_for(CountParams, args))
    puzzle = load_checked(args.puzzle, verify=not args.no_verify)
    bar = ProgressBar("count", quiet=args.quiet or args.json)
    rep = count_puzzle(puzzle, params, progress=bar)
    bar.close("done")
    if args.json:
        print(jsonfmt.dumps(rep), end="")
        return 0
    for f in rep["forms"]:
        print(summary_line(f))
    return 0
