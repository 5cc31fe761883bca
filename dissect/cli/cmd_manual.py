"""`dissect manual PUZZLE.json [--fab FAB_DIR] [--sim REPORT.json] [--gif] -o DIR`."""

NAME = "manual"
HELP = "write the assembly manual (PDF + self-contained HTML) for every form of a puzzle"
DESCRIPTION = (
    "Write DIR/manual.pdf and DIR/manual.html (pictures in DIR/images/, nothing loaded from the network): "
    "a cover with the assembled forms, the parts list, one page per step for building form 1, taking it "
    "apart and building the other forms, and a check page. In the HTML each step and form is also a 3D "
    "view to turn and zoom (three.js in DIR/viewer/; the pictures stay where WebGL is missing). "
    "DIR/manual.json indexes the pages and steps. "
    "Exit 0 when written, 2 on bad input, including a puzzle the checker rejects (with --no-verify the "
    "manual is written anyway and its check page says why)."
)


def configure(p):
    from . import options as opt
    from .puzzle_input import add_puzzle_input

    opt.output(
        p,
        "output directory (required; created if missing; an earlier manual there is replaced whole)",
    )
    p.add_argument(
        "--fab",
        dest="fab_dir",
        metavar="FAB_DIR",
        default=None,
        help=(
            "output directory of `dissect fab`: adds printer, material, clearance, "
            "plates, print time and filament to the cover (default: none)"
        ),
    )
    p.add_argument(
        "--sim",
        metavar="REPORT.json",
        default=None,
        help=(
            "steadiness report of `dissect sim --json`: adds the shake and drop "
            "tests to the check page (default: none)"
        ),
    )
    p.add_argument(
        "--count",
        metavar="REPORT.json",
        default=None,
        help=(
            "report.json of `dissect build`, or what `dissect count --json` printed: "
            "the cover says how many ways each form goes together (default: none)"
        ),
    )
    p.add_argument(
        "--gif",
        action="store_true",
        help="also write DIR/reconfigure.gif, an animation of the pieces sliding out of form 1 "
        "and into the next form",
    )
    p.add_argument(
        "--title",
        default=None,
        help=(
            "title on the cover and every footer (default: the puzzle's meta "
            "title or name, else its form names)"
        ),
    )
    p.add_argument(
        "--image-width",
        type=opt.integer(300, 4000),
        default=1000,
        metavar="PX",
        help="width of the step pictures in pixels, 300..4000 (height is 0.76 of it)",
    )
    opt.quiet(p, "no progress on stderr", flags=("-q", "--quiet"))
    add_puzzle_input(p)


def run(args) -> int:
    from dissect.core.io import check_output_dir
    from dissect.core.progress import ProgressBar, warn
    from dissect.manual.writer import write_manual

    from .puzzle_input import load_checked

    check_output_dir(args.output, inputs=[args.puzzle, args.fab_dir, args.sim, args.count])
    puzzle = load_checked(args.puzzle, verify=not args.no_verify)
    count = read_count(args.count, puzzle) if args.count is not None else None
    bar = ProgressBar("manual", quiet=args.quiet)
    res = write_manual(
        puzzle,
        args.output,
        fab_dir=args.fab_dir,
        sim_report=args.sim,
        count=count,
        gif=args.gif,
        progress=bar,
        title=args.title,
        image_width=args.image_width,
    )
    bar.close(f"{res['pages']} pages")
    for w in res["warnings"]:
        warn(w)
    steps = len(res["steps"])
    print(
        f"wrote {res['pdf']} ({res['pages']} pages, {steps} steps), {res['html']}"
        + (f", {res['gif']}" if res["gif"] else "")
    )
    if not res["valid"]:
        print(
            "note: the checker finds this puzzle invalid; see the check page (or `dissect verify`)"
        )
    return 0


def read_count(path, puzzle) -> dict:
    """The count of each form's assemblies in `path` (report.json's `count`, or
    `dissect count --json`); InputError when it has none or counts other forms."""
    import json
    from pathlib import Path

    from dissect.core.errors import InputError

    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"--count {path}: cannot read it as JSON ({exc})") from None
    count = doc.get("count", doc) if isinstance(doc, dict) else None
    forms = count.get("forms") if isinstance(count, dict) else None
    if not isinstance(forms, list) or not all(
        isinstance(f, dict) and "form" in f and "verdict" in f for f in forms
    ):
        raise InputError(
            f"--count {path}: no count of assemblies in it (see `dissect count --json`)"
        )
    names = [f.name for f in puzzle.forms]
    if [f["form"] for f in forms] != names:
        raise InputError(
            f"--count {path} counts the forms {[f['form'] for f in forms]}, the puzzle has {names}"
        )
    return count
