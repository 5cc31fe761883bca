"""What a print job is asked for (`FabParams`) and what it works with (`FabSettings`).

`FabParams` are the caller's choices, each with its unit and range
(dissect.core.specs, checked when they are made): the voxel edge and the
clearance (None: the puzzle's voxel size, the printer profile's default
clearance), the engraved labels and their depth, whether to slice and with
what PrusaSlicer configuration.
`FabSettings` are those choices settled against the puzzle and the printer
(`settle`, which checks what depends on both, such as the clearance below
half a voxel): the one object the steps of the print job share instead of
passing the voxel edge, the clearance, the labels and their depth one by
one. Plain data and the standard library (the command line reads the
declarations). Units: mm.
"""

from __future__ import annotations

from dataclasses import dataclass

from dissect.core.errors import InputError
from dissect.core.specs import VOXEL_SIZE_MM, check, param


@dataclass(frozen=True)
class FabParams:
    """The print job's parameters (None: from the puzzle or the printer profile)."""

    voxel_size_mm: float | None = param(None, spec=VOXEL_SIZE_MM)
    clearance_mm: float | None = param(None, kind=float, lo=0, unit="mm")  # between mating faces
    labels: bool = True  # engrave each piece's id
    label_depth_mm: float = param(0.6, lo=0, lo_open=True, unit="mm")
    gcode: bool = True  # slice the plates when PrusaSlicer is installed
    slicer_config: str | None = (
        None  # the user's own PrusaSlicer .ini (None: made from the profile)
    )
    # a planar puzzle's laser-cut sheets (fab.lasercut): the sheet and the beam's kerf
    sheet_width_mm: float = param(600.0, lo=20, hi=5000, unit="mm")
    sheet_height_mm: float = param(400.0, lo=20, hi=5000, unit="mm")
    kerf_mm: float = param(0.15, lo=0, hi=2, unit="mm")
    # a planar puzzle's printed tiles: their thickness along +z (None: one voxel, as a
    # voxel is wide); a spatial puzzle refuses it (fab.printjob.validate)
    tile_thickness_mm: float | None = param(
        None, kind=float, lo=0, hi=1000, lo_open=True, unit="mm"
    )

    def __post_init__(self):
        check(self)


@dataclass(frozen=True)
class FabSettings:
    """FabParams settled for one puzzle and printer: every length known (mm)."""

    voxel_mm: float
    clearance_mm: float
    labels: bool
    label_depth_mm: float
    z_mm: float | None = None  # a voxel's height (a planar tile's thickness); None: voxel_mm

    @property
    def pitch(self) -> tuple[float, float, float]:
        """A voxel's edges along x, y, z (mm): voxel_mm, voxel_mm and the z pitch.
        Only a planar puzzle, whose rotations keep z along z, has z_mm != voxel_mm."""
        z = self.voxel_mm if self.z_mm is None else self.z_mm
        return (self.voxel_mm, self.voxel_mm, z)

    @property
    def inset_mm(self) -> float:
        """How far every exterior face moves in: half the clearance."""
        return self.clearance_mm / 2


def clearance(params: FabParams, printer) -> tuple[float, str]:
    """(the clearance in mm, where it came from): the parameter, or the
    printer profile's default; InputError when below 0."""
    if params.clearance_mm is None:
        c, what = printer.default_clearance_mm, f"the default clearance of printer {printer.key}"
    else:
        c, what = float(params.clearance_mm), "`clearance_mm`"
    if c < 0:
        raise InputError(f"{what} must be >= 0 mm, got {c:g}")
    return c, what


def settle(params: FabParams, puzzle_voxel_mm: float, printer, planar: bool = False) -> FabSettings:
    """The settings of a print job of a puzzle whose voxel edge is
    `puzzle_voxel_mm` on `printer` (a fab.profiles.Printer); `planar`: a planar
    puzzle (dissect.core.planar), the only kind that takes `tile_thickness_mm`.
    InputError for a voxel size out of range, a tile thickness for a spatial
    puzzle, a clearance of half a voxel (or half the tile thickness) or more,
    or (with labels) a label depth of half a voxel (or half the tile) or more;
    messages name the parameter, or where a value not given came from."""
    t = params.tile_thickness_mm
    if t is not None and not planar:
        raise InputError(
            f"`tile_thickness_mm` ({t:g} mm) is for planar puzzles; this puzzle is spatial "
            "(its pieces are printed as voxels)"
        )
    if params.voxel_size_mm is None:
        s, s_what = puzzle_voxel_mm, "the puzzle's voxel_size_mm"
        if not VOXEL_SIZE_MM.accepts(s):
            raise InputError(f"{s_what} {VOXEL_SIZE_MM.problem(s)}")
    else:
        s, s_what = params.voxel_size_mm, "`voxel_size_mm`"
    c, c_what = clearance(params, printer)
    if c >= s / 2:
        raise InputError(f"{c_what} ({c:g} mm) must be below half a voxel: {s_what} is {s:g} mm")
    depth = params.label_depth_mm
    if params.labels and not depth < s / 2:
        raise InputError(
            f"`label_depth_mm` must be > 0 mm and below half a voxel, got {depth:g} mm "
            f"({s_what} is {s:g} mm)"
        )
    if t is not None:
        if c >= t / 2:
            raise InputError(
                f"{c_what} ({c:g} mm) must be below half the `tile_thickness_mm` ({t:g} mm)"
            )
        if params.labels and not depth < t / 2:
            raise InputError(
                f"`label_depth_mm` ({depth:g} mm) must be below half the `tile_thickness_mm` "
                f"({t:g} mm)"
            )
    z = None if t is None else float(t)
    return FabSettings(float(s), float(c), params.labels, float(depth), z)
