"""Batch builds: many `dissect build` runs from one JOBS.toml, in parallel
processes or as Ray tasks, resumable, with a results table.

JOBS.toml holds an optional `[defaults]` table and one `[[job]]` table per
build, with the options of `dissect build` under their long names
(`mesh_a`, `mesh_b`, `pieces`, `printer`, `resolution`, `up_a`, `up_b`,
`seed`, `time_limit`, `voxel_size`, `method`, `clearance`, `gif`,
`tile_thickness`), `drops` (the simulator's drops per floor, 8) and an
optional `name` (the job's folder). Instead of `mesh_a`, `mesh_b` (`up_a`,
`up_b`) a job may list two or more shapes as `meshes` (with `up`: one axis,
or one per shape); 3D meshes or 2D inputs (dissect.batch_forms). A list as
the value of `pieces`, `seed` or `resolution` runs every value (a job per
combination). Mesh paths are relative to the TOML file.

Each job builds into DIR/<name>/ and ends with DIR/<name>/job.json (its
options and outcome, written last): a job whose job.json exists with the
same options is not redone, so an interrupted batch resumes where it
stopped. DIR/summary.csv and the printed table list every job: valid (a
verified puzzle), the deleted boundary voxels per form, steady (sim),
seconds, and where it stopped (a third, fourth ... form: more columns).

On a cluster the driver voxelizes the meshes and the voxel models travel to
the workers (the mesh files need not be on them); a worker builds into a
temporary folder and sends it back packed, and the driver unpacks it into
DIR/<name>/.

This is the pipeline's layer (it runs dissect.pipeline.build; the CLI's
`dissect batch` runs it): it knows the TOML keys, not the command's options.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import re
import tarfile
import tempfile
import time
from pathlib import Path

from dissect.core.errors import InputError

# The options a [[job]] table takes besides those of the build's parameters
# (`declared`): their type and default (None: required, or the build's default).
OWN = {"name": (str, None), "mesh_a": (str, None), "mesh_b": (str, None), "printer": (str, None)}
REQUIRED = ("mesh_a", "mesh_b", "pieces", "printer")
# the order of the options in job.json
ORDER = ("name", "mesh_a", "mesh_b", "pieces", "printer", "resolution", "up_a", "up_b", "seed")
ORDER += ("time_limit", "voxel_size", "method", "clearance", "gif", "drops")
EXPAND = ("pieces", "seed", "resolution")
# options a job holds only when given (job.json of a job without them stays as it was)
EXTRA = {"meshes": (list, None), "up": (list, "auto"), "tile_thickness": (float, None)}
RECORD = "job.json"


def declared() -> dict:
    """TOML key -> (params dataclass, field) of the options that set a build
    parameter: their kind, default and range are the field's
    (dissect.core.specs), so the batch refuses what the build would."""
    from dissect.pipeline import BuildParams
    from dissect.sim.simparams import SimParams
    from dissect.solver.design.params import Params

    return {
        "pieces": (Params, "pieces"),
        "resolution": (BuildParams, "resolution"),
        "up_a": (BuildParams, "up_a"),
        "up_b": (BuildParams, "up_b"),
        "seed": (Params, "seed"),
        "time_limit": (Params, "time_limit_s"),
        "voxel_size": (BuildParams, "voxel_size_mm"),
        "method": (Params, "method"),
        "clearance": (BuildParams, "clearance_mm"),
        "gif": (BuildParams, "gif"),
        "drops": (SimParams, "drops"),
        "tile_thickness": (BuildParams, "tile_thickness_mm"),
    }


def options() -> dict:
    """Every option of a [[job]] table: (type, default); a default of None is
    required (REQUIRED) or the build's own."""
    from dissect.core.specs import default_of, spec_of
    from dissect.solver.design.params import DEFAULT_METHOD

    out = dict(OWN)
    for key, (cls, name) in declared().items():
        spec = spec_of(cls, name, missing_ok=True)
        default = None if key in REQUIRED else default_of(cls, name)
        out[key] = (spec.kind if spec else type(default), default)
    out["method"] = (str, DEFAULT_METHOD)  # `dissect build`'s, not the paper's
    return {key: out[key] for key in ORDER}


def _speak_keys(message: str) -> str:
    """A library message with each `parameter` named by its TOML key."""
    keys = {name: key for key, (_, name) in declared().items()}
    keys["up_more"] = "up"
    return re.sub(r"`(\w+)`", lambda m: f"`{keys.get(m.group(1), m.group(1))}`", message)


def _typed(key, value, where, kinds):
    kind = kinds[key][0]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise InputError(f"{where}: {key} = {value!r} should be a {kind.__name__}")
    return value


