"""`dissect verify PUZZLE.json [--json]`: check a puzzle against the format's rules."""

NAME = "verify"
HELP = "check a puzzle.json: dissection, solid pieces, generalized interlocking, disassembly"
DESCRIPTION = (
    HELP + ". Exit 0 if valid, 1 if invalid (the first reasons are printed), "
    "2 if the file is unreadable or malformed."
)


def configure(p):
    from dissect.cli import options as opt
    from dissect.cli.puzzle_input import add_puzzle_input

    add_puzzle_input(p, no_verify=False)
    p.add_argument("--json", action="store_true", help="print the full report as JSON on stdout")
    p.add_argument(
        "--max-reasons",
        type=opt.integer(0),
        default=10,
        metavar="N",
        help="how many reasons to print for an invalid puzzle",
    )


def run(args) -> int:
    from dissect.core import jsonfmt
    from dissect.core.puzzle import load
    from dissect.core.verify import summary_lines, verify

    rep = verify(load(args.puzzle))
    if args.json:
        print(jsonfmt.dumps(rep), end="")
    else:
        for line in summary_lines(rep):
            print(line)
        for r in rep["reasons"][: args.max_reasons]:
            print("invalid:", r)
        if len(rep["reasons"]) > args.max_reasons:
            print(f"... and {len(rep['reasons']) - args.max_reasons} more reasons (see --json)")
    return 0 if rep["valid"] else 1
