"""`simulate`: run the shake and drop tests on a puzzle's forms; the report.

The report is plain data (what `dissect sim --json` prints and `sim.json`
holds; schema in docs/architecture.md, "sim output"). A form is steady when
it passes the shake tests and the drops onto the soft floor (the paper's
protocol: shaken, dropped 80 cm onto a blanket); drops onto the hard floor
are reported separately as `hard_floor_steady` (`strict` makes them count).
Same puzzle, parameters and seed: the same report, byte for byte.
"""

from __future__ import annotations

from dissect.core.errors import InputError
from dissect.core.hold import hold_g, weakest_sets
from dissect.core.planar import is_planar
from dissect.core.progress import Progress
from dissect.core.puzzle import Puzzle

from . import planar as planar_tests
from . import scenarios
from .loads import static_report
from .model import build_form
from .simparams import CHECKS, TEST_FAMILIES, SimParams
from .verdict import judge, relative_motion


def _round(x: float, nd: int = 4) -> float:
    return float(round(float(x), nd))


def check_request(puzzle: Puzzle, forms, tests, checks=CHECKS) -> tuple[list[int], tuple[str, ...]]:
    """Validate the request (the forms, test families and checks; SimParams
    checks its own ranges when it is made); returns (form indices, test
    families). InputError on nonsense."""
    names = [f.name for f in puzzle.forms]
    if forms is None or forms == "all" or forms == ["all"]:
        idx = list(range(len(names)))
    else:
        wanted = [forms] if isinstance(forms, str) else list(forms)
        idx = []
        for n in wanted:
            if n not in names:
                raise InputError(f"form {n!r} is not in the puzzle (forms: {', '.join(names)})")
            idx.append(names.index(n))
    tests = tuple(tests)
    bad = [t for t in tests if t not in TEST_FAMILIES]
    if bad or not tests:
        raise InputError(
            f"`tests` must name some of {','.join(TEST_FAMILIES)}, got {','.join(tests) or 'nothing'}"
        )
    bad = [c for c in checks if c not in CHECKS]
    if bad or not checks:
        raise InputError(
            f"`checks` must name some of {','.join(CHECKS)}, got {','.join(checks) or 'nothing'}"
        )
    return idx, tests


def _test_record(spec, out, model, params) -> dict:
    mot = relative_motion(
        {b.pid: b.voxels for b in model.bodies},
        out.poses,
        model.voxel_mm,
        params.tol_voxels,
        params.tol_degrees,
    )
    j = judge(mot, params.tol_voxels, params.tol_degrees)
    rec = {
        "test": spec.name,
        "pass": j["pass"],
        "max_displacement_voxels": j["max_displacement_voxels"],
        "max_rotation_deg": j["max_rotation_deg"],
        "worst_piece": j["worst_piece"],
        "moved": j["moved"],
        "stopped": out.reason,
        "simulated_s": _round(out.stopped_s, 3),
    }
    if spec.rotation is not None:
        rec["orientation"] = [[_round(v, 6) for v in row] for row in spec.rotation.tolist()]
    return rec


def failure_line(rec: dict) -> str:
    pieces = ", ".join(str(m["piece"]) for m in rec["moved"])
    worst = max(rec["moved"], key=lambda m: (m["displacement_voxels"], m["rotation_deg"]))
    why = {"broken": ", came apart"}.get(rec["stopped"], "")
    return (
        f"{rec['test']}: piece{'s' if len(rec['moved']) > 1 else ''} {pieces} moved "
        f"(piece {worst['piece']}: {worst['displacement_voxels']:.2f} voxel, "
        f"{worst['rotation_deg']:.1f} deg){why}"
    )


