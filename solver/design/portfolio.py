"""A portfolio of design seeds run in parallel (local processes or a Ray cluster).

The designer is a randomized search and its seeds are independent, so N
seeds S..S+N-1 run side by side (dissect.core.workers) on the same voxel models
(the models travel, not the meshes) and each returns its whole design as a
puzzle dict. Two rules pick the answer:

- "first": the valid puzzle found in the fewest *search steps* (ties go to
  the lower seed). Steps count the work by the method's own deterministic
  budgets: for the construction tree (method "paper") one per candidate piece
  generated and one per 100 conflicts of the exact end game; for the planned
  design (method "plan") one per 100 solver conflicts over every plan tried
  and one per improvement step (report.json's `plan.attempts[*].conflicts`
  and `steps`). This is the puzzle that would come first if
  the seeds took turns step by step on one core, so it does not depend on
  which process the machine happened to run faster: the answer is the same
  for the same (seed, jobs, rule). A seed is cancelled as soon as it has
  taken more steps than a valid puzzle already found; the run ends when no
  seed can still beat the winner (with the tree usually right away, the
  others being past it; with the plan, whose steps are mostly improvement
  steps that every seed takes, a losing seed runs to about the winner's
  total first).
- "best": every seed runs to its end (a puzzle or the time limit); the
  valid puzzle with the fewest deleted boundary voxels (both forms
  together; ties: fewer steps, then the lower seed) wins.

The winner's puzzle.json is byte-identical to a one-seed run with that seed;
report.json is the winner's report plus `portfolio` (which seed made it, the
rule, the engine and every seed's outcome). A worker that dies is retried
once and otherwise skipped (its seed counts as lost); none can hang the run,
since each seed has a deadline of its time limit plus a margin for
post-processing. When no seed gives a puzzle, the deepest partial result is
kept (ties: the lower seed).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Literal, get_args

from dissect.core.progress import Progress
from dissect.core.specs import check, param

from .designer import DesignResult
from .params import Params
from .planned import CONFLICTS_PER_STEP, PlanProgress, work_steps
from .state import Stats

Rule = Literal["first", "best"]
RULES = get_args(Rule)


@dataclass(frozen=True)
class PortfolioParams:
    """How many seeds run at once, where, and which answer counts (see the module doc)."""

    # seeds params.seed .. params.seed + jobs - 1; 0: one per usable core (or per
    # CPU of the cluster)
    jobs: int = param(1, lo=0, kind=int)
    rule: Rule = param("first", choices=get_args(Rule))
    cluster: str | None = None  # a Ray address ("HOST:PORT" of its head, or "auto");
    # None: local processes

    def __post_init__(self):
        check(self)

    @property
    def many(self) -> bool:
        """More than one seed, or a cluster: the portfolio runs (else one seed in-process)."""
        return self.jobs != 1 or bool(self.cluster)


def tree_steps(candidates: int, exact_end_conflicts: int) -> int:
    """The construction tree's work in steps (see the module doc)."""
    return int(candidates) + int(exact_end_conflicts) // CONFLICTS_PER_STEP


def live_steps(info) -> int | None:
    """The steps so far, from what design_models passes its progress callback."""
    if isinstance(info, Stats):
        return tree_steps(info.candidates, info.exact_end_conflicts)
    if isinstance(info, PlanProgress):
        return work_steps(info.conflicts, info.steps)
    return None


def report_steps(report: dict) -> int:
    """The steps of a finished design, from its report."""
    if report.get("plan"):
        att = report["plan"].get("attempts", [])
        return work_steps(
            sum(a.get("conflicts", 0) for a in att), sum(a.get("steps", 0) for a in att)
        )
    s = report.get("search", {})
    return tree_steps(s.get("candidates_generated", 0), s.get("exact_end_conflicts", 0))


def _deleted(report: dict) -> int | None:
    ap = report.get("appearance")
    if not ap:
        return None
    return sum(f["after_postprocess"]["deleted_boundary"] for f in ap)


def design_seed(report, models, p: Params, voxel_size_mm: float, extra_meta: dict | None) -> dict:
    """One seed of the portfolio (runs in a worker): the design as plain data.
    `report(dict)` receives {"depth", "steps"} as the search goes."""
    from .designer import design_models

    a, b, *more = models
    deepest, steps = [0], [0]

    def on_progress(depth, info):
        deepest[0] = max(deepest[0], depth)
        steps[0] = max(steps[0], live_steps(info) or 0)
        report({"depth": deepest[0], "steps": steps[0]})

    t = time.perf_counter()
    res = design_models(
        a,
        b,
        p,
        voxel_size_mm=voxel_size_mm,
        progress=on_progress,
        extra_meta=extra_meta,
        more=tuple(more),
    )
    return {
        "seed": p.seed,
        "valid": res.puzzle is not None,
        "steps": max(steps[0], report_steps(res.report)),
        "depth": p.pieces
        if res.puzzle is not None
        else (res.partial.n if res.partial is not None else deepest[0]),
        "seconds": round(time.perf_counter() - t, 3),
        "deleted_boundary": _deleted(res.report) if res.puzzle is not None else None,
        "failure": res.failure,
        "puzzle": res.puzzle.to_dict() if res.puzzle is not None else None,
        "report": res.report,
        "partial": res.partial,
    }


