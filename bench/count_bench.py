"""Benchmark: how many ways does each form go together, by `dissect count` and by BurrTools?

For each puzzle.json given (and two references whose counts are known: the
Soma cube, 240 solutions up to rotation and mirror image, and a 2 x 2 x 2
cube from 4 dominoes, 2 up to rotation), exports the puzzle
to .xmpuzzle (`dissect export --to burrtools`), counts each form's
assemblies with dissect.solver.count (CPU and wall seconds), and, when
BurrTools' command-line solver is found (--burrtxt PATH, DISSECT_BURRTXT or
burrTxt on PATH), runs `burrTxt -d -s -o K` on the same file: its counts of
assemblies and of solutions (assemblies it can take apart), its CPU and
wall seconds, and whether the designed assembly is among those it printed
(equal up to a rotation of the form and swaps of congruent pieces); and
`burrTxt -x -o all`: how many of the puzzle's stored (designed) assemblies
BurrTools' own disassembler takes apart (it parses the stored disassemblies
but does not replay them).

Usage: python bench/count_bench.py PUZZLE.json ... [--time-limit 600] [--burrtxt PATH] [--json FILE]
Prints a markdown table (for docs/benchmarks.md, "Counting the assemblies").
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

# the 7 Soma pieces (Piet Hein), local voxels; 5 and 6 are mirror images
SOMA = {
    1: [(0, 0, 0), (1, 0, 0), (0, 1, 0)],
    2: [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0)],
    3: [(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 1, 0)],
    4: [(0, 0, 0), (1, 0, 0), (1, 1, 0), (2, 1, 0)],
    5: [(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 1)],
    6: [(0, 1, 0), (1, 1, 0), (1, 0, 0), (1, 0, 1)],
    7: [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)],
}


def soma():
    """The Soma cube as a one-form puzzle: an assembly found by the count's own formula."""
    from pysat.solvers import Solver

    from dissect.core.puzzle import from_label_grids
    from dissect.solver.count import _Formula

    pieces = {k: np.array(v) for k, v in SOMA.items()}
    filled = np.ones((3, 3, 3), bool)
    f = _Formula(filled, pieces, "soma")
    with Solver(name="cadical195", bootstrap_with=f.clauses) as s:
        assert s.solve()
        chosen = [v for v in s.get_model()[: f.n] if v > 0]
    lab = f.labels(chosen, filled.shape)
    return from_label_grids([lab], ["soma"], voxel_size_mm=20.0, disassembly=[[]])


def dominoes():
    """A 2 x 2 x 2 cube from 4 dominoes (congruent pieces): 9 tilings, 2 up to rotation."""
    from dissect.core.puzzle import from_label_grids

    lab = np.zeros((2, 2, 2), dtype=np.int32)
    lab[:, 0, 0], lab[:, 1, 0], lab[:, 0, 1], lab[:, 1, 1] = 1, 2, 3, 4
    return from_label_grids([lab], ["dominoes"], voxel_size_mm=20.0, disassembly=[[]])


def same_assembly(a: np.ndarray, b: np.ndarray, classes: dict) -> bool:
    """a and b (piece-id grids) are one assembly up to a rotation of the form
    and swaps of congruent pieces (classes: piece id -> shape key)."""
    from dissect.solver.count import form_symmetries

    filled = a > 0
    cells = np.argwhere(filled)
    va, vb = a[tuple(cells.T)], b[tuple(cells.T)]

    def parts(v):
        return sorted((classes[int(p)], tuple(np.flatnonzero(v == p))) for p in set(v.tolist()))

    want = parts(va)
    return any(parts(vb[perm]) == want for perm in form_symmetries(filled))


