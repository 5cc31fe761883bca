"""`dissect sim PUZZLE.json`: does each assembled form hold together when shaken or dropped?"""

NAME = "sim"
HELP = "physics check (pybullet): shake and drop each assembled form, report the pieces that move"
DESCRIPTION = (
    "Simulate each assembled form as rigid PLA pieces with friction and a snug fit, shaken in the "
    "hand (held by its largest piece) and on a table along x, y and z, and dropped onto a blanket "
    "and onto a hard floor. A form is steady when every piece stays within the tolerance of its "
    "assembled place after every shake and blanket drop (add --strict to require the hard-floor "
    "drops too). Exit 0 when every tested form is steady, 1 when one is not, 2 on bad input (a "
    "puzzle that `dissect verify` rejects, unless --no-verify)."
)


# Options that set a SimParams field: (flag, field, metavar, help with unit and default).
# The defaults are written out because this module may not import sim.model at
# import time (`dissect --help` stays fast); tests/test_sim_cli.py checks them.
PARAM_OPTIONS = [
    (
        "--fit-pressure",
        "fit_pressure_kpa",
        "KPA",
        "snug-fit contact pressure on faces a piece is confined between, kPa "
        "(default 30; 0 = loose fit, friction only from weight and inertia)",
    ),
    ("--shake-hz", "shake_hz", "HZ", "shake frequency, Hz (default 5)"),
    ("--shake-amplitude", "shake_amplitude_mm", "MM", "shake amplitude, mm (default 10: +-1 cm)"),
    ("--shake-seconds", "shake_seconds", "S", "shaking time per axis, seconds (default 2)"),
    ("--density", "density_g_cm3", "G_CM3", "material density, g/cm3 (default 1.24, PLA)"),
    (
        "--tolerance",
        "tol_voxels",
        "VOXELS",
        "largest allowed displacement of a piece, in voxels (default 0.25)",
    ),
    (
        "--tolerance-deg",
        "tol_degrees",
        "DEG",
        "largest allowed rotation of a piece, degrees (default 5)",
    ),
    ("--time-step", "time_step_s", "S", "engine time step, seconds (default 0.001)"),
]


