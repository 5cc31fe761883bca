"""Benchmark `dissect fab`: a 25-piece puzzle at 10 mm voxels in <= 60 s.

    python bench/fab_bench.py [PUZZLE.json] [--printer NAME] [--repeat N] [--no-gcode]

Without a puzzle it fabricates a procedural one: a 10 x 10 x 10 cube cut into
25 irregular face-connected pieces by random growth (seed 0), in two forms
(the second is the cube turned by a proper rotation). Fab does not need the
pieces to interlock. Prints one line per run and the median, with the time
of each stage (solids and orientation, labels, checks, slicing).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def random_partition(shape=(10, 10, 10), pieces: int = 25, seed: int = 0) -> np.ndarray:
    """A box of `shape` voxels (or a boolean mask, one face-connected body) cut
    into `pieces` face-connected pieces (ids 1..pieces) by growing from random
    seeds, one random frontier voxel at a time, smallest piece first so sizes
    stay even."""
    rng = np.random.default_rng(seed)
    mask = np.ones(shape, bool) if isinstance(shape, tuple) else np.asarray(shape, bool)
    dims = mask.shape
    grid = np.where(mask, 0, -1).astype(np.int32)  # -1: not part of the body
    cells = np.argwhere(mask)
    for pid, c in enumerate(cells[rng.choice(len(cells), pieces, replace=False)], start=1):
        grid[tuple(c)] = pid
    steps = np.array([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)])
    dims_a = np.array(dims)
    while (grid == 0).any():
        sizes = np.bincount(grid[grid > 0], minlength=pieces + 1)[1:]
        grown = False
        for pid in np.argsort(sizes, kind="stable") + 1:
            own = np.argwhere(grid == pid)
            nb = (own[:, None, :] + steps[None]).reshape(-1, 3)
            nb = nb[np.all((nb >= 0) & (nb < dims_a), axis=1)]
            nb = nb[grid[tuple(nb.T)] == 0]
            if len(nb):
                grid[tuple(nb[rng.integers(len(nb))])] = pid
                grown = True
                break
        if not grown:
            raise RuntimeError("growth stalled")
    grid[grid < 0] = 0
    return grid


def default_puzzle():
    from dissect.core.samples import make_puzzle

    return make_puzzle(random_partition(), None, "cube25", forms=2, voxel_size_mm=10.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("puzzle", nargs="?", help="puzzle.json (default: the procedural 25-piece cube)")
    ap.add_argument("--printer", default="prusa-mk4")
    ap.add_argument("--voxel-size", type=float, default=10.0, help="mm (default 10)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-gcode", action="store_true", help="skip slicing")
    args = ap.parse_args(argv)

    from dissect.core.puzzle import load
    from dissect.fab import fabricate
    from dissect.fab.fabparams import FabParams

    puzzle = load(args.puzzle) if args.puzzle else default_puzzle()
    times = []
    for r in range(args.repeat):
        stages = []
        last = [time.perf_counter()]

        def progress(done, total, note):
            now = time.perf_counter()
            stages.append((note.split(":")[-1].strip(), now - last[0]))
            last[0] = now

        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            man = fabricate(
                puzzle,
                args.printer,
                Path(tmp) / "out",
                FabParams(voxel_size_mm=args.voxel_size, gcode=not args.no_gcode),
                progress=progress,
            )
            dt = time.perf_counter() - t0
        times.append(dt)
        by = {}
        for name, t in stages:
            by[name] = by.get(name, 0.0) + t
        t = man["totals"]
        print(
            f"run {r + 1}: {dt:.2f} s  pieces {t['pieces']}  plates {t['plates']}  "
            f"print time {t['print_time']}  filament {t['filament_g']} g  | "
            + ", ".join(f"{k} {v:.2f} s" for k, v in by.items())
        )
    med = statistics.median(times)
    print(
        f"median {med:.2f} s over {len(times)} runs (target <= 60 s): {'met' if med <= 60 else 'MISSED'}"
    )
    return 0 if med <= 60 else 1


if __name__ == "__main__":
    sys.exit(main())
