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


# --engine: the checks that decide (dissect.sim.simparams.CHECKS: dynamic, static)
ENGINES = ("both", "dynamic", "static")

# The help of the options that set a SimParams field, by field; the default
# it states ("{default}"), the option's range and its unit are SimParams' own.
PARAM_HELP = {
    "friction": "PLA-on-PLA friction coefficient (default {default}, the middle of the "
    "0.12-0.38 measured for FDM prints; docs/sim.md)",
    "drop_height_m": "drop height, metres",
    "drops": "drop orientations (each dropped onto both floors)",
    "fit_pressure_kpa": "snug-fit contact pressure on faces a piece is confined between, kPa "
    "(default {default}; 0 = loose fit, friction only from weight and inertia)",
    "shake_hz": "shake frequency, Hz (default {default})",
    "shake_amplitude_mm": "shake amplitude, mm (default {default}: +-1 cm)",
    "shake_seconds": "shaking time per axis, seconds (default {default})",
    "density_g_cm3": "material density, g/cm3 (default {default}, PLA)",
    "tol_voxels": "largest allowed displacement of a piece, in voxels (default {default})",
    "tol_degrees": "largest allowed rotation of a piece, degrees (default {default})",
    "time_step_s": "engine time step, seconds (default {default})",
}
# the options argparse shows the default of; the others say theirs in words
SHOWN_DEFAULTS = ("drop_height_m", "drops")


def configure(p):
    from dissect.core.specs import default_of
    from dissect.sim.simparams import TEST_FAMILIES, SimParams

    from . import options as opt
    from .puzzle_input import add_puzzle_input

    p.add_argument(
        "--form",
        default="all",
        metavar="NAME|all",
        help="form to test (several: comma-separated), or all",
    )
    p.add_argument(
        "--tests",
        default=",".join(TEST_FAMILIES),
        metavar="LIST",
        type=opt.choice_list(TEST_FAMILIES),
        help="comma-separated test families: shake (held + on a table, x y z), "
        "drop (onto a blanket and a hard floor)",
    )

    def param(flag, field, metavar):
        """The option that sets SimParams' `field` (given or not: None)."""
        shown = field in SHOWN_DEFAULTS
        text = PARAM_HELP[field].format(default=f"{default_of(SimParams, field):g}")
        default = opt.FIELD if shown else None
        opt.field_option(p, SimParams, field, flag, default=default, metavar=metavar, help=text)

    param("--friction", "friction", "MU")
    param("--drop-height", "drop_height_m", "M")
    param("--drops", "drops", "N")
    opt.voxel_size(p, "voxel edge in mm (default: the puzzle's voxel_size_mm)", default=None)
    param("--fit-pressure", "fit_pressure_kpa", "KPA")
    param("--shake-hz", "shake_hz", "HZ")
    param("--shake-amplitude", "shake_amplitude_mm", "MM")
    param("--shake-seconds", "shake_seconds", "S")
    param("--density", "density_g_cm3", "G_CM3")
    param("--tolerance", "tol_voxels", "VOXELS")
    param("--tolerance-deg", "tol_degrees", "DEG")
    param("--time-step", "time_step_s", "S")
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
        choices=ENGINES,
        default="both",
        help="which check decides: the simulated tests (dynamic), the static equilibrium "
        "check of the same loads (static, a second of CPU per form), or both (default: "
        "steady only when both say so; docs/sim.md)",
    )
    p.add_argument("--strict", action="store_true", help="hard-floor drops count toward steady")
    opt.seed(p, "seed for the drop orientations (default {default})", metavar="S")
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    opt.output(
        p,
        "write DIR/sim.json and pictures of the worst test (worst.gif, worst_final.png)",
        flags=("-o", "--out"),
        required=False,
    )
    opt.quiet(p, "no progress on stderr")
    add_puzzle_input(p)


def _params(args):
    from dissect.core.errors import InputError
    from dissect.core.fitcal import fit_pressure_from_peg_push
    from dissect.core.specs import default_of
    from dissect.sim.simparams import SimParams

    from .options import args_for

    kw = args_for(SimParams, args)
    if args.push_n is not None:
        if args.fit_pressure_kpa is not None:
            raise InputError("give the fit as a pressure or as a push, not both")
        mu = kw.get("friction", default_of(SimParams, "friction"))
        if mu <= 0:
            raise InputError("a push says nothing at `friction` 0")
        kw["fit_pressure_kpa"] = fit_pressure_from_peg_push(float(args.push_n), mu)
    return SimParams(**kw)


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
    from dissect.core.progress import ProgressBar
    from dissect.sim import simulate
    from dissect.sim.simparams import CHECKS

    from .puzzle_input import load_checked

    tests = tuple(t.strip() for t in args.tests.split(",") if t.strip())
    forms = None if args.form == "all" else [f.strip() for f in args.form.split(",") if f.strip()]
    params = _params(args)
    out = check_output_dir(args.out, inputs=[args.puzzle]) if args.out else None
    puzzle = load_checked(args.puzzle, verify=not args.no_verify)
    bar = ProgressBar("sim", quiet=args.quiet)
    kw = dict(
        params=params,
        forms=forms,
        tests=tests,
        voxel_size_mm=args.voxel_size_mm,
        seed=args.seed,
        progress=bar,
        strict=args.strict,
        checks=CHECKS if args.engine == "both" else (args.engine,),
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
