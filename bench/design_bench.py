"""Acceptance benchmark of `dissect design` on the paper's pairs (Table 1).

For each pair at the paper's piece count and a resolution near the paper's,
and each seed: design with a time limit, then check the puzzle with both
checkers (ours and, when ../shared/tools/verify_puzzle.py exists, the
independent one). Prints a markdown table and, with --write, replaces the
design section of docs/benchmarks.md.

Usage: python bench/design_bench.py [--seeds 5] [--time-limit 600] [--jobs 2]
       [--method plan|paper] [--pairs sofa-chair,torus-cube,...] [--write]
       [--json FILE] [--resume EARLIER.json] [--from-json FILE] [--keep DIR]
Each valid puzzle is also run through `dissect sim` (its verdict per form).
Meshes come from ../shared/meshes (not shipped: several are not free to copy).
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
MESHES = SHARED / "meshes"
REFERENCE = SHARED / "tools" / "verify_puzzle.py"

# name: (mesh a, up a, mesh b, up b, resolution, pieces, paper resolutions, paper T-o-C + T-o-P minutes)
PAIRS = {
    "sofa-chair": ("sofa.obj", "y", "chair.obj", "y", 20, 16, "10x9x8 - 8x8x12", 7.3 + 4.8),
    "torus-cube": ("torus.stl", "z", "cube.obj", "z", 14, 14, "13x15x13 - 8x8x8", 19.2 + 14.3),
    "bunny-cube": ("bunny.off", "y", "cube.obj", "z", 16, 19, "15x15x12 - 10x10x10", 10.7 + 18.2),
    "stool-dinosaur": (
        "stool.obj",
        "y",
        "dinosaur_trex.obj",
        "y",
        26,
        15,
        "12x12x12 - 8x22x17",
        30.1 + 23.1,
    ),
    "bowl-bottle": ("bowl.obj", "z", "bottle.obj", "y", 26, 21, "18x9x18 - 8x8x26", 160.8 + 34.9),
    "duck-teapot": (
        "duck.glb",
        "y",
        "teapot.obj",
        "y",
        27,
        22,
        "27x13x17 - 16x17x19",
        112.2 + 33.7,
    ),
    "teapot-snail": (
        "teapot.obj",
        "y",
        "snail_capped.obj",
        "z",
        29,
        25,
        "25x13x16 - 29x11x14",
        66.2 + 38.1,
    ),
}


def run_one(
    report,
    name: str,
    seed: int,
    time_limit: float,
    method: str = "plan",
    keep: str | None = None,
    sim: bool = True,
) -> dict:
    """One (pair, seed) run, as a task of dissect.core.workers (report: its progress).
    With `keep`, the puzzle and its sim.json are kept in keep/PAIR-sSEED/;
    without `sim`, the puzzle is not simulated (bench/judge_bench.py judges kept puzzles)."""
    sys.path.insert(0, str(ROOT))
    from dissect.core.puzzle import save
    from dissect.solver.design.designer import design_models
    from dissect.solver.design.params import Params
    from dissect.solver.voxelize import voxelize_pair

    a_file, up_a, b_file, up_b, res, m, _, _ = PAIRS[name]
    a, b, _ = voxelize_pair(MESHES / a_file, MESHES / b_file, res, up_a=up_a, up_b=up_b)
    best = {"depth": 0}

    def progress(depth, stats):
        best["depth"] = max(best["depth"], depth)
        report({"depth": best["depth"]})

    t = time.perf_counter()
    params = Params.default(pieces=m, seed=seed, time_limit_s=time_limit, method=method)
    r = design_models(a, b, params, progress=progress)
    row = {
        "pair": name,
        "seed": seed,
        "method": method,
        "seconds": round(time.perf_counter() - t, 1),
        "dims": [list(a.occupancy.shape), list(b.occupancy.shape)],
        "voxels": [a.voxels, b.voxels],
        "valid": r.puzzle is not None,
        "deepest": best["depth"],
        "pieces": m,
        "failure": r.failure or None,
        "report": {k: r.report.get(k) for k in ("seconds", "piece_sizes", "appearance", "plan")},
    }
    if r.puzzle is not None:
        with tempfile.TemporaryDirectory() as d:
            if keep:
                d = Path(keep) / f"{name}-s{seed}"
                d.mkdir(parents=True, exist_ok=True)
            p = Path(d) / "puzzle.json"
            save(r.puzzle, p)
            if REFERENCE.exists():
                ref = subprocess.run(
                    [sys.executable, str(REFERENCE), str(p)], capture_output=True, text=True
                )
                row["reference_valid"] = ref.returncode == 0
            if not sim:
                return row
            t = time.perf_counter()
            cmd = [sys.executable, "-m", "dissect", "sim", str(p), "--json"]
            sim = subprocess.run(
                cmd + ["--drops", str(SIM_DROPS)], capture_output=True, text=True, cwd=ROOT
            )
            row["sim_s"] = round(time.perf_counter() - t, 1)
            if keep:
                (Path(d) / "sim.json").write_text(sim.stdout)
            try:
                rep = json.loads(sim.stdout)
                row["sim"] = {f["name"]: bool(f["steady"]) for f in rep["forms"]}
                row["hold"] = {f["name"]: (f.get("hold") or {}).get("g") for f in rep["forms"]}
            except (ValueError, KeyError, TypeError):
                row["sim"] = {"error": (sim.stderr or sim.stdout).strip()[-200:]}
    return row


def run_all(
    jobs,
    time_limit: float,
    workers: int,
    cluster=None,
    method: str = "plan",
    json_path=None,
    reused=None,
    keep_dir=None,
    sim: bool = True,
) -> list[dict]:
    """Every (pair, seed) on the workers of dissect.core.workers (the pool of the
    seed portfolio: local processes, or Ray tasks with --cluster). Each row is
    printed as it comes and, with json_path, the rows so far are written there
    (so a long run can be tabled before it ends), after the rows of `reused` (an earlier
    run's, {(pair, seed): row}); keep_dir is run_one's `keep`."""
    sys.path.insert(0, str(ROOT))
    from dissect.core.workers import open_pool

    rows = {}
    with open_pool(workers, cluster, task_timeout=time_limit * 1.5 + 120) as pool:
        for j in jobs:
            pool.submit(j, run_one, j[0], j[1], time_limit, method, keep_dir, sim)
        while pool.pending():
            for kind, key, value in pool.events(1.0):
                if kind == "done":
                    rows[key] = value
                    print(
                        f"{value['pair']} seed {value['seed']}: valid {value['valid']}", flush=True
                    )
                    if json_path:
                        done = list((reused or {}).values()) + [rows[j] for j in jobs if j in rows]
                        Path(json_path).write_text(json.dumps(done, indent=1))
                elif kind in ("lost", "error"):
                    print(f"{key}: {kind}: {value}", file=sys.stderr)
    return [rows[j] for j in jobs if j in rows]


SIM_DROPS = 4  # drops per floor in the benchmark's steadiness check (dissect sim's default: 8)


def fill_hold(rows: list[dict], keep: Path) -> None:
    """Rows run before `dissect sim` reported the weakest fit: compute it from the
    kept puzzle (keep/PAIR-sSEED/puzzle.json), as `dissect sim` does by default."""
    sys.path.insert(0, str(ROOT))
    from dissect.core.puzzle import load
    from dissect.sim.simparams import SimParams
    from dissect.sim.simulation import hold_report

    for r in rows:
        p = keep / f"{r['pair']}-s{r['seed']}" / "puzzle.json"
        if r.get("hold") or not p.exists():
            continue
        pz = load(p)
        r["hold"] = {}
        for f in pz.forms:
            h = hold_report(f.labels, pz.voxel_size_mm, SimParams())
            r["hold"][f.name] = h["g"] if h else None


def _first_s(row) -> float | None:
    """Seconds to the first valid puzzle (planned design: plan + formula + first model)."""
    plan = row["report"].get("plan")
    if not row["valid"]:
        return None
    if not plan:
        return row["seconds"]
    return sum(
        a.get("plan_s", 0) + a.get("build_s", 0) + a.get("first_s", 0) for a in plan["attempts"]
    )


def _median(xs):
    xs = sorted(xs)
    return xs[len(xs) // 2] if xs else None


def table(rows: list[dict], seeds: int, time_limit: float) -> str:
    out = [
        f"| pair | m | grids (ours) | valid / {seeds} seeds | holes after post-processing, "
        "A / B (share of boundary, median [max]) | first valid s (median) | total s (median) | "
        "steady in sim (forms) | weakest fit, g (median [min]) | paper (res, min) |",
        "|---|---:|---|---:|---|---:|---:|---|---|---|",
    ]
    for name in PAIRS:
        rs = [r for r in rows if r["pair"] == name]
        if not rs:
            continue
        ok = [r for r in rs if r["valid"] and r.get("reference_valid", True)]
        holes = [[], []]
        for r in ok:
            for k, f in enumerate(r["report"]["appearance"]):
                af = f["after_postprocess"]
                holes[k].append(100 * af["deleted_boundary"] / max(1, af["boundary_voxels"]))
        hole_txt = " / ".join(f"{_median(h):.1f} % [{max(h):.1f}]" for h in holes) if ok else "-"
        firsts = [x for x in (_first_s(r) for r in ok) if x is not None]
        steady = sum(sum(v is True for v in r.get("sim", {}).values()) for r in ok)
        holds = [
            g if g is not None else float("inf") for r in ok for g in (r.get("hold") or {}).values()
        ]
        hold_txt = f"{_median(holds):.1f} [{min(holds):.1f}]" if holds else "-"
        dims = " - ".join("x".join(map(str, d)) for d in rs[0]["dims"])
        paper = PAIRS[name]
        total = (
            "%.0f" % _median([r["seconds"] for r in ok]) if ok else f"> {time_limit:.0f} (limit)"
        )
        out.append(
            f"| {name} | {paper[5]} | {dims} ({rs[0]['voxels'][0]} vox) | {len(ok)} | {hole_txt} | "
            f"{'%.0f' % _median(firsts) if firsts else '-'} | {total} | "
            f"{f'{steady} of {2 * len(ok)}' if ok else '-'} | {hold_txt} | {paper[6]}, {paper[7]:.1f} |"
        )
    return "\n".join(out)


def hold_split(rows: list[dict]) -> str:
    """How the weakest fit (dissect.core.hold) separates the forms `dissect sim`
    found steady from the others, over every form with both numbers."""
    pairs = []
    for r in rows:
        for name, steady in (r.get("sim") or {}).items():
            g = (r.get("hold") or {}).get(name, "missing")
            if isinstance(steady, bool) and g != "missing":
                pairs.append((float("inf") if g is None else g, steady))
    good = sorted(g for g, st in pairs if st)
    bad = sorted(g for g, st in pairs if not st)
    if not good or not bad:
        return ""

    def below(xs, g):
        return sum(x < g for x in xs)

    return (
        f"Weakest fit (`dissect sim`'s `hold`) against the verdict, {len(pairs)} forms with both: "
        f"the {len(good)} steady forms hold {good[0]:.1f}-{good[-1]:.1f} g (median {_median(good):.1f}), "
        f"the {len(bad)} others {bad[0]:.1f}-{bad[-1]:.1f} g (median {_median(bad):.1f}; "
        f"{sum(g == 0 for g in bad)} hold nothing). Below 10 g: {below(good, 10)} of the {len(good)} "
        f"steady forms, {below(bad, 10)} of the {len(bad)} others."
    )


def time_table(rows: list[dict]) -> str:
    """Median seconds per step of the planned design, per pair (valid runs)."""
    out = [
        "| pair | plan | formula | first puzzle | improvement | post-processing | sim |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name in PAIRS:
        rs = [r for r in rows if r["pair"] == name and r["valid"] and r["report"].get("plan")]
        if not rs:
            continue
        keys = ("plan_s", "build_s", "first_s", "improve_s")
        cols = {
            k: [sum(a.get(k, 0) for a in r["report"]["plan"]["attempts"]) for r in rs] for k in keys
        }
        post = [r["report"]["seconds"].get("postprocess", 0) for r in rs]
        sim = [r.get("sim_s", 0) for r in rs]
        vals = [_median(cols[k]) for k in keys] + [_median(post), _median(sim)]
        out.append(f"| {name} | " + " | ".join(f"{v:.1f}" for v in vals) + " |")
    return "\n".join(out)


# Hand-written reading of the last run (docs/benchmarks.md shows it under the tables).
NOTES = """Reading (2026-12-17, `--method plan`, seeds 0-4, 600 s each, 2 jobs). Seeds 0-1 of
the six pairs ran with four to six other jobs on the 2 cores (load 4-7), seeds 2-4 and duck-teapot
with one or two prototype runs beside them (load 2-4), so the runs cut by the time limit (`stopped_by_deadline`:
bunny-cube, bowl-bottle, teapot-snail, duck-teapot) improved less on seeds 0-1. duck-teapot ran after
the ball radius cap of 7 (docs/solver.md; before it, 0 of 5 seeds found a first puzzle in 600 s); the
cap changes no other pair's formula, so their rows stand for the same code. The weakest fit is
computed from the kept puzzles, so it is missing for seeds 0-1 of the six pairs. Against issue 17:
'every pair valid for >= 3 of 5 seeds (both checkers)' holds: 5 of 5 on six pairs, 3 of 5 on
duck-teapot (the others ran out of time before a first puzzle). 'At most 3 % of each form's boundary
deleted' is missed everywhere: medians 7-18 % where the shapes have much in common, 22-36 % on
bowl-bottle, stool-dinosaur and duck-teapot. 'First valid puzzle within 60 s' is met by the median on
four pairs (11-51 s), not on bowl-bottle (121 s), teapot-snail (207 s) or duck-teapot (355-546 s).
Steadiness is the gap: 17 of the 66 forms pass every shake and blanket drop of `dissect sim`; 16 of
the 30 unsteady forms kept come apart even on the shaken table, and their weakest fit is mostly a
group of pieces held by a few clamped faces (below)."""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=600.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cluster", metavar="ADDRESS", help="run on this Ray cluster instead")
    ap.add_argument("--method", choices=("plan", "paper"), default="plan")
    ap.add_argument("--pairs", default=",".join(PAIRS))
    ap.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    ap.add_argument("--json", metavar="FILE", help="also write the raw rows")
    ap.add_argument(
        "--keep", metavar="DIR", help="keep each puzzle.json and sim.json in DIR/PAIR-sSEED/"
    )
    ap.add_argument(
        "--no-sim",
        action="store_true",
        help="do not simulate the puzzles (bench/judge_bench.py judges the kept ones)",
    )
    ap.add_argument(
        "--resume",
        metavar="FILE",
        help="reuse the rows of an earlier --json run (same method) and run only the missing (pair, seed)s",
    )
    ap.add_argument(
        "--from-json",
        metavar="FILE",
        help="do not run: rebuild the table (and docs) from --json rows",
    )
    a = ap.parse_args()
    if a.from_json:
        rows = json.loads(Path(a.from_json).read_text())
        if a.keep:
            fill_hold(rows, Path(a.keep))
    else:
        if not MESHES.exists():
            sys.exit(f"needs the test meshes in {MESHES}")
        names = [n for n in a.pairs.split(",") if n]
        jobs = [(n, s) for n in names for s in range(a.seeds)]
        old = {}
        if a.resume:
            for r in json.loads(Path(a.resume).read_text()):
                if r.get("method", "paper") == a.method and (r["pair"], r["seed"]) in jobs:
                    old[(r["pair"], r["seed"])] = r
        todo = [j for j in jobs if j not in old]
        if a.resume:
            print(f"{len(old)} rows reused from {a.resume}, {len(todo)} to run", flush=True)
        new = run_all(
            todo,
            a.time_limit,
            a.jobs,
            a.cluster,
            a.method,
            json_path=a.json,
            reused=old,
            keep_dir=a.keep,
            sim=not a.no_sim,
        )
        rows = [old[j] for j in jobs if j in old] + new
        rows.sort(key=lambda r: (list(PAIRS).index(r["pair"]), r["seed"]))
    text = table(rows, a.seeds, a.time_limit)
    times = time_table(rows)
    split = hold_split(rows)
    print(text + "\n\n" + times + ("\n\n" + split if split else ""))
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    if a.write:
        doc = ROOT / "docs" / "benchmarks.md"
        method = rows[0].get("method", "paper") if rows else a.method
        head = (
            f"## Designer on the paper's pairs — `bench/design_bench.py` ({date.today()})\n\n"
            f"`--method {method}`, {a.seeds} seeds per pair, {a.time_limit:.0f} s time limit each, "
            f"{a.jobs} jobs on {platform.machine()} (2 cores). 'valid' counts puzzles accepted by "
            f"both checkers; each valid puzzle then goes through `dissect sim` ({SIM_DROPS} drops "
            "per floor; steady = every shake and blanket drop).\n\n"
        )
        section = (
            head
            + text
            + "\n\nSeconds per step (median over the valid runs):\n\n"
            + times
            + "\n\n"
            + (split + "\n\n" if split else "")
            + NOTES
            + "\n"
        )
        s = doc.read_text()
        start = s.find("## Designer on the paper's pairs")
        if start >= 0:
            end = s.find("\n## ", start + 5)
            s = s[:start] + section + (s[end + 1 :] if end >= 0 else "")
        else:
            s = s.rstrip() + "\n\n" + section
        doc.write_text(s)


if __name__ == "__main__":
    main()