def _check(job: dict, where: str) -> None:
    """InputError for a value its parameter's declaration refuses."""
    from dissect.core.specs import spec_of

    for key, (cls, name) in declared().items():
        spec = spec_of(cls, name, missing_ok=True)
        v = job.get(key)
        if spec is None or v is None or spec.accepts(v):
            continue
        if spec.choices:
            raise InputError(f"{where}: {key} = {v!r}: use one of {spec.named()}")
        raise InputError(f"{where}: {key} = {v!r} should be {spec.bounds()}")


def load_jobs(path) -> list[dict]:
    """The jobs of JOBS.toml, each a dict of every option (expanded lists,
    absolute mesh paths, a unique name). Raises InputError."""
    import tomllib

    from dissect import batch_forms as forms

    kinds = options()
    kinds_all = {**kinds, **EXTRA}
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not TOML ({exc})") from None
    unknown = set(data) - {"defaults", "job"}
    if unknown:
        raise InputError(
            f"{path}: unknown table {sorted(unknown)[0]!r} (expected [defaults] and [[job]])"
        )
    defaults = data.get("defaults", {})
    tables = data.get("job", [])
    if not isinstance(tables, list) or not tables:
        raise InputError(f"{path}: no [[job]] tables")
    jobs, names = [], set()
    for i, table in enumerate(tables, 1):
        where = f"{path} job {i}"
        merged = dict(defaults, **table)
        for key in merged:
            if key not in kinds_all:
                hint = (
                    " (a batch runs its jobs in parallel, one seed each: give `workers` to the batch)"
                    if key in ("jobs", "portfolio", "cluster")
                    else ""
                )
                raise InputError(f"{where}: unknown option {key!r}{hint}")
        many = forms.listed(merged, where)
        required = ("meshes", *REQUIRED[2:]) if many else REQUIRED
        for key in required:
            if key not in merged:
                raise InputError(f"{where}: {key} is missing")
        lists = {k: v if isinstance(v, list) else [v] for k, v in merged.items() if k in EXPAND}
        combos = list(itertools.product(*lists.values()))
        for combo in combos:
            job = {k: default for k, (_, default) in kinds.items()}
            if many:  # the shapes in place of mesh_a, mesh_b; their axes in place of up_a, up_b
                job = {
                    ("meshes" if k == "mesh_a" else "up" if k == "up_a" else k): v
                    for k, v in job.items()
                    if k not in ("mesh_b", "up_b")
                }
                job["up"] = EXTRA["up"][1]
            job.update(merged)
            job.update(zip(lists, combo))
            for key, value in list(job.items()):
                if value is not None and key not in forms.LIST_KEYS:
                    job[key] = _typed(key, value, where, kinds_all)
            _check(job, where)
            if many:
                forms.read_list(job, where, path.parent)
            else:
                forms.resolve_pair(job, path.parent)
            try:
                forms.check(job)
            except InputError as exc:
                raise InputError(f"{where}: {_speak_keys(str(exc))}") from None
            varied = [k for k in EXPAND if len(lists.get(k, [])) > 1]
            if job["name"] is None:
                job["name"] = (
                    f"{forms.default_name(job)}-m{job['pieces']}"
                    f"-r{job['resolution']}-s{job['seed']}"
                )
            elif varied:
                job["name"] += "".join(
                    f"-{k[0] if k != 'resolution' else 'r'}{job[k]}" for k in varied
                )
            if not re.fullmatch(r"[A-Za-z0-9._-]+", job["name"]):
                raise InputError(
                    f"{where}: name {job['name']!r}: use letters, digits, '.', '_' and '-'"
                )
            if job["name"] in names:
                raise InputError(f"{where}: a second job named {job['name']!r} (give each a name)")
            names.add(job["name"])
            jobs.append(job)
    return jobs


def _params(job):
    """The BuildParams of a job."""
    from dissect.batch_forms import build_ups
    from dissect.pipeline import BuildParams
    from dissect.sim.simparams import SimParams
    from dissect.solver.design.params import Params

    by = {BuildParams: {}, Params: {}, SimParams: {}}
    for key, (cls, name) in declared().items():
        if key in job:  # a list-form job has no up_a, up_b; tile_thickness only when given
            by[cls][name] = job[key]
    by[BuildParams].update(build_ups(job))
    return BuildParams(
        design=Params.default(**by[Params]),
        printer=job["printer"],
        sim=SimParams(**by[SimParams]),
        **by[BuildParams],
    )


