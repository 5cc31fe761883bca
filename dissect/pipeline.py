"""`dissect build`: two meshes -> designed, verified, fabricated, simulated
and documented puzzle, in one directory.

Stages run in order - design, verify, count, fab, sim, manual - and the run stops at
the first one that fails, with one line naming the stage and what to change.
The whole build is written into a folder beside DIR and swapped in for DIR
at the end (dissect.core.io.replaced_dir): DIR holds the earlier build or
this one, never a mix. When a stage after the design fails, the stages
before it are swapped in (this run's puzzle with no fab/sim/manual of an
earlier one); when the design finds no puzzle, DIR keeps the earlier build
and only DIR/partial/ is replaced; Ctrl-C or an unexpected error leaves DIR
as it was.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING

from dissect.core.errors import DissectError, InputError
from dissect.core.progress import Progress, ProgressBar
from dissect.core.specs import check, like
from dissect.fab.fabparams import FabParams
from dissect.sim.simparams import SimParams
from dissect.solver.countparams import CountParams
from dissect.solver.design.params import Params, ShapeParams, check_up_more

if TYPE_CHECKING:  # the portfolio loads the designer; BuildParams stays light (the CLI reads it)
    from dissect.core.puzzle import Puzzle
    from dissect.solver.design.portfolio import PortfolioParams

STAGES = ("design", "verify", "count", "fab", "sim", "manual")


class StageFailure(DissectError):
    """A stage failed; exit_code is the stage's (2 bad input, 1 failure)."""

    def __init__(self, stage: str, message: str, exit_code: int, result=None):
        super().__init__(f"{stage}: {message}")
        self.exit_code = exit_code
        self.stage = stage
        self.result = result  # the BuildResult so far (what the earlier stages gave)


@dataclass(frozen=True)
class BuildParams:
    """What `build` makes: the design's parameters and inputs (section 3's
    resolution and up axes), and the print job's (printer profile, voxel
    edge, clearance; None: the profile's), whether the manual animates
    the reconfiguration, the design's seed portfolio (design.portfolio: more
    than one job runs seeds in parallel) and the simulator's parameters
    (dissect.sim.simparams.SimParams; None: its defaults, with the printer
    profile's measured `fit_pressure_kpa` when it has one) and how long the
    count of each form's assemblies may search (dissect.solver.count)."""

    design: Params
    printer: str
    resolution: int = like(ShapeParams, "resolution")
    up_a: str = like(ShapeParams, "up_a")
    up_b: str = like(ShapeParams, "up_b")
    up_more: tuple[str, ...] = ()  # ShapeParams': the up axes of a third, fourth ... mesh
    voxel_size_mm: float = like(ShapeParams, "voxel_size_mm")
    clearance_mm: float | None = like(FabParams, "clearance_mm")
    tile_thickness_mm: float | None = like(FabParams, "tile_thickness_mm")  # planar inputs only
    gif: bool = False
    portfolio: PortfolioParams = field(default_factory=lambda: _one_seed())
    sim: SimParams | None = None
    count: CountParams = field(default_factory=CountParams)

    def __post_init__(self):
        check(self)
        check_up_more(self.up_more)


def _one_seed() -> PortfolioParams:
    """The default portfolio: one seed, in this process."""
    from dissect.solver.design.portfolio import PortfolioParams

    return PortfolioParams()


@dataclass
class BuildResult:
    seconds: dict = field(default_factory=dict)
    puzzle: Puzzle | None = None
    report: dict | None = None
    count: dict | None = None
    manifest: dict | None = None
    sim: dict | None = None
    manual: dict | None = None


def _bar(stage: str, quiet: bool, watch=None) -> tuple[ProgressBar, Progress]:
    """The stage's progress bar and the Progress callback that draws it (and tells `watch`)."""
    n = STAGES.index(stage) + 1
    bar = ProgressBar(f"[{n}/{len(STAGES)} {stage}]", quiet=quiet)
    if watch is None:
        return bar, bar
    watch(stage, 0, 0, "")

    def cb(done, total, note=""):
        bar(done, total, note)
        watch(stage, done, total, note)

    return bar, cb


