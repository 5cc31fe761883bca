"""The sim stage: puzzle.json -> shake and drop tests and the static check -> a steadiness report.

Entry point: `simulate(puzzle, params=SimParams(...), ...) -> report`
(sim.simulation; the report is sim.json, docs/architecture.md "sim output").
`SimParams` (sim.simparams) holds every physical and numerical parameter with
its unit and range. Imported on first use (dissect.core.lazy): the package
itself stays light.
"""

from dissect.core.lazy import entry_points

__all__ = ["simulate", "SimParams"]
__getattr__, __dir__ = entry_points(
    __name__, {"simulate": ".simulation:simulate", "SimParams": ".simparams:SimParams"}
)
