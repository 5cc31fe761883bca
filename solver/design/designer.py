"""`dissect design`: two meshes (or more, with the planned design) -> a steady
dissection puzzle (sections 3-5).

voxelize (3) -> construction-tree search (5.1-5.4) -> post-process (5.5) ->
puzzle.json, checked by dissect.core.verify before it is written.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from dissect.core.errors import InputError
from dissect.core.grid import DIR_NAMES
from dissect.core.piece_shape import shape_summary
from dissect.core.progress import SearchProgress
from dissect.core.protocol import Protocol
from dissect.core.puzzle import Form, Piece, Placement, Puzzle, Step
from dissect.core.verify import verify

from . import planar_steady, planned, steadiness
from .params import Params
from .postprocess import postprocess
from .search import search
from .state import DELETED, NoSolution, State, Stats, TimeLimit, initial_state, make_inputs

MIN_PIECE_VOXELS = 4


@dataclass
class DesignResult:
    puzzle: Puzzle | None
    report: dict
    state: State | None = None
    partial: State | None = None
    failure: str = ""
    models: tuple = field(default_factory=tuple)


def check_request(voxels: int, pieces: int) -> None:
    """InputError unless `pieces` pieces of at least MIN_PIECE_VOXELS fit in `voxels`."""
    if pieces < 2:
        raise InputError(f"`pieces` {pieces}: a dissection puzzle needs at least 2 pieces")
    if voxels / pieces < MIN_PIECE_VOXELS:
        most = voxels // MIN_PIECE_VOXELS
        raise InputError(
            f"`pieces` {pieces} is too many for {voxels} voxels (at most {most} at this "
            f"resolution, {MIN_PIECE_VOXELS} voxels a piece); raise `resolution` or lower `pieces`"
        )


def check_forms(n: int, method: str) -> None:
    """InputError unless `method` designs `n` forms: the paper's construction
    (sections 5.1-5.4, built around a pair of models) takes exactly two."""
    if n < 2:
        raise InputError(f"a dissection puzzle needs at least 2 shapes, got {n}")
    if n > 2 and method != "plan":
        raise InputError(
            f"`method` {method} designs two forms only, got {n} shapes; "
            "three or more forms need `method` plan"
        )


def to_puzzle(state: State, models, voxel_size_mm: float, meta: dict) -> Puzzle:
    """Pieces and forms of a complete state (placement 0 is the identity)."""
    pieces = []
    for rec in state.pieces:
        vox = np.argwhere(state.lab[0] == rec.id)
        lo = vox.min(0)
        places = [Placement(np.eye(3, dtype=np.int64), lo.astype(np.int64))]
        for k in range(1, len(models)):  # model 0 -> model k
            T = rec.to(k)
            R, t = T.rot.astype(np.int64), T.t.astype(np.int64)
            places.append(Placement(R, R @ lo + t))
        pieces.append(Piece(rec.id, vox - lo, places))
    forms = []
    for k, model in enumerate(models):
        labels = np.where(state.lab[k] > 0, state.lab[k], 0).astype(np.int32)
        steps = [Step(pid, DIR_NAMES[d]) for pid, d in state.steps(k)]
        forms.append(Form(model.name, labels, model.occupancy.copy(), steps, model.source()))
    return Puzzle(float(voxel_size_mm), pieces, forms, meta)


def _form_stats(state: State, inp, k: int) -> dict:
    lab = state.lab[k]
    deleted = lab == DELETED
    return {
        "deleted_boundary": int((deleted & inp.boundary[k]).sum()),
        "deleted_internal": int((deleted & ~inp.boundary[k]).sum()),
        "added": 0,
        "boundary_voxels": int(inp.boundary[k].sum()),
    }


def design_models(
    a,
    b,
    params: Params,
    *,
    voxel_size_mm: float = 8.0,
    progress: SearchProgress | None = None,
    extra_meta: dict | None = None,
    more=(),
) -> DesignResult:
    """Design from two voxel models (solver.voxelize.VoxelModel), plus the
    models `more` of a third, fourth ... form (the planned design only)."""
    models = (a, b, *more)
    check_forms(len(models), params.method)
    check_request(min(m.voxels for m in models), params.pieces)
    planar = getattr(a, "planar", False)  # 2D inputs (solver.planar_input); both or neither
    if planar and params.method != "plan":
        raise InputError(
            f"`method` {params.method}: planar (2D) puzzles are designed by the planned "
            "design only (method plan)"
        )
    inp = make_inputs(
        a.occupancy,
        b.occupancy,
        a.noticeability,
        b.noticeability,
        params.pieces,
        planar,
        more=[(m.occupancy, m.noticeability) for m in more],
    )
    stats = Stats()
    timings = {}
    report = {
        "parameters": params.to_dict(),
        "forms": [
            {
                "name": m.name,
                "dims": list(m.occupancy.shape),
                "voxels": m.voxels,
                "boundary_voxels": m.boundary_voxels,
            }
            for m in models
        ],
        "target_piece_voxels": inp.M,
    }
    t0 = time.perf_counter()
    try:
        if params.method == "plan":
            state, report["plan"] = planned.design(inp, params, progress, voxel_mm=voxel_size_mm)
        else:
            state = search(inp, initial_state(inp), params, stats, progress)
    except (TimeLimit, NoSolution) as exc:
        timings["construction"] = time.perf_counter() - t0
        report.update(seconds={k: round(v, 3) for k, v in timings.items()})
        why = (
            "the time limit ran out"
            if isinstance(exc, TimeLimit)
            else "no plan gave a puzzle"
            if params.method == "plan"
            else "the construction tree was exhausted without a valid puzzle"
        )
        if params.method == "plan":  # what each plan tried and why it gave no puzzle
            report["plan"] = getattr(exc, "plan", {"attempts": []})
            detail = planned.failure_summary(report["plan"])
            report["failure"] = f"{why}: {detail}" if detail else why
        else:
            report["search"] = stats.to_dict()
            report["failure"] = why
        return DesignResult(
            None, report, partial=exc.best, failure=report["failure"], models=models
        )
    timings["construction"] = time.perf_counter() - t0
    before = [_form_stats(state, inp, k) for k in range(len(models))]
    t1 = time.perf_counter()
    rng = np.random.default_rng(np.random.SeedSequence(params.seed, spawn_key=(1,)))
    keep = None
    if params.method == "plan" and params.plan.steady:
        proto = Protocol()
        judge = planar_steady.judge if planar else steadiness.judge
        reference = judge(state, voxel_size_mm, proto)
        if 0 in reference.failing:  # a steady form is never traded for fewer holes

            def keep(trial, reference=reference):
                j = judge(trial, voxel_size_mm, proto, reference)
                return j is not None and j.keeps(reference)

    # post-processing shares the run's time limit (judging each voxel it adds
    # back takes a linear programme or two), with half a minute at the least
    deadline = time.monotonic() + max(30.0, params.time_limit_s - (time.perf_counter() - t0))
    state, post = postprocess(
        state,
        inp,
        params.post,
        rng,
        size_m=(params.tree.size_min_m, params.tree.size_max_m),
        deadline=deadline,
        keep=keep,
    )
    timings["postprocess"] = time.perf_counter() - t1
    after = [_form_stats(state, inp, k) for k in range(len(models))]
    meta = {
        "seed": params.seed,
        "parameters": params.to_dict(),
        "tool_version": _version(),
        "generator": "dissect design "
        + ("(planned exact design)" if params.method == "plan" else "(Tang et al. 2019)"),
    }
    meta.update(extra_meta or {})
    puzzle = to_puzzle(state, models, voxel_size_mm, meta)
    if planar:
        puzzle.extra["motion"] = "planar"
    check = verify(puzzle)
    sizes = [p.size for p in puzzle.pieces]
    report.update(
        seconds={k: round(v, 3) for k, v in timings.items()},
        search=stats.to_dict(),
        piece_sizes={
            "min": min(sizes),
            "max": max(sizes),
            "mean": float(np.mean(sizes)),
            "all": sizes,
        },
        piece_shape=shape_summary([p.voxels for p in puzzle.pieces]),
        appearance=[
            {"form": m.name, "before_postprocess": bf, "after_postprocess": af}
            for m, bf, af in zip(models, before, after)
        ],
        postprocess={
            "added_back": post.added_back,
            "attempts": post.attempts,
            "passes": post.passes,
            # cut by the time limit: then what was added back depends on the machine
            "stopped_by_deadline": time.monotonic() > deadline,
        },
        verify={"valid": check["valid"], "reasons": check["reasons"][:10]},
    )
    if params.method == "plan" and params.plan.steady and planar:
        report["planar_hold"] = planar_steady.judge(state, voxel_size_mm, Protocol()).to_dict()
    elif params.method == "plan" and params.plan.steady:
        report["steadiness"] = static_steadiness(puzzle, Protocol())
    if not check["valid"]:
        return DesignResult(
            None,
            report,
            state=state,
            partial=state,
            failure="the designed puzzle failed the checker: " + check["reasons"][0],
            models=models,
        )
    return DesignResult(puzzle, report, state=state, models=models)


def static_steadiness(puzzle, proto) -> dict:
    """report.json's `steadiness` of a designed puzzle: the static check of each
    form under the tests' loads (dissect.core.statics; the simulation is not run
    here: `dissect sim` or `dissect build` adds it)."""
    from dissect.core import steadiness as summary
    from dissect.core.protocol import static_loads
    from dissect.core.statics import check as static_check

    forms = []
    for f in puzzle.forms:
        rep = static_check(
            f.labels,
            proto.material(puzzle.voxel_size_mm),
            static_loads(f.labels, puzzle.voxel_size_mm, proto),
        )
        fails = [
            f"static {t['test']}: holds {t['capacity_g']:.2f} g"
            for t in rep["tests"]
            if not t["pass"]
        ]
        forms.append(
            {
                "name": f.name,
                "steady": rep["steady"],
                "static_steady": rep["steady"],
                "dynamic_steady": None,
                "static": rep,
                "failures": fails,
                "tests": [],
            }
        )
    s = summary.summary(
        {
            "checks": ["static"],
            "steady": all(x["steady"] for x in forms),
            "forms": forms,
            "parameters": {"fit_pressure_kpa": proto.fit_pressure_kpa, "friction": proto.friction},
        }
    )
    s["note"] = "the static check only: `dissect sim` (or `dissect build`) also simulates it"
    return s


def _version() -> str:
    from dissect import __version__

    return __version__
