"""The paper's Figure 16 experiment: a 4x4x4 cube cut into m pieces of equal
size (or within one voxel), generalized vs recursive interlocking.

For m = 6..12, both models, 5 seeds each, a time limit per run: how many
runs found a puzzle (checked by dissect.core.verify, the checker behind `dissect
verify`; recursive results must also pass its recursive-interlocking test)
and the median seconds of those that did. Also the paper's construction
tree (dissect.solver.design.search through dissect.solver.interlock.tree) on the same requests.
After the first m at which every run of a (model, method) fails, larger m
are not run for it (marked "not run").

    python bench/interlock_cube.py                      # print the table
    python bench/interlock_cube.py --write              # and replace our section of docs/benchmarks.md
    python bench/interlock_cube.py --json results.json  # raw runs
    python bench/interlock_cube.py --from-json results.json --write   # docs from saved runs
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from dissect.core.verify import verify  # noqa: E402
from dissect.solver.interlock.methods import interlock, to_puzzle  # noqa: E402
from dissect.solver.interlock.request import Request  # noqa: E402
from dissect.solver.interlock.shape import primitive  # noqa: E402

HEADING = "## Interlocking 4x4x4 cube (paper Figure 16) — `bench/interlock_cube.py`"
# Tang et al. 2019, section 6 / Figure 16: results found within 48 hours
PAPER = {"generalized": range(6, 11), "recursive": range(6, 9)}
# DESIA (Wang, Song, Pauly 2018): conventional interlocking 4^3 cube
DESIA = {7: "0.3 s", 8: "12 s", 9: "1.13 h"}


def run_one(shape, m: int, model: str, method: str, seed: int, limit: float) -> dict:
    req = Request(m, equal=True, model=model, method=method, seed=seed, time_limit_s=limit)
    t = time.perf_counter()
    res = interlock(shape.occupancy, req)
    sec = time.perf_counter() - t
    row = {
        "m": m,
        "model": model,
        "method": res.method,
        "seed": seed,
        "seconds": round(sec, 2),
        "found": res.labels is not None,
        "failure": res.failure or None,
    }
    if res.labels is not None:
        rep = verify(to_puzzle(shape, res.labels, res.directions, 8.0, {}))
        fr = rep["forms"][0]
        sizes = np.bincount(res.labels.ravel())[1:]
        row.update(
            valid=rep["valid"],
            recursive=fr["recursive_interlocking"]["interlocking"],
            key=fr["conventional_interlocking"]["key"],
            sizes=[int(sizes.min()), int(sizes.max())],
        )
        ok = (
            rep["valid"]
            and sizes.max() - sizes.min() <= 1
            and (model != "recursive" or row["recursive"])
        )
        row["found"] = bool(ok)
    return row


def cell(rows: list[dict]) -> str:
    if not rows:
        return "not run"
    ok = [r["seconds"] for r in rows if r["found"]]
    s = f"{len(ok)}/{len(rows)}"
    if ok:
        s += f", {statistics.median(ok):.1f} s"
    return s


def table(runs: list[dict], ms, seeds: int, limit: float, tree_limit: float) -> str:
    def pick(model, method, m):
        return [r for r in runs if r["model"] == model and r["method"] == method and r["m"] == m]

    lines = [
        "| m | generalized, exact | recursive, exact | generalized, tree | paper (48 h) | DESIA |",
        "|---:|---|---|---|---|---|",
    ]
    for m in ms:
        paper = ", ".join(k for k in ("generalized", "recursive") if m in PAPER[k]) or "none"
        if m > 10:
            paper = "not tried"
        lines.append(
            f"| {m} | {cell(pick('generalized', 'exact', m))} | {cell(pick('recursive', 'exact', m))} "
            f"| {cell(pick('generalized', 'tree', m))} | {paper} | {DESIA.get(m, '—' if m < 10 else 'none')} |"
        )
    return "\n".join(lines)


def largest(runs, model, method):
    ok = [r["m"] for r in runs if r["model"] == model and r["method"] == method and r["found"]]
    return max(ok) if ok else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--m", default="6-12", help="range of piece counts, e.g. 6-12 or 10")
    ap.add_argument("--seeds", type=int, default=5, help="seeds per (model, m)")
    ap.add_argument("--time-limit", type=float, default=60.0, help="seconds per exact run")
    ap.add_argument("--tree-time-limit", type=float, default=60.0, help="seconds per tree run")
    ap.add_argument("--no-tree", action="store_true", help="skip the construction-tree rows")
    ap.add_argument("--json", metavar="PATH", help="write the raw runs as JSON")
    ap.add_argument(
        "--write", action="store_true", help="replace our section of docs/benchmarks.md"
    )
    ap.add_argument(
        "--from-json",
        metavar="PATH",
        help="do not run: rebuild the table (and with --write the docs) from a --json file",
    )
    args = ap.parse_args(argv)
    lo, _, hi = args.m.partition("-")
    ms = list(range(int(lo), int(hi or lo) + 1))
    if args.from_json:
        saved = json.loads(Path(args.from_json).read_text())
        text = table(saved["runs"], ms, args.seeds, args.time_limit, args.tree_time_limit)
        print(text)
        if args.write:
            write_docs(text, saved["runs"], args, saved["seconds"])
        return 0
    shape = primitive("cube:4")
    plans = [("generalized", "exact", args.time_limit), ("recursive", "exact", args.time_limit)]
    if not args.no_tree:
        plans.append(("generalized", "tree", args.tree_time_limit))
    runs = []
    t0 = time.perf_counter()
    for model, method, limit in plans:
        for m in ms:
            rows = [run_one(shape, m, model, method, seed, limit) for seed in range(args.seeds)]
            for r in rows:
                print(json.dumps(r), file=sys.stderr, flush=True)
            runs.extend(rows)
            if not any(r["found"] for r in rows):
                break  # larger m are harder still: not run
    total = time.perf_counter() - t0
    text = table(runs, ms, args.seeds, args.time_limit, args.tree_time_limit)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps({"runs": runs, "seconds": round(total, 1)}, indent=1))
    if args.write:
        write_docs(text, runs, args, total)
    return 0


def write_docs(text: str, runs, args, total: float) -> None:
    date = time.strftime("%Y-%m-%d")
    lg = {
        k: largest(runs, *k)
        for k in (("generalized", "exact"), ("recursive", "exact"), ("generalized", "tree"))
    }
    body = f"""{HEADING} ({date})