# The range of each of them, (low, high, low excluded), as sim.runner.check_request
# has it: a value outside stops the command while parsing, naming the flag.
PARAM_RANGES = {
    "--fit-pressure": (0, 1000, False),
    "--shake-hz": (0, 50, True),
    "--shake-amplitude": (0, 200, False),
    "--shake-seconds": (0, 60, True),
    "--density": (0, 25, True),
    "--tolerance": (0, None, True),
    "--tolerance-deg": (0, None, True),
    "--time-step": (0, 0.002, True),
}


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
        "--form",
        default="all",
        metavar="NAME|all",
        help="form to test (several: comma-separated), or all",
    )
    p.add_argument(
        "--tests",
        default="shake,drop",
        metavar="LIST",
        type=opt.choice_list(("shake", "drop")),
        help="comma-separated test families: shake (held + on a table, x y z), "
        "drop (onto a blanket and a hard floor)",
    )
    p.add_argument(
        "--friction",
        type=opt.number(0, 2),
        default=None,
        metavar="MU",
        help="PLA-on-PLA friction coefficient (default 0.25, the middle of the 0.12-0.38 "
        "measured for FDM prints; docs/sim.md)",
    )
    p.add_argument(
        "--drop-height",
        type=opt.number(0, 10, lo_open=True),
        default=0.8,
        metavar="M",
        help="drop height, metres",
    )
    p.add_argument(
        "--drops",
        type=opt.integer(1, 200),
        default=8,
        metavar="N",
        help="drop orientations (each dropped onto both floors)",
    )
    p.add_argument(
        "--voxel-size",
        dest="voxel_size_mm",
        type=opt.voxel_size,
        default=None,
        metavar="MM",
        help="voxel edge in mm (default: the puzzle's voxel_size_mm)",
    )
    for flag, _, metavar, text in PARAM_OPTIONS:
        lo, hi, lo_open = PARAM_RANGES[flag]
        p.add_argument(
            flag,
            type=opt.number(lo, hi, lo_open=lo_open),
            default=None,
            metavar=metavar,
            help=text,
        )
    p.add_argument(
        "--fit-from-push",
        dest="push_n",
        type=opt.number(0, 1000, lo_open=True),
        default=None,
        metavar="NEWTONS",
        help="the fit pressure from a measured push: the force (N) that slides the peg of "
        "`dissect fab --calibration` out of its slot (instead of --fit-pressure; docs/fab.md)",
    )
    p.add_argument(
        "--engine",
        choices=("both", "dynamic", "static"),
        default="both",
        help="which check decides: the simulated tests (dynamic), the static equilibrium "
        "check of the same loads (static, a second of CPU per form), or both (default: "
        "steady only when both say so; docs/sim.md)",
    )
    p.add_argument("--strict", action="store_true", help="hard-floor drops count toward steady")
    p.add_argument(
        "--seed",
        type=opt.seed,
        default=0,
        metavar="S",
        help="seed for the drop orientations (default 0)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    p.add_argument(
        "-o",
        "--out",
        type=opt.nonempty("output folder name"),
        metavar="DIR",
        default=None,
        help="write DIR/sim.json and pictures of the worst test (worst.gif, worst_final.png)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_no_verify(p)


def _params(args):
    from dissect.core.errors import InputError
    from dissect.core.fitcal import fit_pressure_from_peg_push
    from dissect.sim.model import SimParams

    kw = {"drop_height_m": float(args.drop_height), "drops": int(args.drops)}
    if args.friction is not None:
        kw["friction"] = float(args.friction)
    for flag, field, _, _ in PARAM_OPTIONS:
        v = getattr(args, flag.lstrip("-").replace("-", "_"))
        if v is not None:
            kw[field] = float(v)
    if args.push_n is not None:
        if args.fit_pressure is not None:
            raise InputError("give the fit as a pressure or as a push, not both")
        mu = kw.get("friction", SimParams().friction)
        if mu <= 0:
            raise InputError("a push says nothing at `friction` 0")
        kw["fit_pressure_kpa"] = fit_pressure_from_peg_push(float(args.push_n), mu)
    return SimParams().but(**kw)


CHECKS = {"both": ("dynamic", "static"), "dynamic": ("dynamic",), "static": ("static",)}


def _yes(v) -> str:
    return "steady" if v else "NOT steady"


def summary_lines(rep: dict) -> list[str]:
    lines = []
    for f in rep["forms"]:
        checks = rep.get("checks", ["dynamic"])
        lines.append(f"form {f['name']}: {_yes(f['steady'])} (by {' and '.join(checks)} check)")
        if f.get("dynamic_steady") is not None and f["tests"]:
            n = len(f["tests"])
            worst = max(f["tests"], key=lambda r: r["max_displacement_voxels"])
            hard = f["hard_floor_steady"]
            tail = "" if hard is None else f"; hard floor: {'steady' if hard else 'pieces move'}"
            lines.append(
                f"  simulated: {_yes(f['dynamic_steady'])} ({n} tests, worst "
                f"{worst['max_displacement_voxels']:.2f} voxel in {worst['test']}{tail})"
            )
        st = f.get("static")
        if st:
            held = sum(t["pass"] for t in st["tests"])
            hand = ", ".join(f"{d} {g:.1f}" for d, g in st["hand_g"].items())
            lines.append(
                f"  static: {_yes(st['steady'])} ({held} of {len(st['tests'])} loads held; "
                f"in the hand it holds {hand} g)"
            )
        h = f.get("hold")
        if h:
            who = "piece" if len(h["pieces"]) == 1 else "pieces"
            lines.append(
                f"  weakest fit: {who} {', '.join(map(str, h['pieces']))} can slide {h['direction']}, "
                f"held by {h['clamped_faces']} clamped faces for {h['voxels']} voxels: {h['g']:.1f} g"
            )
        for line in f["failures"]:
            lines.append(f"  {line}")
    p = rep["parameters"]
    lines.append(
        f"friction {p['friction']}, fit pressure {p['fit_pressure_kpa']:.4g} kPa, "
        f"tolerance {p['tolerance_voxels']} voxel / {p['tolerance_deg']} deg, seed {p['seed']}"
        + ("; strict" if rep["strict"] else "")
    )
    return lines


def run(args) -> int:
    from dissect.core import jsonfmt
    from dissect.core.io import check_output_dir, replaced_dir
    from dissect.core.progress import Progress
    from dissect.sim.runner import simulate

    from .puzzle_input import load_checked

    tests = tuple(t.strip() for t in args.tests.split(",") if t.strip())
    forms = None if args.form == "all" else [f.strip() for f in args.form.split(",") if f.strip()]
    params = _params(args)
    out = check_output_dir(args.out, inputs=[args.puzzle]) if args.out else None
    puzzle = load_checked(args.puzzle, verify=not args.no_verify)
    bar = Progress("sim", quiet=args.quiet)

    def progress(done, total, note):
        bar.total = total
        bar.update(done, note)

    kw = dict(
        params=params,
        forms=forms,
        tests=tests,
        voxel_size_mm=args.voxel_size_mm,
        seed=args.seed,
        progress=progress,
        strict=args.strict,
        checks=CHECKS[args.engine],
    )
    if out is not None:
        with replaced_dir(out) as tmp:
            rep = simulate(puzzle, out_dir=tmp, **kw)
    else:
        rep = simulate(puzzle, **kw)
    bar.close()
    if args.json:
        print(jsonfmt.dumps(rep), end="")
    else:
        for line in summary_lines(rep):
            print(line)
        if out is not None:
            print(
                f"wrote {out / 'sim.json'}"
                + (f" and {out / rep['pictures']['gif']}" if "pictures" in rep else "")
            )
    return 0 if rep["steady"] else 1