def build(
    mesh_a,
    mesh_b,
    params: BuildParams,
    out_dir,
    *,
    quiet: bool = False,
    voxelized=None,
    watch=None,
    more_meshes=(),
) -> BuildResult:
    """Run the five stages on two meshes into `out_dir`; raises StageFailure
    naming the first stage that failed (the outputs of the stages before it
    replace `out_dir`, see the module doc; its `result` is the BuildResult so
    far). voxelized: the meshes' voxel models when the caller has them
    (dissect.batch on a cluster); watch(stage, done, total, note): the progress
    of each stage (dissect.batch). more_meshes: a third, fourth ... shape (the
    planned design; every stage handles any number of forms)."""
    import os

    from dissect.core.io import replaced_dir
    from dissect.fab.profiles import load as load_printer

    out = Path(out_dir)
    bp = params
    prof = load_printer(bp.printer)  # an unknown printer fails now, not after the design
    c = prof.default_clearance_mm if bp.clearance_mm is None else bp.clearance_mm
    if not 0 <= c < bp.voxel_size_mm / 2:  # fab's rule, checked before the design runs
        what = (
            f"`clearance_mm` ({c:g} mm)"
            if bp.clearance_mm is not None
            else f"the clearance ({c:g} mm, the default of printer {prof.key})"
        )
        raise InputError(
            f"{what} must be below half a voxel: `voxel_size_mm` is {bp.voxel_size_mm:g} mm"
        )
    if bp.tile_thickness_mm is not None:  # fab's rules, checked before the design runs
        from dissect.solver.planar_input import is_planar_input

        t = bp.tile_thickness_mm
        if not is_planar_input(mesh_a):
            raise InputError(
                f"`tile_thickness_mm` ({t:g} mm) is for planar puzzles (2D inputs); "
                f"{mesh_a} is a mesh"
            )
        from dissect.fab.fabparams import settle

        fp = FabParams(
            voxel_size_mm=bp.voxel_size_mm, clearance_mm=bp.clearance_mm, tile_thickness_mm=t
        )
        settle(fp, bp.voxel_size_mm, prof, planar=True)  # the clearance and labels in the tile
    if bp.sim is None and prof.fit_pressure_kpa is not None:
        # the printer's measured fit (docs/fab.md, "Calibrating the fit") for the sim
        bp = replace(bp, sim=SimParams(fit_pressure_kpa=float(prof.fit_pressure_kpa)))
    res = BuildResult()
    failure = None
    with replaced_dir(out) as tmp:
        try:
            _stages(res, tmp, out, (mesh_a, mesh_b, *more_meshes), bp, quiet, voxelized, watch)
        except StageFailure as exc:
            if res.puzzle is None:
                # no new puzzle: the earlier build stays whole, only its partial/ is replaced
                if (tmp / "partial").is_dir():
                    with replaced_dir(out / "partial") as part:
                        os.rmdir(part)
                        os.rename(tmp / "partial", part)
                raise
            failure = exc  # keep what the stages before the failing one wrote
    if failure is not None:
        raise failure
    return res