def _record(job: dict, res, failure) -> dict:
    """What job.json and the summary say about one finished build."""
    from dissect.pipeline import STAGES

    rec = {
        "job": job["name"],
        "options": job,
        "valid": failure is None or failure.stage not in ("input", "design", "verify"),
        "stopped": failure.stage if failure is not None else "done",
        "error": _speak_keys(str(failure)) if failure is not None else None,
        "holes": {},
        "steady": None,
        "seed": None,
        "seconds": round(sum(res.seconds.values()), 3),
        "seconds_by_stage": {k: round(v, 3) for k, v in res.seconds.items() if k in STAGES},
    }
    if res.report and "appearance" in res.report:
        for a in res.report["appearance"]:
            af = a["after_postprocess"]
            rec["holes"][a["form"]] = {
                "deleted_boundary": af["deleted_boundary"],
                "boundary_voxels": af["boundary_voxels"],
                "percent": round(100 * af["deleted_boundary"] / max(1, af["boundary_voxels"]), 1),
            }
    if res.puzzle is not None:
        rec["seed"] = res.puzzle.meta.get("seed")
    if res.sim:
        rec["steady"] = bool(res.sim["steady"])
    return rec


def run_job(report, job: dict, out_dir: str, voxelized=None, pack: bool = False) -> dict:
    """One build (runs in a worker). With pack, the build goes to a temporary
    folder returned as tar bytes under "pack" (a worker on another machine)."""
    from dissect.batch_forms import shapes
    from dissect.pipeline import BuildResult, StageFailure, build

    def watch(stage, done, total, note):
        report({"stage": stage, "done": done, "total": total, "note": note})

    def go(out):
        res = BuildResult()
        failure = None
        t = time.perf_counter()
        try:
            specs = shapes(job)[0]
            res = build(
                specs[0],
                specs[1],
                _params(job),
                out,
                quiet=True,
                voxelized=voxelized,
                watch=watch,
                more_meshes=tuple(specs[2:]),
            )
        except StageFailure as exc:
            failure = exc
            res = exc.result or res
        except InputError as exc:
            failure = StageFailure("input", str(exc), 2)
        rec = _record(job, res, failure)
        if not rec["seconds"]:
            rec["seconds"] = round(time.perf_counter() - t, 3)
        return rec

    if not pack:
        return go(Path(out_dir))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "job"
        out.mkdir()
        rec = go(out)
        buf = io.BytesIO()
        with tarfile.open(fileobj=buf, mode="w:gz") as tar:
            tar.add(out, arcname=".")
        rec["pack"] = buf.getvalue()
    return rec


def _unpack(data: bytes, dest: Path) -> None:
    """A job's folder sent back packed replaces DIR/<job> whole."""
    from dissect.core.io import replaced_dir

    with replaced_dir(dest) as tmp:
        with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
            tar.extractall(tmp, filter="data")


def check_batch_dir(out, jobs: list[dict], inputs=()) -> Path:
    """Validate the batch folder before any work (InputError): DIR itself is
    written into, not replaced (a batch resumes there), so it must be a new or
    empty folder or an earlier batch's (summary.csv or a job's folder); each
    job's folder DIR/<job> is replaced whole, so it gets the checks of a
    build's output folder (it must not hold an input: a mesh, the jobs file;
    a 2D primitive is no file)."""
    from dissect.batch_forms import files
    from dissect.core.io import check_output_dir

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"output {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        ours = (out / "summary.csv").is_file() or any((out / j["name"]).is_dir() for j in jobs)
        if not ours:
            raise InputError(
                f"output folder {out} holds files that are not an earlier batch's; "
                "choose a new or empty folder"
            )
    for job in jobs:
        check_output_dir(out / job["name"], inputs=[*files(job), *inputs])
    return out


def finished(out: Path, job: dict) -> dict | None:
    """The record of a finished job with the same options, or None."""
    f = out / job["name"] / RECORD
    try:
        rec = json.loads(f.read_text())
    except (OSError, ValueError):
        return None
    return rec if rec.get("options") == job else None


COLUMNS = [
    "job",
    "valid",
    "form_a",
    "holes_a_percent",
    "form_b",
    "holes_b_percent",
    "steady",
    "seconds",
    "stopped",
    "seed",
]


def _row(rec: dict, n: int = 2) -> dict:
    from dissect.batch_forms import _letter

    forms = list(rec.get("holes", {}).items()) + [(None, None)] * n
    row = {"job": rec["job"], "valid": rec["valid"]}
    for k in range(n):
        row[f"form_{_letter(k)}"] = forms[k][0]
        row[f"holes_{_letter(k)}_percent"] = forms[k][1] and forms[k][1]["percent"]
    return {
        **row,
        "steady": rec.get("steady"),
        "seconds": rec.get("seconds"),
        "stopped": rec.get("stopped"),
        "seed": rec.get("seed"),
    }


def summary_csv(records: list[dict]) -> str:
    """COLUMNS, and form_c, holes_c_percent ... when a job has a third form ..."""
    from dissect.batch_forms import columns

    n = max([2, *(len(r.get("holes", {})) for r in records)])
    buf = io.StringIO()
    w = csv.DictWriter(buf, columns(COLUMNS, n), lineterminator="\n")
    w.writeheader()
    for rec in records:
        row = _row(rec, n)
        w.writerow(
            {
                k: "" if v is None else ("yes" if v is True else "no" if v is False else v)
                for k, v in row.items()
            }
        )
    return buf.getvalue()


