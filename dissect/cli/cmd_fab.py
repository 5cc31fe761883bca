"""`dissect fab PUZZLE.json --printer NAME -o DIR`: a puzzle -> a print job."""

NAME = "fab"
HELP = "turn a puzzle into print-ready pieces, plates and G-code for a printer"
DESCRIPTION = (
    "Turn a puzzle into a print job: one watertight solid per piece with clearance between "
    "mating faces, the piece id engraved on a hidden face, a print orientation that needs the "
    "least support, pieces packed onto build plates, and G-code per plate when prusa-slicer is "
    "on PATH. Writes DIR/pieces/piece_NN.stl, DIR/assembled/<form>.3mf, DIR/plate_K.3mf, "
    "DIR/plate_K.gcode and DIR/manifest.json (docs/fab.md). Exit 2 on bad input (a puzzle that "
    "`dissect verify` rejects, unless --no-verify), with nothing written."
)


def configure(p):
    from . import options as opt
    from .puzzle_input import add_no_verify

    p.add_argument(
        "puzzle",
        type=opt.nonempty("puzzle file name"),
        metavar="PUZZLE.json",
        help="puzzle file (or a directory holding puzzle.json)",
    )
    p.add_argument(
        "--printer",
        required=True,
        metavar="NAME",
        help=(
            "printer profile: a name from `dissect printers` or the path of a "
            ".toml profile (required)"
        ),
    )
    p.add_argument(
        "--voxel-size",
        dest="voxel_size_mm",
        type=opt.voxel_size,
        default=None,
        metavar="MM",
        help=("voxel edge in mm (default: the puzzle's voxel_size_mm)"),
    )
    p.add_argument(
        "--clearance",
        dest="clearance_mm",
        type=opt.millimetres,
        default=None,
        metavar="MM",
        help=(
            "gap in mm between mating faces, below half a voxel; every "
            "exterior face moves in by half of it (default: the printer "
            "profile's default_clearance_mm)"
        ),
    )
    p.add_argument("--no-labels", action="store_true", help="do not engrave piece ids")
    p.add_argument(
        "--label-depth",
        dest="label_depth_mm",
        type=opt.positive,
        default=0.6,
        metavar="MM",
        help="engraving depth of the piece ids in mm",
    )
    p.add_argument(
        "--slicer-config",
        default=None,
        metavar="INI",
        help=(
            "your own PrusaSlicer .ini for slicing the plates (default: "
            "DIR/plate_K.ini made from the printer profile)"
        ),
    )
    p.add_argument(
        "--no-gcode", action="store_true", help="do not slice, even when prusa-slicer is on PATH"
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        type=opt.nonempty("output folder name"),
        metavar="DIR",
        help=("output directory (required); the folder of an earlier run there is replaced whole"),
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_no_verify(p)


def run(args) -> int:
    from dissect.core.io import check_output_dir
    from dissect.core.progress import Progress
    from dissect.fab.pipeline import run_fab

    from .puzzle_input import load_checked

    prog = Progress("fab", quiet=args.quiet)

    def progress(done, total, note):
        prog.total = total
        prog.update(done, note)

    check_output_dir(args.output, inputs=[args.puzzle, args.printer, args.slicer_config])
    puzzle = load_checked(args.puzzle, verify=not args.no_verify)
    manifest = run_fab(
        puzzle,
        args.printer,
        args.output,
        voxel_size_mm=args.voxel_size_mm,
        clearance_mm=args.clearance_mm,
        labels=not args.no_labels,
        slicer_config=args.slicer_config,
        progress=progress,
        label_depth_mm=args.label_depth_mm,
        gcode=not args.no_gcode,
    )
    prog.close("done")
    t = manifest["totals"]
    print(
        f"wrote {args.output}: {t['pieces']} pieces on {t['plates']} plate"
        f"{'s' if t['plates'] != 1 else ''} for {manifest['printer_name']} "
        f"(voxel {manifest['voxel_size_mm']:g} mm, clearance {manifest['clearance_mm']:g} mm)"
    )
    for pl in manifest["plates"]:
        extra = ""
        if pl["gcode"]:
            extra = f", {pl['gcode']}: {pl['print_time']}, {pl['filament_g']:g} g"
        print(
            f"  plate {pl['index']}: pieces {', '.join(map(str, pl['pieces']))}"
            f"{' (with supports)' if pl['supports'] else ''}{extra}"
        )
    line = f"  total: {t['volume_mm3'] / 1000:.1f} cm3, {t['mass_g']:g} g of {manifest['material']} if solid"
    if t["print_time"]:
        line += f"; print time {t['print_time']}, filament {t['filament_g']:g} g"
    print(line)
    if manifest["slicer"]["note"]:
        print(f"  note: {manifest['slicer']['note']}")
    return 0
