"""Command-line options, each declared once, from the library's parameter declarations (the CLI layer).

An option that sets a library parameter is made by `field_option` from the
declaration of that parameter (dissect.core.specs: the field of its params
dataclass, with its default, kind, range and unit): the option's `dest` is
the parameter (so a library message naming it names the option), its
default is the field's, its type checks the range while the command line
is parsed, and the range its help states is the field's. The options several
commands share have one helper each here (`pieces`, `resolution`, `up`,
`seed`, `time_limit`, `voxel_size`, `clearance`, `printer`, `output`,
`quiet`, the seed portfolio's), so that no command writes one again.

A bad value stops the command before any work starts, with one line naming
the flag (argparse adds "argument --flag:") and exit status 2. The libraries
check their parameters again when they are built (they are also called from
Python); these checks make sure that what reaches them is a finite number in
range, so no run gets far on a value it would refuse later. The parameter
modules read here are plain data and the standard library (`dissect --help`
stays fast).
"""

import argparse
import dataclasses
import math

from dissect.core.specs import UP_AXIS, Spec, default_of, spec_of

FIELD = object()  # field_option's default: the field's own


def ranged(spec: Spec):
    """A finite number (a whole one for an int spec) in the spec's range."""
    whole = spec.kind is int

    def parse(text):
        try:
            v = int(str(text).strip()) if whole else float(str(text).strip())
        except ValueError:
            what = "a whole number" if whole else "a number"
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        if spec.within(v):
            return v
        if not whole:
            raise argparse.ArgumentTypeError(f"must be {spec.bounds()}, got {v:g}")
        lo, hi = spec.lo, spec.hi
        if lo is not None and hi is not None and hi < 10**6:
            raise argparse.ArgumentTypeError(f"{v} is outside {lo}..{hi}")
        side = Spec(kind=int, lo=lo) if lo is not None and v < lo else Spec(kind=int, hi=hi)
        raise argparse.ArgumentTypeError(f"must be a whole number {side.bounds()}, got {v}")

    parse.__name__ = "integer" if whole else "number"
    return parse


def integer(lo=None, hi=None):
    """An integer in [lo, hi] (either bound may be None)."""
    return ranged(Spec(kind=int, lo=lo, hi=hi))


def number(lo=None, hi=None, lo_open=False, hi_open=False):
    """A finite number in the range (open or closed at either end)."""
    return ranged(Spec(lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open))


def choice(spec: Spec):
    """One of the spec's choices (compared as the spec compares them)."""

    def parse(text):
        key = str(text).strip().lower() if spec.fold else str(text)
        if key not in spec.choices:
            raise argparse.ArgumentTypeError(f"{text!r} is not one of {spec.named()}")
        return key

    parse.__name__ = "choice"
    return parse


def axis(text):
    """An up axis: x, y, z, -x, -y, -z (a leading + is allowed)."""
    key = str(text).strip().lower()
    if key not in UP_AXIS.choices:
        raise argparse.ArgumentTypeError(f"{text!r} is not an axis; use one of {UP_AXIS.named()}")
    return key


def axis_list(text):
    """Up axes separated by commas: "z,y,y"."""
    items = [t for t in str(text).split(",")]
    if not all(t.strip() for t in items):
        raise argparse.ArgumentTypeError(f"{text!r}: give axes separated by commas, e.g. z,y,y")
    return tuple(axis(t) for t in items)


def of(spec: Spec):
    """The argparse type that takes what `spec` accepts."""
    if spec.choices:
        return axis if spec is UP_AXIS else choice(spec)
    return ranged(spec)


def nonempty(what):
    """A non-empty string (a file name, a shape)."""

    def parse(text):
        if not str(text).strip():
            raise argparse.ArgumentTypeError(f"the {what} is empty")
        return text

    parse.__name__ = what
    return parse


def choice_list(choices):
    """A comma-separated list of some of `choices` (at least one)."""

    def parse(text):
        items = tuple(t.strip() for t in str(text).split(",") if t.strip())
        bad = [t for t in items if t not in choices]
        if bad or not items:
            raise argparse.ArgumentTypeError(
                f"{(bad[0] if bad else text)!r} is not one of {', '.join(choices)}"
            )
        return ",".join(items)

    parse.__name__ = "list"
    return parse


def positional(p, dest: str, what: str, help: str, metavar: str, nargs=None) -> None:
    """A positional argument that must not be empty (`what` names it when it is)."""
    p.add_argument(dest, nargs=nargs, default=None, metavar=metavar, type=nonempty(what), help=help)


def args_for(cls, args, **given) -> dict:
    """Keyword arguments for the params dataclass `cls` from the parsed options:
    the field each option sets (its dest is the field; None, not given, leaves
    the field's default), then `given`."""
    names = {f.name for f in dataclasses.fields(cls)}
    return {**{k: v for k, v in vars(args).items() if k in names and v is not None}, **given}


def field_option(p, cls, name, *flags, default=FIELD, **kw):
    """Add the option `flags` that sets field `name` of the params dataclass
    `cls`: dest `name`, type and range from its declaration, and its default
    unless `default` is given (None: the library's own, from elsewhere)."""
    kw.setdefault("dest", name)
    p.add_argument(
        *flags,
        type=of(spec_of(cls, name)),
        default=default_of(cls, name) if default is FIELD else default,
        **kw,
    )


