"""Benchmark: the assembly manual of a 25-piece, two-form puzzle (target <= 60 s).

Until the solver lands the puzzle is procedural (dissect.manual.procedural.peeled: a
box peeled into 25 slab pieces with a valid disassembly order, the second form
the box rotated; not interlocking). Pass a puzzle.json to time a real one.

Usage: python bench/manual_bench.py [PUZZLE.json] [--size 12] [--repeat 3] [--gif]
Prints the timings and a markdown row for docs/benchmarks.md.
"""

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from dissect.core.puzzle import load
from dissect.manual import write_manual
from dissect.manual.procedural import peeled


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("puzzle", nargs="?", help="puzzle.json to time (default: procedural 25 pieces)")
    ap.add_argument("--size", type=int, default=12, help="side of the procedural box in voxels")
    ap.add_argument("--pieces", type=int, default=25)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--gif", action="store_true", help="also time the reconfiguration GIF")
    a = ap.parse_args()
    if a.puzzle:
        puzzle, what = load(a.puzzle), Path(a.puzzle).name
    else:
        puzzle = peeled(a.pieces, size=(a.size,) * 3, forms=2, seed=0)
        what = f"procedural, {a.size}^3 voxels"
    n = len(puzzle.pieces)
    times, res = [], None
    for _ in range(a.repeat):
        with tempfile.TemporaryDirectory() as d:
            t = time.perf_counter()
            res = write_manual(puzzle, Path(d) / "manual", gif=a.gif)
            times.append(time.perf_counter() - t)
            size_mb = (
                sum(f.stat().st_size for f in (Path(d) / "manual").rglob("*") if f.is_file()) / 1e6
            )
    med = float(np.median(times))
    print(
        f"{n} pieces, {len(puzzle.forms)} forms ({what}): {res['pages']} pages, {len(res['steps'])} steps, "
        f"{size_mb:.1f} MB; median {med:.1f} s of {a.repeat} (min {min(times):.1f} s) "
        f"on {platform.processor() or platform.machine()}"
    )
    print(
        f"| manual{' + gif' if a.gif else ''} | {n} pieces, {len(puzzle.forms)} forms, {what}, "
        f"{res['pages']} pages | {med:.1f} s | <= 60 s | {'met' if med <= 60 else 'missed'} |"
    )


if __name__ == "__main__":
    main()