def summary_table(records: list[dict]) -> str:
    """The table `dissect batch` prints: job, valid, holes per form, steady, seconds."""

    def yn(v):
        return "-" if v is None else ("yes" if v else "no")

    rows = [
        ("job", "valid", "holes per form (deleted boundary voxels)", "steady", "seconds", "stopped")
    ]
    for rec in records:
        holes = (
            ", ".join(f"{f} {h['percent']:.1f} %" for f, h in rec.get("holes", {}).items()) or "-"
        )
        rows.append(
            (
                rec["job"],
                yn(rec["valid"]),
                holes,
                yn(rec.get("steady")),
                f"{rec['seconds']:.1f}" if rec.get("seconds") is not None else "-",
                rec.get("stopped") or "-",
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)


def run_batch(
    jobs: list[dict],
    out_dir,
    workers: int = 1,
    cluster: str | None = None,
    quiet: bool = False,
    on_event=None,
) -> tuple[list[dict], dict]:
    """Every job not finished yet, `workers` at a time in local processes (0:
    one per usable core) or as Ray tasks on `cluster`. Returns the records in
    job order (a lost job: {"job", "stopped": "lost", ...}) and counts
    {"ran", "reused", "lost"}; writes DIR/summary.csv."""
    from dissect.core.io import write_json_atomic, write_text_atomic
    from dissect.core.progress import MultiProgress
    from dissect.core.workers import open_pool, usable_cores

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    records = {}
    todo = []
    for job in jobs:
        rec = finished(out, job)
        if rec is not None:
            records[job["name"]] = rec
        else:
            todo.append(job)
    counts = {"ran": 0, "reused": len(records), "lost": 0}
    board = MultiProgress("  job", [j["name"] for j in jobs], quiet=quiet)
    for name, rec in records.items():
        board.lines[name] = "done before (not redone)"
    if todo:
        by_name = {j["name"]: j for j in todo}
        longest = max(j["time_limit"] for j in todo)
        timeout = longest * 1.5 + 1800  # design + fab + sim + manual
        with open_pool(workers or usable_cores(), cluster, task_timeout=timeout) as pool:
            for job in todo:
                if cluster:
                    from dissect.batch_forms import voxelize

                    try:
                        vox = voxelize(job)
                    except InputError as exc:  # the job fails as `build` would, on the driver
                        from dissect.pipeline import BuildResult, StageFailure

                        rec = _record(job, BuildResult(), StageFailure("input", str(exc), 2))
                        records[job["name"]] = _save(out, rec, write_json_atomic)
                        counts["ran"] += 1
                        continue
                    pool.submit(job["name"], run_job, job, "", pool.put(vox), True)
                else:
                    (out / job["name"]).mkdir(exist_ok=True)
                    pool.submit(job["name"], run_job, job, str(out / job["name"]))
            while pool.pending():
                for kind, name, value in pool.events(0.25):
                    if on_event:
                        on_event(kind, name, value)
                    if kind == "progress":
                        tot = f" {value['done']}/{value['total']}" if value["total"] else ""
                        board.set(name, f"{value['stage']}{tot} {value['note']}".rstrip())
                    elif kind == "done":
                        if "pack" in value:
                            _unpack(value.pop("pack"), out / name)
                        records[name] = _save(out, value, write_json_atomic)
                        counts["ran"] += 1
                        board.set(name, _line(value), force=True)
                    elif kind in ("lost", "error"):
                        job = by_name[name]
                        records[name] = {
                            "job": name,
                            "options": job,
                            "valid": False,
                            "stopped": kind,
                            "error": value,
                            "holes": {},
                            "steady": None,
                            "seconds": None,
                        }
                        counts["lost"] += 1
                        board.set(
                            name, f"{kind}: {value} (run the batch again to redo it)", force=True
                        )
                    elif kind == "retry":
                        board.set(name, f"worker lost ({value}); retrying", force=True)
                board.draw()
    board.close()
    ordered = [records[j["name"]] for j in jobs if j["name"] in records]
    write_text_atomic(out / "summary.csv", summary_csv(ordered))
    return ordered, counts


def _save(out: Path, rec: dict, write_json_atomic) -> dict:
    d = out / rec["job"]
    d.mkdir(parents=True, exist_ok=True)
    write_json_atomic(d / RECORD, rec)
    return rec


def _line(rec: dict) -> str:
    holes = ", ".join(f"{f} {h['percent']:.1f} %" for f, h in rec.get("holes", {}).items())
    what = "built" if rec["stopped"] == "done" else f"stopped at {rec['stopped']}"
    return f"{what}{', ' + holes if holes else ''}, {rec['seconds']:.1f} s"
