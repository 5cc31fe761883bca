"""Acceptance benchmark of `dissect design` on the paper's pairs (Table 1).

For each pair at the paper's piece count and a resolution near the paper's,
and each seed: design with a time limit, then check the puzzle with both
checkers (ours and, when ../shared/tools/verify_puzzle.py exists, the
independent one). Prints a markdown table and, with --write, replaces the
design section of docs/benchmarks.md.

Usage: python bench/design_bench.py [--seeds 5] [--time-limit 60] [--jobs 2]
       [--pairs sofa-chair,torus-cube,...] [--write]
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
from concurrent.futures import ProcessPoolExecutor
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


def run_one(name: str, seed: int, time_limit: float) -> dict:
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

    t = time.perf_counter()
    r = design_models(
        a, b, Params.default(pieces=m, seed=seed, time_limit_s=time_limit), progress=progress
    )
    row = {
        "pair": name,
        "seed": seed,
        "seconds": round(time.perf_counter() - t, 1),
        "dims": [list(a.occupancy.shape), list(b.occupancy.shape)],
        "voxels": [a.voxels, b.voxels],
        "valid": r.puzzle is not None,
        "deepest": best["depth"],
        "pieces": m,
        "failure": r.failure or None,
        "report": {k: r.report.get(k) for k in ("seconds", "piece_sizes", "appearance")},
    }
    if r.puzzle is not None and REFERENCE.exists():
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "puzzle.json"
            save(r.puzzle, p)
            ref = subprocess.run(
                [sys.executable, str(REFERENCE), str(p)], capture_output=True, text=True
            )
            row["reference_valid"] = ref.returncode == 0
    return row


def table(rows: list[dict], seeds: int, time_limit: float) -> str:
    out = [
        f"| pair | m | grids (ours) | valid / {seeds} seeds | deepest piece | holes after post-processing "
        f"(share of boundary) | construction + post s | paper (res, min) |",
        "|---|---:|---|---:|---:|---|---:|---|",
    ]
    for name in PAIRS:
        rs = [r for r in rows if r["pair"] == name]
        if not rs:
            continue
        ok = [r for r in rs if r["valid"]]
        both = [r for r in ok if r.get("reference_valid", True)]
        holes, secs = [], []
        for r in ok:
            ap = r["report"]["appearance"]
            holes.append(
                max(
                    100
                    * f["after_postprocess"]["deleted_boundary"]
                    / max(1, f["after_postprocess"]["boundary_voxels"])
                    for f in ap
                )
            )
            secs.append(sum(r["report"]["seconds"].values()))
        dims = " - ".join("x".join(map(str, d)) for d in rs[0]["dims"])
        paper = PAIRS[name]
        out.append(
            f"| {name} | {paper[5]} | {dims} ({rs[0]['voxels'][0]} vox) | {len(both)} | "
            f"{max(r['deepest'] for r in rs)} of {paper[5] - 1} | "
            f"{'max %.1f %%' % max(holes) if holes else '-'} | "
            f"{'median %.0f' % sorted(secs)[len(secs) // 2] if secs else f'> {time_limit:.0f} (limit)'} | "
            f"{paper[6]}, {paper[7]:.1f} |"
        )
    return "\n".join(out)


# What the table means against issue 3's targets; the numbers in braces come from the rows.
TARGETS = """Targets (issue 3): every pair valid for at least 4 of 5 seeds, deleted boundary voxels after
post-processing at most 3 % per form, construction + post-processing at most 60 s. Measured: {valid} of
{runs} runs valid within {limit:.0f} s, so every target is missed on every pair, by the whole margin. The
construction tree gets {lo:.0f}-{hi:.0f} % of the pieces placed (column "deepest piece") and then backtracks
until the limit. Why: most candidates stall in co-expansion below 0.6 M (bunny-cube seed 0, 40 s: 1122 of
1560; teapot-snail seed 0, 60 s, depths 18-21: 680 of 749), because along the tree the two remaining
volumes drift apart (torus-cube: 0.58 of the voxels outside the best overlap at the start, 0.44 after 6
pieces, 0.57-0.73 after 10) until there is no room left for a whole piece: on the deepest teapot-snail
state (4 pieces left, 229 and 245 voxels) none of the 96 best alignments, in any of the 6 directions,
leaves a common region of 0.6 M voxels that a piece could take without a noticeable deletion, and the
exact end game (the last <= 4 pieces as one SAT formula, solver/endgame_exact.py) proves its formula
unsatisfiable under the whole-volume alignments even with unlimited deletions. This run includes the
region seeds (coseeding.region_seeds: seeds in such common regions over all alignments when paired seeds
give too few valid pieces). Against the previous run of this benchmark without them (2026-12-13), the
deepest piece went sofa-chair 12 -> 12, torus-cube 11 -> 11, bunny-cube 15 -> 16, stool-dinosaur 6 -> 10 (its
tree was exhausted in 17-22 s before), bowl-bottle 10 -> 15, duck-teapot 15 -> 17, teapot-snail 20 -> 21; they
do not stop the drift. Tried without a valid puzzle (docs/solver.md,
all selectable): seeding on the skins first, backjumping, restarts, deletion budgets up to 13x the paper's, pieces at the
full fair share, bounding the volume left, ranking children by the room they leave, unequal volumes with a
free interior to delete, 4x and 10x the paper's weight on F3, letting co-expansion cut R apart, 600 s
instead of 60; each moves the deepest piece by about one. Longer runs (seed 0): sofa-chair 7200 s reaches 13
of 15 (13 at 573 s, 12502 nodes), torus-cube 2400 s without the exact end game 12 of 13 (at 31 s, 7109 nodes):
depth-first search stays below the same dead nodes. With 20 or 24 pieces instead of the paper's 16 and 14,
the tree still stops 3-6 pieces before the end, where the exact end game refutes the states mostly on
generalized interlocking of the last pieces with the placed ones. What would close it: a construction step that keeps the
two remainders alike, e.g. choosing a window of the next pieces together, which the exact formula cannot
yet do at these sizes (6 pieces left: no answer in 300000 conflicts, 127 s). Small pairs (tests/test_design.py,
examples/) design in seconds."""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--pairs", default=",".join(PAIRS))
    ap.add_argument("--write", action="store_true", help="update docs/benchmarks.md")
    ap.add_argument("--json", metavar="FILE", help="also write the raw rows")
    ap.add_argument(
        "--from-json",
        metavar="FILE",
        help="do not run: rebuild the table (and docs) from --json rows",
    )
    a = ap.parse_args()
    if a.from_json:
        rows = json.loads(Path(a.from_json).read_text())
    else:
        if not MESHES.exists():
            sys.exit(f"needs the test meshes in {MESHES}")
        names = [n for n in a.pairs.split(",") if n]
        jobs = [(n, s) for n in names for s in range(a.seeds)]
        with ProcessPoolExecutor(a.jobs) as ex:
            rows = list(
                ex.map(
                    run_one, [j[0] for j in jobs], [j[1] for j in jobs], [a.time_limit] * len(jobs)
                )
            )
    text = table(rows, a.seeds, a.time_limit)
    print(text)
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    if a.write:
        doc = ROOT / "docs" / "benchmarks.md"
        head = (
            f"## Designer on the paper's pairs — `bench/design_bench.py` ({date.today()})\n\n"
            f"{a.seeds} seeds per pair, {a.time_limit:.0f} s time limit each, {a.jobs} jobs on "
            f"{platform.machine()} (2 cores). 'valid' counts puzzles accepted by both checkers.\n\n"
        )
        reach = [100 * r["deepest"] / (r["pieces"] - 1) for r in rows]
        best = {}
        for r, x in zip(rows, reach):
            best[r["pair"]] = max(best.get(r["pair"], 0), x)
        section = (
            head
            + text
            + "\n\n"
            + TARGETS.format(
                valid=sum(r["valid"] for r in rows),
                runs=len(rows),
                limit=a.time_limit,
                lo=min(best.values()),
                hi=max(best.values()),
            )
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