def _stages(
    res: BuildResult,
    out: Path,
    shown: Path,
    meshes,
    bp: BuildParams,
    quiet,
    voxelized,
    watch,
):
    """Run the stages into the folder `out` (named `shown` in messages)."""
    from dissect.core import steadiness
    from dissect.core.io import replaced_dir, write_json_atomic
    from dissect.core.verify import verify
    from dissect.fab import fabricate
    from dissect.manual import write_manual
    from dissect.sim import simulate
    from dissect.solver.count import count_puzzle
    from dissect.solver.design import design

    dp = bp.design

    def timed(stage, fn):
        t = time.perf_counter()
        try:
            value = fn()
        except DissectError as exc:
            res.seconds[stage] = time.perf_counter() - t
            msg = str(exc)
            raise StageFailure(stage, msg, exc.exit_code, res) from None
        res.seconds[stage] = time.perf_counter() - t
        return value

    bar, cb = _bar("design", quiet, watch)
    many = bp.portfolio.many  # a portfolio shows one line per seed
    d = timed(
        "design",
        lambda: design(
            meshes[0],
            meshes[1],
            dp,
            **{f.name: getattr(bp, f.name) for f in fields(ShapeParams)},
            out_dir=out,
            quiet=quiet or not many,
            progress=cb,
            portfolio=bp.portfolio,
            voxelized=voxelized,
            more_meshes=tuple(meshes[2:]),
        ),
    )
    bar.close()
    res.report = d.report
    if d.puzzle is None:
        raise StageFailure(
            "design",
            f"no puzzle ({d.failure}); try more `pieces`, a higher "
            "`resolution`, another `seed` or a longer `time_limit_s`"
            + (f" (partial result in {shown}/partial/)" if d.partial is not None else ""),
            1,
            res,
        )
    res.puzzle = d.puzzle

    rep = timed("verify", lambda: verify(d.puzzle))
    if not rep["valid"]:
        raise StageFailure("verify", "the designed puzzle is invalid: " + rep["reasons"][0], 1, res)

    # how many ways each form goes together (report.json's `count`, the
    # summary and the manual's cover); a search stopped by its time limit
    # gives a lower bound and the build goes on
    bar, cb = _bar("count", quiet, watch)
    res.count = timed("count", lambda: count_puzzle(d.puzzle, bp.count, progress=cb))
    bar.close()
    if res.report is not None:
        res.report["count"] = res.count
        write_json_atomic(out / "report.json", res.report)

    bar, cb = _bar("fab", quiet, watch)
    res.manifest = timed(
        "fab",
        lambda: fabricate(
            d.puzzle,
            bp.printer,
            out / "fab",
            FabParams(
                voxel_size_mm=bp.voxel_size_mm,
                clearance_mm=bp.clearance_mm,
                tile_thickness_mm=bp.tile_thickness_mm,
            ),
            progress=cb,
        ),
    )
    bar.close()

    bar, cb = _bar("sim", quiet, watch)

    def run_sim():
        with replaced_dir(out / "sim") as tmp:
            # the seed that made the puzzle (the winner of a portfolio)
            report = simulate(
                d.puzzle,
                params=bp.sim,
                seed=d.puzzle.meta.get("seed", dp.seed),
                progress=cb,
                out_dir=tmp,
            )
        write_json_atomic(out / "sim.json", report)
        return report

    res.sim = timed("sim", run_sim)
    bar.close()
    if res.report is not None:  # report.json says what the sim measured
        res.report["steadiness"] = steadiness.summary(res.sim)
        write_json_atomic(out / "report.json", res.report)
    if not res.sim["steady"]:
        bad = [f for f in res.sim["forms"] if not f["steady"]]
        what = "; ".join(f"{f['name']}: {(f.get('failures') or ['not steady'])[0]}" for f in bad)
        raise StageFailure(
            "sim",
            f"not steady ({what}); the puzzle is generalized interlocking but the "
            "fit may be too loose: see docs/sim.md, or design again with another `seed`"
            + (
                " or with `method` paper (the planned design's puzzles are often not steady "
                "yet: docs/solver.md)"
                if bp.design.method == "plan"
                else ""
            ),
            1,
            res,
        )

    bar, cb = _bar("manual", quiet, watch)
    res.manual = timed(
        "manual",
        lambda: write_manual(
            d.puzzle,
            out / "manual",
            fab_dir=out / "fab",
            sim_report=res.sim,
            count=res.count,
            gif=bp.gif,
            progress=cb,
        ),
    )
    bar.close()