Each cell: runs that found a valid puzzle out of {args.seeds} seeds, and the median seconds
of those (wall clock, encoding included). Pieces of equal size or within one voxel (`--equal`),
{args.time_limit:g} s per exact run, {args.tree_time_limit:g} s per tree run. Every puzzle is
checked by `dissect.core.verify`; recursive ones must also pass its recursive-interlocking test
(every intermediate assembly has a single key). The machine's 2 cores were shared with other
work during the run (load average about 3-4), so seconds are pessimistic.

{text}

Largest m found here: generalized {lg[("generalized", "exact")]} (exact), recursive
{lg[("recursive", "exact")]} (exact), generalized {lg[("generalized", "tree")]} (the paper's
construction tree through `dissect.solver.design.search`). Paper: generalized up to m = 10 and recursive up to
m = 8 within 48 h each (Figure 16; m = 6..10 tried). DESIA (Wang, Song, Pauly 2018,
conventional interlocking): 7 / 8 / 9 parts in 0.3 s / 12 s / 1.13 h, no more than 9. Total
benchmark time {total / 60:.0f} min. Method and encoding: docs/interlock.md.
"""
    path = ROOT / "docs" / "benchmarks.md"
    doc = path.read_text()
    start = doc.find(HEADING)
    if start >= 0:
        end = doc.find("\n## ", start + len(HEADING))
        doc = doc[:start] + body + ("\n" + doc[end + 1 :] if end >= 0 else "")
    else:
        doc = doc.rstrip("\n") + "\n\n" + body
    path.write_text(doc)


if __name__ == "__main__":
    sys.exit(main())
