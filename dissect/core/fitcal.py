"""The snug fit as a measurable push, and the peg of the fit calibration print.

The physics check models a printed fit as a contact pressure p on the faces a
piece is clamped between (docs/sim.md, "The snug fit"): pushing a clamped
piece out along its free direction takes

    push = mu * p * A        (N = kPa * mm^2 * 1e-3)

for friction mu and clamped area A. `fit_pressure_from_push` and
`push_from_fit_pressure` turn one into the other; plain numbers in and out.

The clamped area is the sim's: `dissect.core.hold.clamped_faces` of the
assembled label grid (the faces whose two pieces lie in one strongly
connected component of that axis's blocking graph) times the voxel face,
s^2. It is the *nominal* area, the faces before fab moves every exterior face
in by half the clearance; the printed faces are smaller by about the
clearance along each side (2-4 % at 0.1-0.2 mm on the calibration peg), and
the sim ignores that too, so a pressure measured this way gives the sim back
the measured push.

The calibration print (`dissect fab --calibration`, docs/fab.md,
"Calibrating the fit") is one peg in one slot per clearance, all alike but
for the clearance. In the orientation of use (+z up, the holder standing on a
kitchen scale), on a grid of CAL_VOXEL_MM = 5 mm:

* the holder (label HOLDER): 6 x 6 x 5 voxels (30 x 30 x 25 mm); its top 2
  voxels (10 mm) are the slot, a 2 x 2 voxel (10 x 10 mm) square hole; below
  it a chamber 4 x 4 voxels wide (20 x 20 mm) and 3 voxels (15 mm) high, open
  at the bottom, into which the peg slides out of the slot without touching
  anything else;
* the peg (label PEG): 2 x 2 x 4 voxels (10 x 10 x 20 mm), here with its
  bottom at the top of the chamber, so that it fills the slot's whole length
  and sticks out 10 mm above the holder. Pressed down from there it keeps
  the whole slot length engaged for 10 mm of travel.

Its clamped area is 4 walls x 10 mm x 10 mm = 400 mm^2 (16 voxel faces of
25 mm^2), so at the sim's default 30 kPa and mu = 0.25 the push is 3.0 N, a
kitchen scale's 306 g. The clearance does not enter: the calibration peg
printed at clearance C has this area at every C, and its push gives the fit
pressure of a puzzle printed at C (`fit_pressure_from_peg_push`).
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

from .errors import InputError

FRICTION = 0.25  # the sim's default PLA-on-PLA friction (dissect.sim.simparams.DEFAULT_FRICTION)
FIT_PRESSURE_KPA = 30.0  # the sim's default fit pressure (dissect.sim.simparams.SimParams)
G_N_PER_GRAM = 9.80665e-3  # the weight of a gram in newtons (standard gravity)

# The calibration peg and its holder (module docstring); lengths in grid voxels.
CAL_VOXEL_MM = 5.0
PEG_SECTION_VOX = 2  # the peg's square section: 10 mm
PEG_LENGTH_VOX = 4  # 20 mm
SLOT_LENGTH_VOX = 2  # the slot's length, the peg's engaged length: 10 mm
CHAMBER_HEIGHT_VOX = 3  # below the slot: 15 mm
CHAMBER_RELIEF_VOX = 1  # the chamber is this much wider than the slot on every side: 5 mm
WALL_VOX = 1  # the holder's wall around the chamber: 5 mm
HOLDER, PEG = 1, 2  # labels in `calibration_labels`


def _positive(value, name: str) -> float:
    """`value` as a float; InputError naming `name` unless a finite number > 0."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise InputError(f"`{name}` must be a finite number, got {value!r}")
    if not value > 0:
        raise InputError(f"`{name}` must be > 0, got {value!r}")
    return float(value)


def fit_pressure_from_push(
    push_n: float, clamped_area_mm2: float, friction: float = FRICTION
) -> float:
    """The fit pressure (kPa) at which the sim's snug fit takes `push_n` newtons
    to slide a piece with `clamped_area_mm2` of clamped faces (the sim's
    definition: clamped voxel faces x voxel^2) along its free direction:
    p = push / (mu * A), N / mm^2 * 1e3 = kPa. Pass the sim's own `friction`:
    the sim's fit force is mu * p * A, so the same mu gives back the push.
    InputError (naming the parameter) unless every number is finite and > 0."""
    push = _positive(push_n, "push_n")
    area = _positive(clamped_area_mm2, "clamped_area_mm2")
    mu = _positive(friction, "friction")
    return push / (mu * area) * 1e3


