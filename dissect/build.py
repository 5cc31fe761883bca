"""`dissect build`: two meshes -> designed, verified, fabricated, simulated
and documented puzzle, in one directory.

Stages run in order - design, verify, fab, sim, manual - and the run stops at
the first one that fails, with one line naming the stage and what to change.
The whole build is written into a folder beside DIR and swapped in for DIR
at the end (dissect.io.replaced_dir): DIR holds the earlier build or this
one, never a mix. When a stage after the design fails, the stages before it
are swapped in (this run's puzzle with no fab/sim/manual of an earlier
one); when the design finds no puzzle, DIR keeps the earlier build and only
DIR/partial/ is replaced; Ctrl-C or an unexpected error leaves DIR as it was.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from .errors import DissectError, InputError
from .progress import Progress

STAGES = ("design", "verify", "fab", "sim", "manual")


class StageFailure(DissectError):
    """A stage failed; exit_code is the stage's (2 bad input, 1 failure)."""

    def __init__(self, stage: str, message: str, exit_code: int):
        super().__init__(f"{stage}: {message}")
        self.exit_code = exit_code
        self.stage = stage


@dataclass
class BuildResult:
    seconds: dict = field(default_factory=dict)
    puzzle: object = None
    report: dict | None = None
    manifest: dict | None = None
    sim: dict | None = None
    manual: dict | None = None


def _bar(stage: str, quiet: bool) -> tuple[Progress, callable]:
    n = STAGES.index(stage) + 1
    bar = Progress(f"[{n}/{len(STAGES)} {stage}]", quiet=quiet)

    def cb(done, total, note=""):
        bar.total = total
        bar.update(done, note=note)
    return bar, cb


def build(mesh_a, mesh_b, params, resolution: int, up_a: str, up_b: str, printer: str,
          out_dir, voxel_size_mm: float = 8.0, clearance_mm: float | None = None,
          quiet: bool = False, gif: bool = False) -> BuildResult:
    import os

    from fab.profiles import load as load_printer
    from .io import replaced_dir

    out = Path(out_dir)
    prof = load_printer(printer)   # an unknown printer fails now, not after the design
    c = prof.default_clearance_mm if clearance_mm is None else clearance_mm
    if not 0 <= c < voxel_size_mm / 2:     # fab's rule, checked before the design runs
        raise InputError(f"the clearance ({c:g} mm{'' if clearance_mm is not None else ', the printer default'}) "
                         f"must be below half a voxel: the voxel size is {voxel_size_mm:g} mm")
    res = BuildResult()
    failure = None
    with replaced_dir(out) as tmp:
        try:
            _stages(res, tmp, out, mesh_a, mesh_b, params, resolution, up_a, up_b, printer,
                    voxel_size_mm, clearance_mm, quiet, gif)
        except StageFailure as exc:
            if res.puzzle is None:
                # no new puzzle: the earlier build stays whole, only its partial/ is replaced
                if (tmp / "partial").is_dir():
                    with replaced_dir(out / "partial") as part:
                        os.rmdir(part)
                        os.rename(tmp / "partial", part)
                raise
            failure = exc       # keep what the stages before the failing one wrote
    if failure is not None:
        raise failure
    return res


