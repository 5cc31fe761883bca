"""Benchmark: `dissect sim` defaults (6 shakes + 8 drop orientations onto both
floors) on a 25-piece puzzle, in CPU seconds (target <= 60 s).

Until the solver produces designed puzzles, the puzzle is procedural and
steady (so that its contacts persist through every test, the expensive
case): a container with four tubes open along +x, each holding two
nested-cups modules one behind the other (1 + 8 x 3 = 25 pieces, 2925
voxels, generalized interlocking; checked with dissect.core.verify).

Usage: python bench/sim_bench.py [PUZZLE.json] [--form NAME] [--drops 8]
Prints a per-test table and a markdown row for docs/benchmarks.md.
"""

import argparse
import os
import platform
import time

from dissect.core import samples
from dissect.core.puzzle import load
from dissect.core.verify import verify
from dissect.sim.simparams import SimParams
from dissect.sim.simulation import simulate


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "puzzle", nargs="?", help="puzzle.json (default: the procedural 25-piece puzzle)"
    )
    ap.add_argument("--form", default=None, help="form name (default: the first)")
    ap.add_argument("--drops", type=int, default=8)
    a = ap.parse_args()
    if a.puzzle:
        puz = load(a.puzzle)
        what = a.puzzle
    else:
        g = samples.compartment_box_grid()
        puz = samples.make_puzzle(g, samples.greedy_order(g), "compartments")
        rep = verify(puz)
        assert rep["valid"], rep["reasons"][:3]
        what = "procedural compartment box"
    form = a.form or puz.forms[0].name
    nvox = int((puz.form(form).labels > 0).sum())
    load0 = os.getloadavg()[0]
    t0, w0 = time.process_time(), time.perf_counter()
    rep = simulate(puz, params=SimParams(drops=a.drops), forms=[form])
    cpu, wall = time.process_time() - t0, time.perf_counter() - w0
    load1 = os.getloadavg()[0]
    f = rep["forms"][0]
    for t in f["tests"]:
        print(
            f"  {t['test']:15s} {'pass' if t['pass'] else 'FAIL'} {t['max_displacement_voxels']:6.3f} voxel "
            f"{t['stopped']:8s} {t['simulated_s']:.2f} s simulated"
        )
    sim_s = sum(t["simulated_s"] for t in f["tests"])
    print(
        f"{what}: {f['pieces']} pieces, {nvox} voxels, {len(f['tests'])} tests, {sim_s:.1f} s simulated; "
        f"steady={f['steady']} hard_floor_steady={f['hard_floor_steady']}; CPU {cpu:.1f} s, wall {wall:.1f} s "
        f"(load average {load0:.1f} -> {load1:.1f}) on {platform.processor() or platform.machine()}"
    )
    print(
        f"| sim, defaults (6 shakes + {a.drops} x 2 drops) | {f['pieces']} pieces, {nvox} voxels | "
        f"{cpu:.1f} s CPU | <= 60 s | {'met' if cpu <= 60 else 'missed'} |"
    )


if __name__ == "__main__":
    main()
