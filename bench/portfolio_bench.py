"""Seed portfolios: wall time to the first valid puzzle with 1 and 2 jobs
(dissect.solver.design.portfolio, local processes), and what 8 / 64 workers
would give. The design method is the default (plan) unless --method paper.

Repetition i uses seed 2i with one job and seeds 2i, 2i+1 with two (rule
"first"). The estimate for k workers takes the one-job runs as draws of the
per-seed time to success T (a run that ends without a puzzle counts as T =
infinity): the portfolio of k seeds ends at min(T_1..T_k), so
P(no puzzle within the limit) = (1 - p)^k and the expected time to the first
puzzle, given one, is the mean of the minimum of k draws from the measured
times (exact over the empirical distribution). It leaves out the step
rule's wait and the start-up of k processes, and 5 draws give a rough p.
The "first rule" column takes instead, of the k draws, the time of the one
with the fewest search steps (the seed the deterministic rule keeps; with a
core per seed, the others pass its step count at about the time it ends).

--from FILE prints the tables of rows saved earlier with --json (several
files: their rows together).

Usage: python bench/portfolio_bench.py [--reps 5] [--pairs demo,lblock-box,sofa-chair]
       [--method plan|paper] [--json FILE] [--from FILE ...]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT.parent / "shared" / "meshes"
EX = ROOT / "examples"

# name: (mesh a, up a, mesh b, up b, resolution, pieces, time limit s)
PAIRS = {
    "demo": (EX / "sofa.obj", "y", EX / "bottle.obj", "y", 10, 5, 120.0),  # the Makefile's demo
    "lblock-box": (EX / "lblock.stl", "z", EX / "box.stl", "z", 8, 4, 60.0),
    "sofa-chair": (
        MESHES / "sofa.obj",
        "y",
        MESHES / "chair.obj",
        "y",
        20,
        16,
        300.0,
    ),  # the paper's Table 1
}


def estimate(times: list[float], k: int) -> tuple[float, float | None]:
    """(P(a puzzle), E[time to the first | a puzzle]) for k seeds drawn from `times` (inf: none)."""
    n = len(times)
    ok = sorted(t for t in times if t != float("inf"))
    p_none = ((n - len(ok)) / n) ** k
    if not ok:
        return 0.0, None
    # P(min > t) = (share of draws > t)^k; E[min | min < inf] over the sorted finite times
    e, prev = 0.0, 1.0
    for i, t in enumerate(ok):
        surv = ((n - i - 1) / n) ** k  # P(min > t) after the i+1 smallest
        e += t * (prev - surv)
        prev = surv
    return 1 - p_none, e / (1 - p_none)


def estimate_first_rule(draws: list[tuple[int, float]], k: int) -> float | None:
    """E[time of the draw with the fewest steps | a puzzle] over k draws from
    `draws` [(steps, seconds)] of the seeds that gave a puzzle (inf: none)."""
    n = len(draws)
    ok = sorted(d for d in draws if d[1] != float("inf"))
    if not ok:
        return None
    e, prev = 0.0, 1.0
    for i, (_, t) in enumerate(ok):
        surv = ((n - i - 1) / n) ** k
        e += t * (prev - surv)
        prev = surv
    return e / (1 - ((n - len(ok)) / n) ** k)


def main():
    sys.path.insert(0, str(ROOT))
    from dissect.solver.design.params import Params
    from dissect.solver.design.portfolio import PortfolioParams, design_portfolio
    from dissect.solver.voxelize import voxelize_pair

    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--pairs", default=",".join(PAIRS))
    ap.add_argument("--method", choices=("plan", "paper"), default="plan")
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--from", dest="saved", nargs="+", metavar="FILE", help="tables of saved rows")
    a = ap.parse_args()
    rows = []
    if a.saved:
        rows = [r for f in a.saved for r in json.loads(Path(f).read_text())]
        a.pairs = ",".join(dict.fromkeys(r["pair"] for r in rows))
    for name in a.pairs.split(",") if not a.saved else []:
        fa, ua, fb, ub, res, m, limit = PAIRS[name]
        A, B, _ = voxelize_pair(fa, fb, res, up_a=ua, up_b=ub)
        for jobs in (1, 2):
            for i in range(a.reps):
                t = time.perf_counter()
                r = design_portfolio(
                    A,
                    B,
                    Params.default(pieces=m, seed=2 * i, time_limit_s=limit, method=a.method),
                    PortfolioParams(jobs=jobs, rule="first"),
                    quiet=True,
                )
                wall = time.perf_counter() - t
                pf = r.report["portfolio"]
                row = {
                    "pair": name,
                    "method": a.method,
                    "jobs": jobs,
                    "rep": i,
                    "seeds": pf["seeds"],
                    "valid": r.puzzle is not None,
                    "winner": pf["winner"],
                    "wall_s": round(wall, 2),
                    "limit_s": limit,
                    "deepest": max(o.get("depth") or 0 for o in pf["outcomes"]),
                    "winner_steps": next(
                        (o["steps"] for o in pf["outcomes"] if o["seed"] == pf["winner"]), None
                    ),
                    "deleted_boundary": next(
                        (
                            o["deleted_boundary"]
                            for o in pf["outcomes"]
                            if o["seed"] == pf["winner"]
                        ),
                        None,
                    ),
                    "pieces": m,
                    "outcomes": pf["outcomes"],
                }
                rows.append(row)
                print(json.dumps({k: v for k, v in row.items() if k != "outcomes"}), flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    print(
        "\n| pair | jobs | valid / reps | wall s to first valid (each rep) | median | deepest piece |"
    )
    print("|---|---:|---:|---|---:|---:|")
    for name in a.pairs.split(","):
        for jobs in (1, 2):
            rs = [r for r in rows if r["pair"] == name and r["jobs"] == jobs]
            ok = sorted(r["wall_s"] for r in rs if r["valid"])
            each = ", ".join(
                f"{r['wall_s']:.1f}" if r["valid"] else f"none ({r['wall_s']:.0f})" for r in rs
            )
            med = (
                f"{ok[len(ok) // 2]:.1f}"
                if len(ok) == len(rs)
                else (f"> {rs[0]['limit_s']:.0f}" if not ok else "-")
            )
            print(
                f"| {name} | {jobs} | {len(ok)} / {len(rs)} | {each} | {med} | "
                f"{max(r['deepest'] for r in rs)} of {rs[0]['pieces']} |"
            )
    print(
        "\n| pair | per-seed P(valid) | k | P(a puzzle) | E[s to first], fastest seed "
        "| E[s], first rule (fewest steps) |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for name in a.pairs.split(","):
        one = [r for r in rows if r["pair"] == name and r["jobs"] == 1]
        times = [r["wall_s"] if r["valid"] else float("inf") for r in one]
        draws = [(r["winner_steps"], r["wall_s"]) if r["valid"] else (0, float("inf")) for r in one]
        for k in (1, 8, 64):
            p, e = estimate(times, k)
            f = estimate_first_rule(draws, k)
            print(
                f"| {name} | {sum(t != float('inf') for t in times)}/{len(times)} | {k} | {p:.3f} | "
                f"{'%.1f' % e if e is not None else '-'} | {'%.1f' % f if f is not None else '-'} |"
            )


if __name__ == "__main__":
    main()
