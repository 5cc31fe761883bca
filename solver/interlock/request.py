"""What `dissect interlock` is asked for: the Request, its models and methods.

Plain data and the standard library (the command line reads these
declarations for its options and their help without loading the solvers).
"""

from __future__ import annotations

from dataclasses import KW_ONLY, asdict, dataclass
from typing import Literal, get_args

from dissect.core.errors import InputError
from dissect.core.specs import check, like, param, spec_of
from dissect.solver.design.params import Params

Model = Literal["generalized", "recursive"]
Method = Literal["auto", "exact", "tree"]
MODELS = get_args(Model)
METHODS = get_args(Method)


@dataclass(frozen=True)
class Request:
    """What to cut: `pieces` pieces, all within one voxel of each other with
    `equal`, interlocking by `model`, searched by `method`, from `seed`, for
    at most `time_limit_s` seconds (the designer's ranges). The choices are
    checked here; sizes against the shape by `methods.check_request`."""

    pieces: int = param(spec=spec_of(Params, "pieces"))
    _: KW_ONLY
    equal: bool = False
    model: Model = param("generalized", choices=MODELS)
    method: Method = param("auto", choices=METHODS)
    seed: int = like(Params, "seed")
    time_limit_s: float = like(Params, "time_limit_s")

    def __post_init__(self):
        check(self)
        if self.method == "tree" and self.model == "recursive":
            raise InputError(
                "`method` tree builds generalized interlocking only (the construction tree "
                "checks generalized interlocking of each step); use `method` exact or auto "
                "for `model` recursive"
            )

    def to_dict(self) -> dict:
        """The `request` object of report.json."""
        d = asdict(self)
        d["time_limit"] = d.pop("time_limit_s")
        return d