def push_from_fit_pressure(
    fit_pressure_kpa: float, clamped_area_mm2: float, friction: float = FRICTION
) -> float:
    """The push (N) that slides a piece with `clamped_area_mm2` of clamped faces
    out of a fit of `fit_pressure_kpa`: mu * p * A, kPa * mm^2 * 1e-3 = N. The
    inverse of `fit_pressure_from_push`; the same input checks."""
    p = _positive(fit_pressure_kpa, "fit_pressure_kpa")
    area = _positive(clamped_area_mm2, "clamped_area_mm2")
    mu = _positive(friction, "friction")
    return mu * p * area * 1e-3


def push_n_from_grams(grams: float) -> float:
    """A kitchen scale's reading (g) as the force pressing on it (N): g x 0.00981."""
    return _positive(grams, "grams") * G_N_PER_GRAM


def calibration_labels() -> np.ndarray:
    """The calibration peg in its holder, as an assembled form: an int32 label
    grid (0 empty, HOLDER, PEG) on the CAL_VOXEL_MM grid, +z up as it stands
    on the scale, the peg filling the slot's whole length (module docstring)."""
    sec, wall, relief = PEG_SECTION_VOX, WALL_VOX, CHAMBER_RELIEF_VOX
    width = sec + 2 * (relief + wall)
    height = CHAMBER_HEIGHT_VOX + SLOT_LENGTH_VOX
    top = CHAMBER_HEIGHT_VOX + PEG_LENGTH_VOX
    g = np.zeros((width, width, max(height, top)), dtype=np.int32)
    g[:, :, :height] = HOLDER
    g[wall : width - wall, wall : width - wall, :CHAMBER_HEIGHT_VOX] = 0  # the chamber
    lo, hi = wall + relief, wall + relief + sec
    g[lo:hi, lo:hi, :] = 0  # the slot, open above and into the chamber
    g[lo:hi, lo:hi, CHAMBER_HEIGHT_VOX:top] = PEG
    return g


def calibration_peg() -> dict:
    """What the calibration print's peg is, as plain data (mm, mm^2, N): its
    size, the slot's length, the holder's and its chamber's size, the direction it is pushed out (`direction`,
    a DIR_NAMES name: it can slide either way along z), its clamped faces and
    area by the sim's definition (`dissect.core.hold`: the weakest set of the
    form with the holder held, which is the peg), and the push at the sim's
    default fit pressure and friction."""
    from .hold import weakest_sets

    weak = [w for w in weakest_sets(calibration_labels(), held=HOLDER) if w.pieces == (PEG,)]
    if not weak or any(w.direction[1] != "z" for w in weak):
        raise AssertionError("the calibration peg must slide along z alone")  # a design bug
    w = next(w for w in weak if w.direction == "-z")
    s = CAL_VOXEL_MM
    area = w.clamped_faces * s**2
    width = PEG_SECTION_VOX + 2 * (CHAMBER_RELIEF_VOX + WALL_VOX)
    chamber = PEG_SECTION_VOX + 2 * CHAMBER_RELIEF_VOX
    return {
        "voxel_size_mm": s,
        "section_mm": [PEG_SECTION_VOX * s] * 2,
        "length_mm": PEG_LENGTH_VOX * s,
        "slot_length_mm": SLOT_LENGTH_VOX * s,
        "holder_size_mm": [width * s, width * s, (CHAMBER_HEIGHT_VOX + SLOT_LENGTH_VOX) * s],
        "chamber_mm": [chamber * s, chamber * s, CHAMBER_HEIGHT_VOX * s],
        "direction": w.direction,
        "clamped_faces": w.clamped_faces,
        "clamped_area_mm2": area,
        "push_n_at_default": push_from_fit_pressure(FIT_PRESSURE_KPA, area),
    }


def calibration_peg_area_mm2() -> float:
    """The clamped area (mm^2) of the calibration print's peg, by the sim's
    definition (module docstring): 400 mm^2, at every clearance of the print."""
    return float(calibration_peg()["clamped_area_mm2"])


def fit_pressure_from_peg_push(push_n: float, friction: float = FRICTION) -> float:
    """The fit pressure (kPa) from the push (N) that slides the calibration peg
    printed at clearance C through its slot: the fit pressure of a puzzle
    printed at C, for the sim run with `friction`. This is what `dissect sim`
    needs to take a measured push in place of a pressure."""
    return fit_pressure_from_push(push_n, calibration_peg_area_mm2(), friction)
