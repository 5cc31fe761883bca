"""`dissect build MESH_A MESH_B [MESH_C ...] --pieces M --printer NAME ... -o DIR`: the whole pipeline."""

NAME = "build"
HELP = "design, verify, fabricate, simulate and document a puzzle from two (or more) meshes"
FLAGS = {"up_more": "--up"}
DESCRIPTION = (
    "Run design -> verify -> count -> fab -> sim -> manual and write DIR/puzzle.json, DIR/report.json, "
    "DIR/fab/, DIR/sim.json, DIR/manual/. Stops at the first stage that fails with one line "
    "naming the stage and what to change, keeping what earlier stages wrote; ends with a summary "
    "table. Exit 0 on success, 1 when a stage fails, 2 on bad input."
)


def configure(p):
    from . import options as opt
    from .cmd_design import add_meshes, add_solver_options

    add_meshes(p)
    add_solver_options(p)
    opt.printer(p, "printer profile (see `dissect printers`)")
    opt.clearance(p, "gap between mating faces in mm (default: the printer profile's)")
    opt.tile_thickness(p)
    from dissect.solver.countparams import CountParams

    opt.field_option(
        p,
        CountParams,
        "count_time_limit_s",
        "--count-time-limit",
        metavar="SEC",
        help="seconds the count of each form's assemblies may search (`dissect count`)",
    )
    p.add_argument(
        "--gif", action="store_true", help="also animate the reconfiguration in the manual"
    )
    opt.output(p)


def run(args) -> int:
    import sys

    from dissect.core.io import check_output_dir
    from dissect.pipeline import BuildParams, StageFailure, build
    from dissect.solver.countparams import CountParams
    from dissect.solver.design.designer import check_forms

    from . import speak_flags
    from .cmd_design import meshes_of, params_from_args, portfolio_from_args, resolve_up
    from .options import args_for

    resolve_up(args)
    design = params_from_args(args)
    check_forms(len(meshes_of(args)), design.method)
    out = check_output_dir(args.output, inputs=[*meshes_of(args), args.printer])
    params = BuildParams(
        **args_for(
            BuildParams,
            args,
            design=design,
            portfolio=portfolio_from_args(args),
            count=CountParams(**args_for(CountParams, args)),
        )
    )
    try:
        res = build(
            args.mesh_a,
            args.mesh_b,
            params,
            out,
            quiet=args.quiet,
            more_meshes=tuple(args.more_meshes or ()),
        )
    except StageFailure as exc:
        sys.stderr.write(f"dissect build: error: {speak_flags(str(exc), args._flags)}\n")
        return exc.exit_code
    print(summary(res))
    print(f"wrote {out}/ (puzzle.json, report.json, fab/, sim.json, manual/)")
    return 0


def summary(res) -> str:
    # res: a dissect.pipeline.BuildResult
    """The table `dissect build` prints when it ends."""
    lines = []
    p = res.puzzle
    if p is not None:
        sizes = [pc.size for pc in p.pieces]
        lines.append(
            f"pieces          {len(p.pieces)} (voxels per piece {min(sizes)}..{max(sizes)}, "
            f"voxel {p.voxel_size_mm:g} mm)"
        )
    planar = p is not None and p.extra.get("motion") == "planar"
    for entry in (res.report or {}).get("up", []):
        if entry["rule"] != "given":  # the axes "auto" chose
            lines.append(f"{entry['line']}")
    if res.report and "appearance" in res.report:
        lines.append(
            "form            deleted boundary cells    steady  shake  tilt   static  inside"
            if planar  # on a table: shaken and tilted
            else "form            deleted boundary voxels   steady  shake  blanket  hard floor  static"
        )
        steady = {f["name"]: f for f in (res.sim or {}).get("forms", [])}

        def passed(tests, prefix):
            sel = [t for t in tests if t["test"].startswith(prefix)]
            return f"{sum(t['pass'] for t in sel)}/{len(sel)}" if sel else "-"

        for a in res.report["appearance"]:
            af = a["after_postprocess"]
            pct = 100 * af["deleted_boundary"] / max(1, af["boundary_voxels"])
            s = steady.get(a["form"])
            st = "-"
            if s and planar:
                static = s.get("static")
                st = (
                    f"{'yes' if s['steady'] else 'NO':6s}  {passed(s['tests'], 'shake'):5s}  "
                    f"{passed(s['tests'], 'tilt'):5s}  "
                    + f"{passed(static['tests'], '') if static else '-':6s}  "
                    + f"{af['deleted_internal']} deleted"
                )
            elif s:
                static = s.get("static")
                st = (
                    f"{'yes' if s['steady'] else 'NO':6s}  {passed(s['tests'], 'shake'):5s}  "
                    f"{passed(s['tests'], 'drop-soft'):7s}  {passed(s['tests'], 'drop-hard'):10s}  "
                    + (passed(static["tests"], "") if static else "-")
                )
            lines.append(
                f"{a['form']:15s} {af['deleted_boundary']:4d} of {af['boundary_voxels']:<5d} "
                f"({pct:4.1f} %)      {st}"
            )
        if res.sim and planar:
            lines.append(
                "                (steady = every shake and tilt of the table in the simulation and "
                "every load of the static check; inside: cells deleted off the outline, holes "
                "through a tile: docs/planar.md)"
            )
        elif res.sim and not res.sim.get("strict"):
            lines.append(
                "                (steady = every shake and blanket drop of the simulation and every "
                "load of the static check; hard-floor drops are reported; `dissect sim --strict` "
                "requires them: docs/sim.md)"
            )
    if res.count:
        lines.append(
            "assemblies      "
            + "; ".join(f"{f['form']} {f['verdict']}" for f in res.count["forms"])
            + " (rotations of a form counted once: docs/export.md)"
        )
    if res.manifest:
        plates = res.manifest.get("plates", [])
        lines.append(
            f"plates          {len(plates)} for {res.manifest.get('printer_name', res.manifest.get('printer'))}"
        )
        for pl in plates:
            t = pl.get("print_time") or "no slicer"
            g = pl.get("filament_g")
            lines.append(
                f"  plate {pl['index']}: pieces {pl['pieces']}, print time {t}"
                + (f", filament {g:.1f} g" if g is not None else "")
            )
    lines.append("seconds         " + "  ".join(f"{k} {v:.1f}" for k, v in res.seconds.items()))
    return "\n".join(lines)
