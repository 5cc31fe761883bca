"""What `dissect export` is asked for, declared once (the command line reads it for --help).

Plain data and the standard library.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

from dissect.core.specs import check, param

Target = Literal["burrtools", "stl", "step"]


@dataclass(frozen=True)
class ExportParams:
    """`to`: burrtools (one .xmpuzzle file, every form), stl (a folder, one
    file per piece) or step (one file, a solid per piece). `form`: for stl
    and step, the form whose assembly the pieces stand in (None: the first)."""

    to: Target = param("burrtools", choices=get_args(Target))
    form: str | None = None  # a form name of the puzzle (checked against it by fab.export)

    def __post_init__(self):
        check(self)