def run_burrtxt(exe: str, path: Path, k: int, form, ids, classes, timeout: float) -> dict:
    from dissect.fab.burrtools import burrtxt_assemblies

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    try:
        r = subprocess.run(
            [exe, "-d", "-s", "-o", str(k), str(path)],
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return {"stopped": f"no answer within {timeout:g} s"}
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    m = re.search(r"(\d+) assemblies and (\d+) solutions found with (\d+) iterations", r.stdout)
    found = burrtxt_assemblies(r.stdout, form.dims, ids)
    return {
        "assemblies": int(m.group(1)) if m else None,
        "solutions": int(m.group(2)) if m else None,
        "iterations": int(m.group(3)) if m else None,
        "printed": len(found),
        "designed_found": any(same_assembly(form.labels, lab, classes) for lab in found),
        "cpu_s": round((after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime), 3),
        "wall_s": round(wall, 3),
    }


def _label(puzzle: str) -> str:
    p = Path(puzzle)
    return p.parent.name if p.name == "puzzle.json" else (p.stem if p.suffix else puzzle)


def main(argv=None) -> int:
    from dissect.core.puzzle import load
    from dissect.fab.burrtools import xmpuzzle_bytes
    from dissect.solver.count import count_form, shape_key

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("puzzles", nargs="*", type=Path)
    ap.add_argument("--time-limit", type=float, default=600.0, help="seconds per form")
    ap.add_argument(
        "--burrtxt", default=os.environ.get("DISSECT_BURRTXT") or shutil.which("burrTxt")
    )
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    cases = [("Soma cube", soma()), ("4 dominoes", dominoes())] + [
        (str(p), load(p)) for p in args.puzzles
    ]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, puzzle in cases:
            xm = Path(tmp) / "p.xmpuzzle"
            xm.write_bytes(xmpuzzle_bytes(puzzle))
            pieces = {p.id: p.voxels for p in puzzle.pieces}
            ids = sorted(pieces)
            classes = {p.id: shape_key(p.voxels) for p in puzzle.pieces}
            taken_apart = None
            if args.burrtxt:  # BurrTools' own disassembler on the stored (designed) assemblies
                r = subprocess.run(
                    [args.burrtxt, "-x", "-o", "all", str(xm)], capture_output=True, text=True
                )
                taken_apart = r.stdout.count("level:")
            for k, form in enumerate(puzzle.forms):
                c0, t0 = time.process_time(), time.perf_counter()
                rep = count_form(form.labels, pieces, time_limit_s=args.time_limit, name=form.name)
                row = {
                    "puzzle": label,
                    "form": form.name,
                    "pieces": len(pieces),
                    "voxels": int((form.labels > 0).sum()),
                    "count": rep,
                    "count_cpu_s": round(time.process_time() - c0, 2),
                    "count_wall_s": round(time.perf_counter() - t0, 2),
                    "load_avg": round(os.getloadavg()[0], 1),
                }
                if args.burrtxt:
                    row["burrtxt"] = run_burrtxt(
                        args.burrtxt, xm, k, form, ids, classes, args.time_limit
                    )
                    row["burrtxt"]["stored_assemblies_taken_apart"] = taken_apart
                rows.append(row)
                print(json.dumps(row), file=sys.stderr, flush=True)
    doc = {
        "date": date.today().isoformat(),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}",
        "time_limit_s": args.time_limit,
        "burrtxt": args.burrtxt,
        "rows": rows,
    }
    if args.json:
        args.json.write_text(json.dumps(doc, indent=1) + "\n")
    print(
        "| puzzle | form | pieces | voxels | dissect count | CPU s | wall s "
        "| burrTxt assemblies / solutions | CPU s | designed found |"
    )
    print("|---|---|---:|---:|---|---:|---:|---|---:|---|")
    for r in rows:
        b = r.get("burrtxt") or {}
        bt = (
            f"{b['assemblies']} / {b['solutions']}"
            if "assemblies" in b
            else b.get("stopped", "not run")
        )
        print(
            f"| {_label(r['puzzle'])} | {r['form']} | {r['pieces']} "
            f"| {r['voxels']} | {r['count']['verdict']} | {r['count_cpu_s']} | {r['count_wall_s']} "
            f"| {bt} | {b.get('cpu_s', '-')} | {b.get('designed_found', '-')} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