def _stages(res, out, shown, mesh_a, mesh_b, params, resolution, up_a, up_b, printer, voxel_size_mm,
            clearance_mm, quiet, gif) -> None:
    """Run the stages into the folder `out` (named `shown` in messages)."""
    from fab.pipeline import run_fab
    from fab.manual import write_manual
    from sim.runner import simulate
    from solver.designio import run_design
    from solver.verify import verify
    from .io import replaced_dir, write_json_atomic

    def timed(stage, fn):
        t = time.perf_counter()
        try:
            value = fn()
        except DissectError as exc:
            res.seconds[stage] = time.perf_counter() - t
            msg = str(exc)
            raise StageFailure(stage, msg, exc.exit_code) from None
        res.seconds[stage] = time.perf_counter() - t
        return value

    bar, cb = _bar("design", quiet)
    d = timed("design", lambda: run_design(mesh_a, mesh_b, params, resolution, up_a, up_b,
                                           voxel_size_mm, out, quiet=True, progress=cb))
    bar.close()
    res.report = d.report
    if d.puzzle is None:
        raise StageFailure("design", f"no puzzle ({d.failure}); try more --pieces, a higher "
                           "--resolution, another --seed or a longer --time-limit "
                           f"(partial result in {shown}/partial/)", 1)
    res.puzzle = d.puzzle

    rep = timed("verify", lambda: verify(d.puzzle))
    if not rep["valid"]:
        raise StageFailure("verify", "the designed puzzle is invalid: " + rep["reasons"][0], 1)

    bar, cb = _bar("fab", quiet)
    res.manifest = timed("fab", lambda: run_fab(d.puzzle, printer, out / "fab", voxel_size_mm=voxel_size_mm,
                                                clearance_mm=clearance_mm, progress=cb))
    bar.close()

    bar, cb = _bar("sim", quiet)

    def run_sim():
        with replaced_dir(out / "sim") as tmp:
            report = simulate(d.puzzle, seed=params.seed, progress=cb, out_dir=tmp)
        write_json_atomic(out / "sim.json", report)
        return report
    res.sim = timed("sim", run_sim)
    bar.close()
    if not res.sim["steady"]:
        bad = [f for f in res.sim["forms"] if not f["steady"]]
        what = "; ".join(f"{f['name']}: {(f.get('failures') or ['not steady'])[0]}" for f in bad)
        raise StageFailure("sim", f"not steady ({what}); the puzzle is generalized interlocking but the "
                           "fit may be too loose: see docs/sim.md, or design again with another --seed", 1)

    bar, cb = _bar("manual", quiet)
    res.manual = timed("manual", lambda: write_manual(d.puzzle, out / "manual", fab_dir=out / "fab",
                                                      sim_report=res.sim, gif=gif, progress=cb))
    bar.close()


def summary(res: BuildResult) -> str:
    """The table `dissect build` prints when it ends."""
    lines = []
    p = res.puzzle
    if p is not None:
        sizes = [pc.size for pc in p.pieces]
        lines.append(f"pieces          {len(p.pieces)} (voxels per piece {min(sizes)}..{max(sizes)}, "
                     f"voxel {p.voxel_size_mm:g} mm)")
    if res.report and "appearance" in res.report:
        lines.append("form            deleted boundary voxels   steady  shake  blanket  hard floor")
        steady = {f["name"]: f for f in (res.sim or {}).get("forms", [])}

        def passed(tests, prefix):
            sel = [t for t in tests if t["test"].startswith(prefix)]
            return f"{sum(t['pass'] for t in sel)}/{len(sel)}" if sel else "-"

        for a in res.report["appearance"]:
            af = a["after_postprocess"]
            pct = 100 * af["deleted_boundary"] / max(1, af["boundary_voxels"])
            s = steady.get(a["form"])
            st = "-"
            if s:
                st = (f"{'yes' if s['steady'] else 'NO':6s}  {passed(s['tests'], 'shake'):5s}  "
                      f"{passed(s['tests'], 'drop-soft'):7s}  {passed(s['tests'], 'drop-hard')}")
            lines.append(f"{a['form']:15s} {af['deleted_boundary']:4d} of {af['boundary_voxels']:<5d} "
                         f"({pct:4.1f} %)      {st}")
        if res.sim and not res.sim.get("strict"):
            lines.append("                (steady = every shake and blanket drop; hard-floor drops are "
                         "reported; `dissect sim --strict` requires them: docs/sim.md)")
    if res.manifest:
        plates = res.manifest.get("plates", [])
        lines.append(f"plates          {len(plates)} for {res.manifest.get('printer_name', res.manifest.get('printer'))}")
        for pl in plates:
            t = pl.get("print_time") or "no slicer"
            g = pl.get("filament_g")
            lines.append(f"  plate {pl['index']}: pieces {pl['pieces']}, print time {t}"
                         + (f", filament {g:.1f} g" if g is not None else ""))
    lines.append("seconds         " + "  ".join(f"{k} {v:.1f}" for k, v in res.seconds.items()))
    return "\n".join(lines)
