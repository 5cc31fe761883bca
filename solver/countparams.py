"""The parameter of the solution count (`dissect.solver.count`), declared once.

Plain data and the standard library (the command line reads the declaration
for its --help). Units: seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

from dissect.core.specs import check, param


@dataclass(frozen=True)
class CountParams:
    """How long the count of each form may search. The name is the count's
    own (not `time_limit_s`), because `dissect design` and `build` take it
    beside the design's time limit."""

    # per form: the search for further assemblies stops after this many seconds
    count_time_limit_s: float = param(20.0, lo=0, lo_open=True, hi=86400.0, unit="s")

    def __post_init__(self):
        check(self)