def _line(o: dict, pieces: int) -> str:
    st = o.get("status")
    if st == "valid":
        return (
            f"valid, {o['deleted_boundary']} deleted boundary voxels, {o['steps']} steps, "
            f"{o['seconds']:.1f} s"
        )
    if st == "failed":
        return f"no puzzle ({o['failure']}), deepest {o['depth']} of {pieces}, {o['steps']} steps, {o['seconds']:.1f} s"
    if st in ("cancelled", "lost", "error"):
        return f"{st}: {o.get('why', '')}"
    depth, steps = o.get("depth", 0), o.get("steps", 0)
    fill = int(20 * min(depth, pieces) / pieces)
    where = f" on {o['host']}" if o.get("host") else ""
    return (
        f"[{'#' * fill}{'.' * (20 - fill)}] {depth}/{pieces} pieces, {steps} steps, "
        f"{time.monotonic() - o['t0']:.1f} s{where}"
    )


def design_portfolio(
    a,
    b,
    params: Params,
    portfolio: PortfolioParams,
    *,
    voxel_size_mm: float = 8.0,
    extra_meta: dict | None = None,
    quiet: bool = False,
    progress: Progress | None = None,
    on_event=None,
    more=(),
) -> DesignResult:
    """Design from voxel models a, b (and `more`, further forms) with seeds params.seed .. params.seed +
    jobs - 1 in parallel (PortfolioParams: jobs 0 is one per usable core, or
    per CPU of the cluster; `cluster` a Ray address, or None for local
    processes). progress(done, total, note) follows the deepest seed;
    on_event(kind, seed, value) sees every worker event (tests use it)."""
    from dissect.core.progress import MultiProgress
    from dissect.core.puzzle import from_dict as puzzle_from_dict
    from dissect.core.workers import open_pool, usable_cores

    from .designer import check_request

    rule, jobs, cluster = portfolio.rule, portfolio.jobs, portfolio.cluster
    models = (a, b, *more)
    check_request(min(x.voxels for x in models), params.pieces)
    m = params.pieces
    timeout = params.time_limit_s * 1.5 + 120
    t_start = time.monotonic()
    with open_pool(jobs or usable_cores(), cluster, task_timeout=timeout) as pool:
        if not jobs:
            jobs = pool.capacity()
        seeds = [params.seed + i for i in range(jobs)]
        shared = pool.put(models)
        for s in seeds:
            pool.submit(
                s,
                design_seed,
                shared,
                dataclasses.replace(params, seed=s),
                voxel_size_mm,
                extra_meta,
            )
        seen = {
            s: {"seed": s, "status": "waiting", "depth": 0, "steps": 0, "t0": time.monotonic()}
            for s in seeds
        }
        board = MultiProgress("  seed", seeds, quiet=quiet)
        winner = None

        def key(o):
            return (
                (o["steps"], o["seed"])
                if rule == "first"
                else (o["deleted_boundary"], o["steps"], o["seed"])
            )

        while pool.pending():
            for kind, s, value in pool.events(0.25):
                o = seen[s]
                if on_event:
                    on_event(kind, s, value)
                if kind == "start":
                    o.update(status="running", t0=time.monotonic(), **value)
                elif kind == "progress":
                    o.update(value)
                elif kind == "retry":
                    o.update(status="running", why=value)
                elif kind == "done":
                    o.update(value, status="valid" if value["valid"] else "failed")
                else:  # lost, error
                    o.update(status=kind, why=value)
                board.set(s, _line(o, m), force=o["status"] not in ("waiting", "running"))
            valid = [o for o in seen.values() if o["status"] == "valid"]
            winner = min(valid, key=key) if valid else None
            if rule == "first" and winner is not None:
                for o in seen.values():
                    if o["status"] in ("waiting", "running") and (o["steps"], o["seed"]) > key(
                        winner
                    ):
                        pool.cancel(o["seed"])
                        o.update(
                            status="cancelled",
                            why=f"past seed {winner['seed']}'s {winner['steps']} steps",
                        )
                        board.set(o["seed"], _line(o, m), force=True)
            if progress:
                running = [
                    o for o in seen.values() if o["status"] in ("running", "valid", "failed")
                ]
                deepest = max((o["depth"] for o in running), default=0)
                progress(deepest, m, f"deepest {deepest} of {m} pieces over {len(seeds)} seeds")
            board.draw()
        board.close()
    wall = time.monotonic() - t_start
    outcomes = [
        {
            k: o.get(k)
            for k in (
                "seed",
                "status",
                "steps",
                "depth",
                "seconds",
                "deleted_boundary",
                "failure",
                "why",
                "host",
            )
        }
        for o in seen.values()
    ]
    summary = {
        "rule": rule,
        "jobs": jobs,
        "seeds": seeds,
        "winner": winner["seed"] if winner else None,
        "engine": "ray" if cluster else "processes",
        "cluster": cluster,
        "seconds": round(wall, 3),
        "method": params.method,
        "steps": "solver conflicts // 100 + improvement steps (report's plan.attempts)"
        if params.method == "plan"
        else "candidates generated + exact end game conflicts // 100",
        "outcomes": [{k: v for k, v in o.items() if v is not None} for o in outcomes],
    }
    if winner is not None:
        report = dict(winner["report"], portfolio=summary)
        return DesignResult(puzzle_from_dict(winner["puzzle"]), report, models=models)
    done = [o for o in seen.values() if o["status"] == "failed"]
    deepest = max(
        done,
        key=lambda o: (o["partial"].n if o.get("partial") is not None else -1, -o["seed"]),
        default=None,
    )
    if deepest is None:
        report = {"parameters": params.to_dict(), "portfolio": summary}
        return DesignResult(None, report, failure="every worker was lost", models=models)
    report = dict(deepest["report"], portfolio=summary)
    why = {o["failure"] for o in done}
    failure = (
        f"none of seeds {seeds[0]}..{seeds[-1]} gave a puzzle (" + "; ".join(sorted(why)) + ")"
    )
    return DesignResult(None, report, partial=deepest["partial"], failure=failure, models=models)
