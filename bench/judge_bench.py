"""Benchmark: do the two steadiness checks of `dissect sim` agree?

Runs `simulate` (both checks: the engine's shakes and drops, and the static
equilibrium check of the same loads) on the controls (nested cups steady;
slabs, 2x2x2 blocks, the corner cups, cups at friction 0 and at fit pressure
0 unsteady), tests/data and every puzzle.json found under the folders given
(the `make demo` output's parent, the kept puzzles of `bench/design_bench.py
--keep`), and tabulates per form both verdicts, where they disagree and why
(the tests each check fails), the CPU seconds of each check, and a still test
(2 s held still and on a still table) beside the static check's verdict on
gravity alone: a form in equilibrium must not move more than 0.05 voxel.

Usage: python bench/judge_bench.py [DIR ...] [--drops 8] [--json FILE] [--jobs 2]
Prints a markdown table (for docs/sim.md, "Agreement of the two checks").
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def controls():
    """(label, puzzle, SimParams overrides, expected verdict) of the controls."""
    sys.path.insert(0, str(ROOT))
    from dissect.core import samples

    g = samples.nested_cups_grid().copy()
    top, side = g[1:, :, 5], g[1:, 5, :]
    top[top == 3] = 2
    side[side == 3] = 2
    corner = samples.make_puzzle(g, samples.greedy_order(g), "corner")
    cups = samples.nested_cups()
    return [
        ("nested cups", cups, {}, True),
        ("nested cups, friction 0", cups, {"friction": 0.0}, False),
        ("nested cups, fit pressure 0", cups, {"fit_pressure_kpa": 0.0}, False),
        ("3 slabs", samples.make_puzzle(samples.slabs_grid(3), name="slabs"), {}, False),
        ("2x2x2 blocks", samples.make_puzzle(samples.blocks_grid(), name="blocks"), {}, False),
        ("corner cups", corner, {}, False),
    ]


def _one(args):
    label, path_or_puzzle, overrides, drops, dt = args
    sys.path.insert(0, str(ROOT))
    from dissect.core.puzzle import load
    from dissect.core.statics import Material, StaticCheck
    from dissect.sim import scenarios
    from dissect.sim.model import build_form
    from dissect.sim.simparams import SimParams
    from dissect.sim.simulation import simulate
    from dissect.sim.verdict import relative_motion

    puz = load(path_or_puzzle) if isinstance(path_or_puzzle, (str, Path)) else path_or_puzzle
    p = SimParams(drops=drops, time_step_s=dt).but(**overrides)
    still = p.but(shake_amplitude_mm=0.0, settle_s=0.0)
    rows = []
    for k, f in enumerate(puz.forms):
        # still: held still / on a still table for 2 s, beside the static verdict on gravity alone
        model = build_form(puz, k, still)
        sc = StaticCheck(
            f.labels, Material(p.friction, p.fit_pressure_kpa, p.density_g_cm3, model.voxel_mm)
        )
        vox = {b.pid: b.voxels for b in model.bodies}
        still_rows = {}
        for kind, support in (("shake-held", "hand"), ("shake-table", "table")):
            out = scenarios.run(model, scenarios.TestSpec(kind + "-x", kind, axis="x"))
            mot = relative_motion(vox, out.poses, model.voxel_mm)
            still_rows[kind] = {
                "static_holds_gravity": sc.capacity(support, (0, 0, -1)) >= 1.0,
                "moved_voxels": round(max(m["displacement_voxels"] for m in mot.values()), 4),
            }
        t0 = time.process_time()
        dyn = simulate(puz, params=p, forms=[f.name], checks=("dynamic",))["forms"][0]
        t1 = time.process_time()
        st = simulate(puz, params=p, forms=[f.name], checks=("static",))["forms"][0]
        t2 = time.process_time()
        rows.append(
            {
                "puzzle": label,
                "form": f.name,
                "pieces": dyn["pieces"],
                "dynamic": dyn["dynamic_steady"],
                "static": st["static_steady"],
                "families": {
                    fam: [
                        sum(t["pass"] for t in dyn["tests"] if t["test"].startswith(fam)),
                        sum(1 for t in dyn["tests"] if t["test"].startswith(fam)),
                        max(
                            [
                                t["max_displacement_voxels"]
                                for t in dyn["tests"]
                                if t["test"].startswith(fam)
                            ]
                            or [0]
                        ),
                    ]
                    for fam in ("shake", "drop-soft", "drop-hard")
                },
                "dynamic_fails": [
                    t["test"]
                    for t in dyn["tests"]
                    if not t["pass"] and not t["test"].startswith("drop-hard")
                ],
                "static_fails": [t["test"] for t in st["static"]["tests"] if not t["pass"]],
                "hand_g": st["static"]["hand_g"],
                "landing_g": st["static"]["landing_g"],
                "weakest_fit_g": (dyn.get("hold") or {}).get("g"),
                "still": still_rows,
                "dynamic_cpu_s": round(t1 - t0, 1),
                "static_cpu_s": round(t2 - t1, 2),
            }
        )
    return rows


def jobs(dirs, drops, dt, only_dirs=False):
    out = []
    if not only_dirs:
        out = [(label, puz, ov, drops, dt) for label, puz, ov, _ in controls()]
        for p in sorted((ROOT / "tests" / "data").glob("*.json")):
            out.append((f"tests/data/{p.stem}", str(p), {}, drops, dt))
    for d in dirs:
        for p in sorted(Path(d).glob("*/puzzle.json")):
            out.append((p.parent.name, str(p), {}, drops, dt))
    return [j for j in out if not isinstance(j[1], str) or Path(j[1]).exists()]


def _yn(v):
    return {True: "steady", False: "not", None: "-"}[v]


def table(rows) -> str:
    lines = [
        "| puzzle | form | pieces | dynamic | static | agree | dynamic fails | static fails | static CPU |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['puzzle']} | {r['form']} | {r['pieces']} | {_yn(r['dynamic'])} | {_yn(r['static'])} | "
            f"{'yes' if r['dynamic'] == r['static'] else '**no**'} | {', '.join(r['dynamic_fails'][:4]) or '-'} | "
            f"{', '.join(r['static_fails'][:4]) or '-'} | {r['static_cpu_s']:.2f} s |"
        )
    agree = sum(r["dynamic"] == r["static"] for r in rows)
    lines.append("")
    lines.append(f"Agreement: {agree} of {len(rows)} forms.")
    lines.append("")
    lines.append("Still tests (2 s, held still / on a still table), where the static check finds")
    lines.append("gravity balanced: largest displacement (voxels).")
    lines.append("")
    lines.append("| puzzle | form | pieces | held | table |")
    lines.append("|---|---|---|---|---|")
    worst = 0.0
    for r in rows:
        cells = []
        for kind in ("shake-held", "shake-table"):
            s = r["still"][kind]
            if s["static_holds_gravity"]:
                worst = max(worst, s["moved_voxels"])
                cells.append(f"{s['moved_voxels']:.4f}")
            else:
                cells.append(f"(not in equilibrium: {s['moved_voxels']:.2f})")
        lines.append(f"| {r['puzzle']} | {r['form']} | {r['pieces']} | {cells[0]} | {cells[1]} |")
    lines.append("")
    lines.append(f"Largest displacement of a form in equilibrium: {worst:.4f} voxel (limit 0.05).")
    return "\n".join(lines)


def verdicts(rows) -> str:
    """The simulation's verdicts per form: tests passed per family (largest displacement)."""
    lines = [
        "| puzzle | form | shake | blanket | hard floor | dynamic | CPU |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        c = [
            f"{a}/{n} ({m:.2f})"
            for a, n, m in (r["families"][f] for f in ("shake", "drop-soft", "drop-hard"))
        ]
        lines.append(
            f"| {r['puzzle']} | {r['form']} | {c[0]} | {c[1]} | {c[2]} | {_yn(r['dynamic'])} | {r['dynamic_cpu_s']:.0f} s |"
        )
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="*", help="folders holding */puzzle.json (design_bench --keep)")
    ap.add_argument("--drops", type=int, default=8)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", metavar="FILE", help="write the rows")
    ap.add_argument("--time-step", type=float, default=0.001, help="engine time step, s")
    ap.add_argument(
        "--only-dirs",
        action="store_true",
        help="only the puzzles in DIRs (no controls, tests/data)",
    )
    a = ap.parse_args()
    todo = jobs(a.dirs, a.drops, a.time_step, a.only_dirs)
    rows = []
    with ProcessPoolExecutor(a.jobs) as ex:
        for r in ex.map(_one, todo):
            rows += r
            for x in r:
                print(
                    f"{x['puzzle']} {x['form']}: dynamic {_yn(x['dynamic'])}, static {_yn(x['static'])}",
                    flush=True,
                )
            if a.json:
                Path(a.json).write_text(json.dumps(rows, indent=1))
    print(
        f"\n{date.today()}, {platform.machine()}, {os.cpu_count()} cores, {a.jobs} jobs, "
        f"{a.drops} drops per floor, time step {a.time_step * 1000:g} ms\n"
    )
    print(table(rows))
    print()
    print(verdicts(rows))


if __name__ == "__main__":
    main()
