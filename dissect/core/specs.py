"""Parameters declared once: each checked field's kind, range and unit, as dataclass metadata.

A params dataclass (solver.design.params.Params, dissect.sim.simparams.SimParams,
dissect.pipeline.BuildParams, dissect.fab.fabparams.FabParams, ...) declares a
checked field with `param` and checks itself when it is built:

    time_limit_s: float = param(600.0, lo=0, lo_open=True, unit="s")

    def __post_init__(self):
        check(self)

A value outside its range then stops the run where the parameters are made,
before any work, with one line naming the field in backticks (InputError;
the CLI turns the name into its option). The same declaration gives the
command line its option types, defaults and the ranges its help states
(dissect.cli.options), and the batch's TOML reader its checks
(dissect.batch). `like(Cls, name)` declares a field of another dataclass
with the same default, kind, range and unit (BuildParams' resolution is
ShapeParams'). Standard library only: `dissect --help` reads the declarations.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

from .errors import InputError

KEY = "dissect.param"  # the field metadata key


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


@dataclass(frozen=True)
class Spec:
    """The values a parameter takes: a number (`kind` int or float) in the range
    lo..hi (either end open, or absent), a bool, or one of the strings
    `choices` (`shown`: those messages list, by default all; `fold`: compared
    without case and surrounding blanks, as up axes are). `unit` is its unit
    ("" for none: a count); `optional`: None is allowed too (the value then
    comes from elsewhere, as fab's voxel size from the puzzle)."""

    kind: type = float
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    choices: tuple[str, ...] = ()
    shown: tuple[str, ...] = ()
    fold: bool = False
    optional: bool = False

    def named(self) -> str:
        """The choices as messages list them: "plan, paper"."""
        return ", ".join(self.shown or self.choices)

    def within(self, v: float) -> bool:
        """Whether the number v lies in the range."""
        if self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)):
            return False
        return self.hi is None or not (v > self.hi or (self.hi_open and v == self.hi))

    def accepts(self, value) -> bool:
        if value is None:
            return self.optional
        if self.choices:
            return (
                isinstance(value, str)
                and (value.strip().lower() if self.fold else value) in self.choices
            )
        if self.kind is bool:
            return isinstance(value, bool)
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return False
        if self.kind is int and not isinstance(value, numbers.Integral):
            return False
        return math.isfinite(value) and self.within(value)

    def bounds(self) -> str:
        """The range in words: ">= 2", "> 0 and <= 1000", "" when unbounded."""
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {_fmt(self.lo)}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {_fmt(self.hi)}")
        return " and ".join(parts)

    def interval(self) -> str:
        """The range as help texts state it: "4..64" for whole numbers between
        two bounds, otherwise `bounds()`."""
        closed = not (self.lo_open or self.hi_open)
        if self.kind is int and closed and self.lo is not None and self.hi is not None:
            return f"{self.lo}..{self.hi}"
        return self.bounds()

    def problem(self, value) -> str:
        """Why `value` is refused, as the end of a sentence that names the parameter."""
        unit = f" {self.unit}" if self.unit else ""
        if self.choices:
            return f"{value!r}: use one of {self.named()}"
        if self.kind is bool:
            return f"must be true or false, got {value!r}"
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            what = "a whole number" if self.kind is int else "a number"
            return f"must be {what}{' of' + unit if unit else ''}, got {value!r}"
        if self.kind is int and not isinstance(value, numbers.Integral):
            return f"must be a whole number, got {value!r}"
        return f"must be {self.bounds() or 'finite'}{unit}, got {_fmt(value)}"


# Specs several params dataclasses share (each stage has a voxel size, a seed, up axes).
AXES = ("x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z")
# a mesh's axis that becomes +z, or "auto": chosen per mesh (dissect.solver.upaxis)
UP_AXIS = Spec(kind=str, choices=("auto",) + AXES, shown=("auto",) + AXES[:6], fold=True)
SEED = Spec(kind=int, lo=0, hi=2**63 - 1)
VOXEL_SIZE_MM = Spec(kind=float, lo=0, hi=1000.0, lo_open=True, unit="mm")  # a voxel's edge
# the snug fit's contact pressure: the simulator's, and a printer profile's measured one
FIT_PRESSURE_KPA = Spec(kind=float, lo=0, hi=1000.0, unit="kPa")


def param(
    default=dataclasses.MISSING, *, kind: type | None = None, spec: Spec | None = None, **range_
):
    """A dataclass field with its Spec in the metadata: `spec` as given, or one
    made of `range_` (lo, hi, lo_open, hi_open, unit, choices) with `kind`
    (by default the type of `default`). A default of None makes it optional."""
    if spec is None:
        kind = kind or type(default)
        if kind not in (int, float, bool, str):
            raise TypeError(f"param({default!r}): give its kind")
        spec = Spec(kind=kind, optional=default is None, **range_)
    elif default is None and not spec.optional:
        spec = dataclasses.replace(spec, optional=True)
    return dataclasses.field(default=default, metadata={KEY: spec})


def _field(cls, name: str) -> dataclasses.Field:
    for f in dataclasses.fields(cls):
        if f.name == name:
            return f
    raise KeyError(f"{cls.__name__} has no field {name!r}")


def spec_of(cls, name: str, missing_ok: bool = False) -> Spec | None:
    """The Spec of field `name` of the params dataclass `cls` (None, with
    `missing_ok`, for a field declared without one)."""
    spec = _field(cls, name).metadata.get(KEY)
    if spec is None and not missing_ok:
        raise KeyError(f"{cls.__name__}.{name} is not declared with param()")
    return spec


def default_of(cls, name: str):
    """The default value of field `name` of the dataclass `cls`."""
    f = _field(cls, name)
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None if f.default is dataclasses.MISSING else f.default


def like(cls, name: str, default=dataclasses.MISSING):
    """A field declared as `cls.name` is: the same Spec and (unless given) default."""
    d = default_of(cls, name) if default is dataclasses.MISSING else default
    return param(d, spec=spec_of(cls, name))


def check(obj) -> None:
    """InputError for the first field of the dataclass instance `obj` whose value
    its Spec refuses, naming the field: "`friction` must be >= 0 and <= 2, got 3"."""
    for f in dataclasses.fields(obj):
        spec = f.metadata.get(KEY)
        value = getattr(obj, f.name)
        if spec is not None and not spec.accepts(value):
            raise InputError(f"`{f.name}` {spec.problem(value)}")