def choice_option(p, cls, name, flag, default=FIELD, **kw):
    """Add `flag` for the closed choice field `name` of `cls` (argparse lists
    and checks the choices; the default is the field's unless given)."""
    p.add_argument(
        flag,
        dest=name,
        choices=spec_of(cls, name).choices,
        default=default_of(cls, name) if default is FIELD else default,
        **kw,
    )


def _design():
    from dissect.solver.design.params import Params, ShapeParams

    return Params, ShapeParams


def pieces(p) -> None:
    """--pieces / -m M (required), the design's `pieces`."""
    Params, _ = _design()
    spec = spec_of(Params, "pieces")
    field_option(
        p,
        Params,
        "pieces",
        "--pieces",
        "-m",
        default=None,
        required=True,
        metavar="M",
        help=f"number of pieces ({spec.bounds()})",
    )


def resolution(p, help: str) -> None:
    """--resolution / -r N, ShapeParams.resolution; `help` says along what."""
    _, ShapeParams = _design()
    spec = spec_of(ShapeParams, "resolution")
    field_option(
        p,
        ShapeParams,
        "resolution",
        "--resolution",
        "-r",
        metavar="N",
        help=f"{help} ({spec.interval()})",
    )


def up(p, flag: str, dest: str, help: str, **kw) -> None:
    """An up-axis option (--up-a, --up-b, --up) setting `dest`, ShapeParams' axes;
    "{default}" in `help` is the default axis."""
    _, ShapeParams = _design()
    text = help.format(default=default_of(ShapeParams, "up_a"))
    field_option(p, ShapeParams, "up_a", flag, dest=dest, metavar="AXIS", help=text, **kw)


def up_list(p) -> None:
    """--up AXES: the up axis of every mesh of a design (one for all, or one per
    mesh in order), instead of --up-a/--up-b (cmd_design.resolve_up spreads it)."""
    p.add_argument(
        "--up",
        dest="up_list",
        metavar="AXES",
        type=axis_list,
        default=None,
        help="up axes of all meshes, comma separated, one per mesh in order or one for all "
        "(e.g. z,y,y for three meshes); instead of --up-a/--up-b",
    )


def seed(p, help: str, metavar: str | None = None) -> None:
    """--seed, the design's `seed` (0 .. 2^63 - 1); "{default}" in `help` is its default
    (argparse does not show a default of 0)."""
    Params, _ = _design()
    text = help.format(default=default_of(Params, "seed"))
    field_option(p, Params, "seed", "--seed", metavar=metavar, help=text)


def time_limit(p) -> None:
    """--time-limit SEC, the design's `time_limit_s`."""
    Params, _ = _design()
    field_option(
        p,
        Params,
        "time_limit_s",
        "--time-limit",
        metavar="SEC",
        help="seconds for the search before giving up (exit 1)",
    )


def voxel_size(p, help: str, default=FIELD) -> None:
    """--voxel-size MM, ShapeParams.voxel_size_mm (default None: the puzzle's own)."""
    _, ShapeParams = _design()
    field_option(
        p, ShapeParams, "voxel_size_mm", "--voxel-size", default=default, metavar="MM", help=help
    )


def clearance(p, help: str) -> None:
    """--clearance MM, fab's `clearance_mm` (None: the printer profile's)."""
    from dissect.fab.fabparams import FabParams

    field_option(p, FabParams, "clearance_mm", "--clearance", metavar="MM", help=help)


def tile_thickness(p) -> None:
    """--tile-thickness MM, fab's `tile_thickness_mm` (None: one voxel)."""
    from dissect.fab.fabparams import FabParams

    field_option(
        p,
        FabParams,
        "tile_thickness_mm",
        "--tile-thickness",
        metavar="MM",
        help="a planar puzzle's printed tiles: their thickness in mm before the clearance "
        "(every face moves in by half of it; default: one voxel, --voxel-size); a spatial "
        "puzzle refuses it",
    )


def printer(p, help: str) -> None:
    """--printer NAME (required): a profile of `dissect printers` or a .toml path."""
    p.add_argument("--printer", required=True, metavar="NAME", help=help)


def output(p, help: str = "output directory", flags=("-o", "--output"), required=True) -> None:
    """The output folder, -o DIR."""
    p.add_argument(
        *flags,
        required=required,
        default=None,
        type=nonempty("output folder name"),
        metavar="DIR",
        help=help,
    )


def quiet(p, help: str = "no progress display", flags=("--quiet",)) -> None:
    p.add_argument(*flags, action="store_true", help=help)


def jobs_arg(text: str) -> int:
    """--jobs N or auto (0: one per usable core, or per CPU of the cluster)."""
    if text == "auto":
        return 0
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a number of jobs or auto") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text}: at least 1 (or auto)")
    return n


def jobs(p, help: str, dest: str = "jobs") -> argparse.Action:
    """--jobs / -j N (auto: 0), how many workers run at once."""
    return p.add_argument(
        "--jobs", "-j", dest=dest, type=jobs_arg, default=1, metavar="N", help=help
    )


def cluster(p, what: str, extra: str = "") -> argparse.Action:
    """--cluster ADDRESS: run `what` as Ray tasks on a Ray cluster."""
    return p.add_argument(
        "--cluster",
        metavar="ADDRESS",
        default=None,
        help=f"run {what} as Ray tasks on the Ray cluster at ADDRESS (HOST:PORT of "
        f"`ray start --head`{extra}); needs pip install 'dissect[cluster]'",
    )