def simulate(
    puzzle: Puzzle,
    *,
    params: SimParams | None = None,
    forms=None,
    tests=("shake", "drop"),
    voxel_size_mm=None,
    seed=0,
    strict: bool = False,
    checks=CHECKS,
    progress: Progress | None = None,
    out_dir=None,
    render: bool = True,
) -> dict:
    """Run the tests on the chosen forms of `puzzle` (a dissect.core.puzzle.Puzzle)
    and return the report (a dict, see docs/architecture.md "sim output").

    params: the model and the tests (SimParams: friction, fit pressure, drop
    height, number of drops, ...; None: the defaults). forms: None/"all", a
    form name or a list of names. tests: families "shake" (held by the
    largest piece and on a table, along x, y, z) and "drop" (onto a soft and
    a hard floor, `params.drops` orientations from `seed`). voxel_size_mm
    overrides the puzzle's. strict: hard-floor drops count toward steady.
    checks: "dynamic" (the engine's tests) and/or "static" (the static
    equilibrium check of the same loads, dissect.core.statics); a form is
    steady when every check that ran finds it steady.
    progress(done, total, note) is called after each test. out_dir: also
    write sim.json and pictures of the worst test there (the caller stages
    the directory)."""
    params = params or SimParams()
    if voxel_size_mm is not None and not (float(voxel_size_mm) > 0):
        raise InputError(f"voxel size must be a positive number of mm, got {voxel_size_mm}")
    checks = tuple(checks)
    idx, tests = check_request(puzzle, forms, tests, checks)
    dynamic = "dynamic" in checks
    planar = is_planar(puzzle)  # on a table, shaken in the plane and tilted (sim/planar.py)
    if planar:
        specs = planar_tests.test_specs(tests) if dynamic else []
    else:
        specs = scenarios.test_specs(tests, params.drops, int(seed)) if dynamic else []
    total = len(idx) * (len(specs) + ("static" in checks))
    done = 0
    report_forms = []
    worst = None  # (displacement, form index, spec, model, record)
    for k in idx:
        model = build_form(puzzle, k, params, voxel_size_mm)
        fit = model.fit_summary()
        records = []
        for spec in specs:
            out = scenarios.run(model, spec)
            rec = _test_record(spec, out, model, params)
            records.append(rec)
            if worst is None or rec["max_displacement_voxels"] > worst[0]:
                worst = (rec["max_displacement_voxels"], k, spec, model, rec)
            done += 1
            if progress:
                progress(done, total, f"{model.name} {spec.name}")
        main = [r for r in records if not r["test"].startswith("drop-hard")]
        hard = [r for r in records if r["test"].startswith("drop-hard")]
        dyn_steady = None
        if dynamic:
            dyn_steady = all(r["pass"] for r in main) and (
                not strict or all(r["pass"] for r in hard)
            )
        static = None
        if "static" in checks:
            static = (planar_tests.static_report if planar else static_report)(model, tests)
            done += 1
            if progress:
                progress(done, total, f"{model.name} static check")
        verdicts = [v for v in (dyn_steady, static and static["steady"]) if v is not None]
        fr = {
            "name": model.name,
            "steady": all(verdicts),
            "dynamic_steady": dyn_steady,
            "static_steady": static["steady"] if static else None,
            "hard_floor_steady": all(r["pass"] for r in hard) if hard else None,
            "pieces": len(model.bodies),
            "held_piece": model.largest(),
            "mass_g": _round(model.total_mass * 1000, 2),
            "fit": {
                "face_groups": fit["face_groups"],
                "clamped_groups": fit["clamped_groups"],
                "clamped_area_faces": _round(fit["clamped_area_faces"], 2),
            },
            "hold": hold_report(model.labels, model.voxel_mm, params, planar),
            "failures": [failure_line(r) for r in records if not r["pass"]]
            + (
                [static_failure_line(t) for t in static["tests"] if not t["pass"]] if static else []
            ),
            "tests": records,
        }
        if static:
            fr["static"] = static
        report_forms.append(fr)
    hard_flags = [
        f["hard_floor_steady"] for f in report_forms if f["hard_floor_steady"] is not None
    ]
    report = {
        "steady": all(f["steady"] for f in report_forms),
        "checks": list(checks),
        "hard_floor_steady": all(hard_flags) if hard_flags else None,
        "strict": bool(strict),
        "forms": report_forms,
        "parameters": _parameters(params, puzzle, voxel_size_mm, seed, tests),
    }
    if planar:
        report["motion"] = "planar"
        report["parameters"]["tilt_deg"] = planar_tests.TILT_DEG
    if out_dir is not None:
        from pathlib import Path

        from dissect.core.io import write_json_atomic

        out_dir = Path(out_dir)
        if render and worst is not None:
            from .frames import write_worst

            rec = worst[4]
            caption = (
                failure_line(rec) if not rec["pass"] else f"{rec['test']}: every piece in place"
            )
            report["pictures"] = write_worst(out_dir, worst[3], worst[2], caption)
        write_json_atomic(out_dir / "sim.json", report)
    return report


def static_failure_line(t: dict) -> str:
    where = {"hand": "in the hand", "table": "on the table"}.get(
        t["support"], f"landing on its {t['support']} side"
    )
    if t["support"] in ("hand", "table"):
        need = f"a load of {t['load_size_g']:.2f} g"
    else:  # a landing: the capacity that keeps a piece's slide within the tolerance
        need = f"a landing that needs {t['load_size_g']:.2f} g to slide less than the tolerance"
    return (
        f"static {t['test']}: {where}, contact forces balance {t['capacity_g']:.2f} g along {need}"
    )


def hold_report(labels, voxel_mm: float, params: SimParams, planar: bool = False) -> dict | None:
    """The weakest movable set of a form's label grid and what its snug fit
    holds it with (dissect.core.hold; the held piece is the largest, by the rule
    of FormModel.largest and the shake test). None when no set of pieces can
    slide without the held piece. `planar`: sets sliding in the plane only (the
    tiles lie on the table)."""
    ws = [w for w in weakest_sets(labels) if not planar or w.direction[1] in "xy"]
    if not ws:
        return None
    w = ws[0]
    g = hold_g(
        w.faces_per_voxel,
        voxel_mm,
        params.friction,
        params.fit_pressure_kpa,
        params.density_g_cm3,
    )
    return {
        "g": _round(g, 2),
        "direction": w.direction,
        "pieces": list(w.pieces),
        "voxels": w.voxels,
        "clamped_faces": w.clamped_faces,
    }


def _parameters(p: SimParams, puzzle, voxel_size_mm, seed, tests) -> dict:
    d = {
        "friction": p.friction,
        "fit_pressure_kpa": p.fit_pressure_kpa,
        "density_g_cm3": p.density_g_cm3,
        "restitution": p.restitution,
        "voxel_size_mm": float(voxel_size_mm or puzzle.voxel_size_mm),
        "tests": list(tests),
        "seed": int(seed),
        "drop_height_m": p.drop_height_m,
        "drops": p.drops,
        "shake_hz": p.shake_hz,
        "shake_amplitude_mm": p.shake_amplitude_mm,
        "shake_seconds_per_axis": p.shake_seconds,
        "tolerance_voxels": p.tol_voxels,
        "tolerance_deg": p.tol_degrees,
        "time_step_s": p.time_step_s,
        "solver_iterations": p.solver_iterations,
        "blanket": {
            "stiffness_pa_per_m": p.blanket_stiffness_pa_per_m,
            "damping_pa_s_per_m": p.blanket_damping_pa_s_per_m,
            "rebound_damping_pa_s_per_m": p.blanket_rebound_damping_pa_s_per_m,
            "sheet_mass_ratio": p.blanket_sheet_mass_ratio,
            "thickness_mm": p.blanket_thickness_mm,
        },
    }
    return d
