"""`dissect batch JOBS.toml -o DIR [--jobs N | --cluster ADDRESS]`: many builds, resumable."""

NAME = "batch"
HELP = "run many builds from a JOBS.toml (in parallel or on a Ray cluster), resumable"
DESCRIPTION = (
    "Run every [[job]] of JOBS.toml (the options of `dissect build` under their long names, e.g. "
    "mesh_a, mesh_b, pieces, printer, resolution, up_a, seed, time_limit, method, tile_thickness; "
    "or two or more shapes as meshes = [...] with up = one axis or a list; a [defaults] "
    "table for all; a list of pieces, seeds or resolutions runs each) into DIR/<job>/, --jobs at "
    "a time or as Ray tasks on --cluster. A job whose DIR/<job>/job.json exists with the same options is not redone. "
    "Writes DIR/summary.csv (form_c, holes_c_percent ... when a job has a third form) and prints "
    "the table (job, valid, holes per form, steady, seconds). "
    "Exit 0 when every job ran to its end (whatever its outcome), 1 when a worker was lost, 2 on bad "
    "input. See docs/cluster.md."
)


def configure(p):
    from . import options as opt

    p.add_argument("jobs_file", metavar="JOBS.toml", help="the jobs ([[job]] tables)")
    opt.output(p, "output directory (one folder per job)")
    g = p.add_mutually_exclusive_group()
    opt.jobs(
        g, "builds run at a time in local processes (auto: one per usable core)", dest="workers"
    )
    opt.cluster(g, "the builds")
    opt.quiet(p)


def run(args) -> int:
    from dissect.batch import check_batch_dir, load_jobs, run_batch, summary_table

    jobs = load_jobs(args.jobs_file)
    out = check_batch_dir(args.output, jobs, inputs=[args.jobs_file])
    records, counts = run_batch(
        jobs, out, workers=args.workers, cluster=args.cluster, quiet=args.quiet
    )
    print(summary_table(records))
    print(
        f"{len(jobs)} jobs: {counts['ran']} ran, {counts['reused']} done before, {counts['lost']} lost; "
        f"wrote {out}/summary.csv"
    )
    return 1 if counts["lost"] else 0
