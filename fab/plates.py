"""Build plates: which pieces fit the printer and how they share its bed.

Each oriented piece's footprint (its bounding rectangle on the bed, mm) is
packed with rectpack (maximal rectangles, best short side fit, 90-degree
turns allowed) onto as few plates as it takes. Every footprint is grown by
the spacing and every plate by the same amount, so two pieces are at least
`spacing_mm` apart and all stay inside the bed minus its edge margin. Each
plate's layout is then centred on the bed. Footprints are packed in integer
units of 0.01 mm, rounded up, so rounding can only add space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SPACING_MM = 5.0
_UNIT = 100  # rectpack works best in integers: 0.01 mm


@dataclass
class Slot:
    plate: int  # 1-based plate number
    x_mm: float  # footprint's minimum corner on the bed
    y_mm: float
    turned: bool  # footprint turned 90 degrees about +z


def fits(size_mm, usable_xy, height_mm: float) -> bool:
    """Does a box of size (x, y, z) fit the bed (either way round) and height?"""
    x, y, z = size_mm
    bx, by = usable_xy
    return z <= height_mm + 1e-9 and (
        (x <= bx + 1e-9 and y <= by + 1e-9) or (y <= bx + 1e-9 and x <= by + 1e-9)
    )


def largest_fitting_voxel_size(
    extents_vox, usable_xy, height_mm: float, clearance_mm: float
) -> float:
    """The largest voxel size (mm, rounded down to 0.1 mm) at which a piece of
    extents (a, b, c) voxels fits in some axis orientation: a piece spans
    n * s - clearance along an axis of n voxels."""
    import itertools

    best = 0.0
    limits = (usable_xy[0], usable_xy[1], height_mm)
    for perm in itertools.permutations(range(3)):
        s = min((limits[i] + clearance_mm) / extents_vox[perm[i]] for i in range(3))
        best = max(best, s)
    return math.floor(best * 10 + 1e-9) / 10


def _units(mm: float) -> int:
    return int(math.ceil(mm * _UNIT - 1e-6))


def pack(
    footprints: list[tuple[float, float]], usable_xy, spacing_mm: float = SPACING_MM
) -> list[Slot]:
    """Place footprints (x, y) mm on as few plates as rectpack finds; each
    must fit the usable bed on its own (checked before). Returns one Slot per
    footprint, in input order, positions relative to the usable bed's corner
    before centring (see `centre`)."""
    try:
        from rectpack import SORT_AREA, MaxRectsBssf, PackingBin, PackingMode, newPacker
    except ImportError:
        from dissect.core.errors import RunFailure

        raise RunFailure(
            "the plate packer needs the rectpack package: pip install rectpack"
        ) from None

    packer = newPacker(
        mode=PackingMode.Offline,
        bin_algo=PackingBin.BBF,
        pack_algo=MaxRectsBssf,
        sort_algo=SORT_AREA,
        rotation=True,
    )
    grow = _units(spacing_mm)
    for i, (w, h) in enumerate(footprints):
        packer.add_rect(_units(w) + grow, _units(h) + grow, rid=i)
    bw, bh = (
        int(math.floor(usable_xy[0] * _UNIT)) + grow,
        int(math.floor(usable_xy[1] * _UNIT)) + grow,
    )
    packer.add_bin(bw, bh, count=max(1, len(footprints)))
    packer.pack()
    slots: list[Slot | None] = [None] * len(footprints)
    for b, x, y, w, h, rid in packer.rect_list():
        W0 = _units(footprints[rid][0]) + grow
        slots[rid] = Slot(b + 1, x / _UNIT, y / _UNIT, bool(w != W0))
    if any(s is None for s in slots):
        missing = [i for i, s in enumerate(slots) if s is None]
        raise AssertionError(f"rectpack left footprints {missing} unplaced")
    # rectpack numbers bins in the order it opened them; renumber densely
    order = sorted({s.plate for s in slots})
    renum = {p: k + 1 for k, p in enumerate(order)}
    for s in slots:
        s.plate = renum[s.plate]
    return slots


def centre(slots: list[Slot], sizes: list[tuple[float, float]], bed_xy) -> list[Slot]:
    """Shift each plate's layout so its bounding box is centred on the bed
    (bed_xy: full bed size, mm; a layout inside the margins stays inside
    them). `sizes` are the footprints as placed (after any turn)."""
    out = []
    for plate in sorted({s.plate for s in slots}):
        idx = [i for i, s in enumerate(slots) if s.plate == plate]
        lo_x = min(slots[i].x_mm for i in idx)
        lo_y = min(slots[i].y_mm for i in idx)
        hi_x = max(slots[i].x_mm + sizes[i][0] for i in idx)
        hi_y = max(slots[i].y_mm + sizes[i][1] for i in idx)
        dx = (bed_xy[0] - (hi_x - lo_x)) / 2 - lo_x
        dy = (bed_xy[1] - (hi_y - lo_y)) / 2 - lo_y
        for i in idx:
            out.append(
                (
                    i,
                    Slot(
                        plate,
                        round(slots[i].x_mm + dx, 3),
                        round(slots[i].y_mm + dy, 3),
                        slots[i].turned,
                    ),
                )
            )
    out.sort(key=lambda t: t[0])
    return [s for _, s in out]
