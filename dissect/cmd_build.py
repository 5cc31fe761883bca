"""`dissect build MESH_A MESH_B --pieces M --printer NAME ... -o DIR`: the whole pipeline."""
NAME = "build"
HELP = "design, verify, fabricate, simulate and document a puzzle from two meshes"
DESCRIPTION = (
    "Run design -> verify -> fab -> sim -> manual and write DIR/puzzle.json, DIR/report.json, "
    "DIR/fab/, DIR/sim.json, DIR/manual/. Stops at the first stage that fails with one line "
    "naming the stage and what to change, keeping what earlier stages wrote; ends with a summary "
    "table. Exit 0 on success, 1 when a stage fails, 2 on bad input.")


def configure(p):
    from dissect import options as opt
    from solver.cmd_design import add_solver_options
    p.add_argument("mesh_a", metavar="MESH_A", type=opt.nonempty("mesh file name"), help="first model (OBJ, STL, PLY, OFF, GLB)")
    p.add_argument("mesh_b", metavar="MESH_B", type=opt.nonempty("mesh file name"), help="second model")
    add_solver_options(p)
    p.add_argument("--printer", required=True, metavar="NAME",
                   help="printer profile (see `dissect printers`)")
    p.add_argument("--clearance", type=opt.millimetres, default=None, metavar="MM",
                   help="gap between mating faces in mm (default: the printer profile's)")
    p.add_argument("--gif", action="store_true", help="also animate the reconfiguration in the manual")
    p.add_argument("-o", "--output", required=True, type=opt.nonempty("output folder name"), metavar="DIR", help="output directory")


def run(args) -> int:
    import sys

    from dissect.build import StageFailure, build, summary
    from dissect.io import check_output_dir
    from solver.cmd_design import params_from_args

    out = check_output_dir(args.output, inputs=[args.mesh_a, args.mesh_b, args.printer])
    try:
        res = build(args.mesh_a, args.mesh_b, params_from_args(args), args.resolution, args.up_a,
                    args.up_b, args.printer, out, args.voxel_size, args.clearance, args.quiet, args.gif)
    except StageFailure as exc:
        sys.stderr.write(f"dissect build: error: {exc}\n")
        return exc.exit_code
    print(summary(res))
    print(f"wrote {out}/ (puzzle.json, report.json, fab/, sim.json, manual/)")
    return 0
