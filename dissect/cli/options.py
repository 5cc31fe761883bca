"""Option values checked while the command line is parsed (the CLI layer).

Each function returns an argparse `type=`: a bad value stops the command
before any work starts, with one line naming the flag (argparse adds
"argument --flag:") and exit status 2. The libraries check their parameters
again (they are also called from Python); these checks only make sure that
what reaches them is a finite number in range, so no run gets far on a value
it would refuse later. Standard library only (`dissect --help` stays fast).
"""

import argparse
import math

AXES = ("x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z")
MAX_SEED = 2**63 - 1
MAX_VOXEL_SIZE_MM = 1000.0  # fab.pipeline.MAX_VOXEL_SIZE_MM


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _range_text(lo, hi, lo_open, hi_open) -> str:
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {_fmt(lo)}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {_fmt(hi)}")
    return " and ".join(parts)


def integer(lo=None, hi=None):
    """An integer in [lo, hi] (either bound may be None)."""

    def parse(text):
        try:
            v = int(str(text).strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            if lo is not None and hi is not None and hi < 10**6:
                raise argparse.ArgumentTypeError(f"{v} is outside {lo}..{hi}")
            bound = (
                _range_text(lo, None, False, False)
                if lo is not None and v < lo
                else _range_text(None, hi, False, False)
            )
            raise argparse.ArgumentTypeError(f"must be a whole number {bound}, got {v}")
        return v

    parse.__name__ = "integer"
    return parse


def number(lo=None, hi=None, lo_open=False, hi_open=False):
    """A finite number in the range (open or closed at either end)."""

    def parse(text):
        try:
            v = float(str(text).strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        bad = (lo is not None and (v < lo or (lo_open and v == lo))) or (
            hi is not None and (v > hi or (hi_open and v == hi))
        )
        if bad:
            raise argparse.ArgumentTypeError(
                f"must be {_range_text(lo, hi, lo_open, hi_open)}, got {v:g}"
            )
        return v

    parse.__name__ = "number"
    return parse


def axis(text):
    """An up axis: x, y, z, -x, -y, -z (a leading + is allowed)."""
    key = str(text).strip().lower()
    if key not in AXES:
        raise argparse.ArgumentTypeError(f"{text!r} is not an axis; use one of x, y, z, -x, -y, -z")
    return key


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


# The options several commands share.
pieces = integer(2)
resolution = integer(4, 64)
seed = integer(0, MAX_SEED)
seconds = number(0, lo_open=True)
voxel_size = number(0, MAX_VOXEL_SIZE_MM, lo_open=True)
millimetres = number(0)  # >= 0 (clearance)
positive = number(0, lo_open=True)  # > 0 (label depth)
count = integer(0)  # >= 0
