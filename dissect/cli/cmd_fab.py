"""`dissect fab PUZZLE.json --printer NAME -o DIR`: a puzzle -> a print job;
`dissect fab --calibration --printer NAME -o DIR`: the fit calibration print."""

NAME = "fab"
HELP = "turn a puzzle into print-ready pieces, plates and G-code for a printer"
DESCRIPTION = (
    "Turn a puzzle into a print job: one watertight solid per piece with clearance between "
    "mating faces, the piece id engraved on a hidden face, a print orientation that needs the "
    "least support, pieces packed onto build plates, and G-code per plate when prusa-slicer is "
    "on PATH. Writes DIR/pieces/piece_NN.stl, DIR/assembled/<form>.3mf, DIR/plate_K.3mf, "
    "DIR/plate_K.gcode and DIR/manifest.json (docs/fab.md). Exit 2 on bad input (a puzzle that "
    "`dissect verify` rejects, unless --no-verify), with nothing written. With --calibration "
    "instead of a puzzle: pegs in slots at clearances around --clearance, to measure the fit "
    "pressure of `dissect sim` (DIR/calibration.md says how)."
)

# Options that have no meaning for the calibration print:
# (option, its dest, its value when not given, why)
NOT_WITH_CALIBRATION = [
    ("--voxel-size", "voxel_size_mm", None, "the calibration pegs have a fixed size"),
    (
        "--no-labels",
        "no_labels",
        False,
        "the calibration pegs are told apart by their engraved clearances",
    ),
    ("--no-verify", "no_verify", False, "there is no puzzle to verify"),
    ("--tile-thickness", "tile_thickness_mm", None, "the calibration pegs are not tiles"),
]


def configure(p):
    from dissect.fab.fabparams import FabParams

    from . import options as opt
    from .puzzle_input import HELP, add_puzzle_input

    p.add_argument(
        "--calibration",
        action="store_true",
        help=(
            "write the fit calibration print instead of a puzzle's: a 10 mm square peg in a "
            "slot per clearance (--clearance -0.05, +0, +0.05, +0.1 mm), engraved with it, on one "
            "plate, with DIR/calibration.json and DIR/calibration.md, the instructions for "
            "measuring the fit pressure of `dissect sim --fit-pressure` (docs/fab.md)"
        ),
    )
    opt.printer(
        p,
        "printer profile: a name from `dissect printers` or the path of a .toml profile (required)",
    )
    opt.voxel_size(p, "voxel edge in mm (default: the puzzle's voxel_size_mm)", default=None)
    opt.clearance(
        p,
        "gap in mm between mating faces, below half a voxel; every exterior face moves in by "
        "half of it (default: the printer profile's default_clearance_mm)",
    )
    p.add_argument("--no-labels", action="store_true", help="do not engrave piece ids")
    opt.field_option(
        p,
        FabParams,
        "label_depth_mm",
        "--label-depth",
        metavar="MM",
        help="engraving depth of the piece ids in mm",
    )
    for name, flag, what in (
        ("sheet_width_mm", "--sheet-width", "width"),
        ("sheet_height_mm", "--sheet-height", "height"),
    ):
        opt.field_option(
            p,
            FabParams,
            name,
            flag,
            metavar="MM",
            help=f"a planar puzzle's laser-cut sheet: its {what} in mm (DIR/laser/sheet_K.svg)",
        )
    opt.field_option(
        p,
        FabParams,
        "kerf_mm",
        "--kerf",
        metavar="MM",
        help="a planar puzzle's laser kerf in mm: the cut paths run half of it outside each tile",
    )
    opt.tile_thickness(p)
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
    opt.output(
        p, "output directory (required); the folder of an earlier run there is replaced whole"
    )
    opt.quiet(p, "no progress on stderr")
    add_puzzle_input(p, f"{HELP}; not with --calibration", optional=True)


def check_calibration_options(args) -> None:
    """InputError for a combination of options that makes no sense: a puzzle
    with --calibration or none without it, or an option the calibration print
    has no use for."""
    from dissect.core.errors import InputError

    if not args.calibration:
        if args.puzzle is None:
            raise InputError("give a puzzle file (PUZZLE.json), or --calibration for the fit print")
        return
    if args.puzzle is not None:
        raise InputError(
            f"--calibration makes its own print and takes no puzzle file (got {args.puzzle})"
        )
    for flag, dest, unset, why in NOT_WITH_CALIBRATION:
        if getattr(args, dest) != unset:
            raise InputError(f"{flag} does not go with --calibration: {why}")


def fab_params(args):
    """The FabParams the options ask for."""
    from dissect.fab.fabparams import FabParams

    from .options import args_for

    return FabParams(
        **args_for(FabParams, args, labels=not args.no_labels, gcode=not args.no_gcode)
    )


def run(args) -> int:
    check_calibration_options(args)
    if args.calibration:
        return run_calibration(args)
    from dissect.core.io import check_output_dir
    from dissect.core.progress import ProgressBar
    from dissect.fab import fabricate

    from .puzzle_input import load_checked

    bar = ProgressBar("fab", quiet=args.quiet)
    check_output_dir(args.output, inputs=[args.puzzle, args.printer, args.slicer_config])
    puzzle = load_checked(args.puzzle, verify=not args.no_verify)
    manifest = fabricate(
        puzzle,
        args.printer,
        args.output,
        fab_params(args),
        progress=bar,
    )
    bar.close("done")
    t = manifest["totals"]
    print(
        f"wrote {args.output}: {t['pieces']} pieces on {t['plates']} plate"
        f"{'s' if t['plates'] != 1 else ''} for {manifest['printer_name']} "
        f"(voxel {manifest['voxel_size_mm']:g} mm, "
        + (
            f"tiles {manifest['tile_thickness_mm']:g} mm, "
            if "tile_thickness_mm" in manifest
            else ""
        )
        + f"clearance {manifest['clearance_mm']:g} mm)"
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


def run_calibration(args) -> int:
    from dissect.core.fitcal import G_N_PER_GRAM
    from dissect.core.progress import ProgressBar
    from dissect.fab import calibrate

    bar = ProgressBar("fab", quiet=args.quiet)
    doc = calibrate(args.printer, args.output, fab_params(args), progress=bar)
    bar.close("done")
    peg = doc["peg"]
    cs = ", ".join(f"{p['clearance_mm']:g}" for p in doc["pegs"])
    print(
        f"wrote {args.output}: {len(doc['pegs'])} pegs in slots (clearance {cs} mm) on 1 plate "
        f"for {doc['printer_name']}"
    )
    grams = peg["push_n_at_reference"] / G_N_PER_GRAM
    print(
        f"  peg {peg['section_mm'][0]:g} x {peg['section_mm'][1]:g} x {peg['length_mm']:g} mm in a "
        f"{peg['slot_length_mm']:g} mm slot: {peg['clamped_area_mm2']:g} mm2 clamped; at "
        f"{doc['reference_fit_pressure_kpa']:g} kPa and friction {doc['friction']:g} it takes "
        f"{peg['push_n_at_reference']:g} N ({grams:.0f} g on a scale) to push through"
    )
    pl = doc["plates"][0]
    if pl["gcode"]:
        print(f"  plate 1: {pl['gcode']}: {pl['print_time']}, {pl['filament_g']:g} g")
    if doc["slicer"]["note"]:
        print(f"  note: {doc['slicer']['note']}")
    print(f"  how to measure and what to do with it: {args.output}/calibration.md")
    return 0
