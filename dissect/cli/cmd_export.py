"""`dissect export PUZZLE.json --to burrtools|stl|step [--form NAME] -o OUT`: a puzzle for other programs."""

NAME = "export"
HELP = "write a puzzle for other programs: BurrTools (.xmpuzzle), STEP or STL"
DESCRIPTION = (
    "Write the puzzle for other programs. --to burrtools: one .xmpuzzle file (gzip-compressed XML, "
    "as BurrTools writes it) with a shape per piece, a problem per form whose result is the form, "
    "and the designed assembly of each form stored as that problem's solution with its "
    "disassembly, so that BurrTools' viewer and solver open it. --to step: one STEP file, an "
    "assembly with a solid per piece; --to stl: a folder with a binary STL per piece and "
    "export.json; the pieces at the design's exact size (no clearance, no engraving), in mm, "
    "standing where they are in the form --form (default: the first). Exit 0 when written, 2 on "
    "bad input (docs/export.md)."
)


def configure(p):
    from dissect.fab.exportparams import ExportParams

    from . import options as opt
    from .puzzle_input import add_puzzle_input

    opt.choice_option(
        p,
        ExportParams,
        "to",
        "--to",
        help="burrtools: OUT is a .xmpuzzle file; step: OUT is a .step file; stl: OUT is a folder",
    )
    p.add_argument(
        "--form",
        default=None,
        metavar="NAME",
        help="for step and stl: the form whose assembly the pieces stand in (default: the first)",
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        type=opt.nonempty("output name"),
        metavar="OUT",
        help="the file to write (burrtools, step) or the folder (stl; an earlier export there is "
        "replaced whole)",
    )
    add_puzzle_input(p)


def run(args) -> int:
    from dissect.fab.export import export
    from dissect.fab.exportparams import ExportParams

    from .puzzle_input import load_checked

    puzzle = load_checked(args.puzzle, verify=not args.no_verify)
    res = export(puzzle, args.output, ExportParams(to=args.to, form=args.form), source=args.puzzle)
    where = f", as assembled in {res['form']}" if res["form"] else ""
    what = {
        "burrtools": f"BurrTools file: {res['pieces']} shapes, a problem per form "
        f"({', '.join(res['forms'])}) with its designed assembly",
        "step": f"STEP assembly: {res['pieces']} solids{where}",
        "stl": f"{res['pieces']} STL files and export.json{where}",
    }[res["to"]]
    print(f"wrote {res['path']} ({what})")
    return 0
