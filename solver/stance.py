"""Does a voxel form stand on a table as one rigid body? (+z up)

A puzzle form can only be as steady as its shape: every equilibrium of its
pieces sums to an equilibrium of the whole (the forces between pieces cancel),
so a load the form cannot stand as ONE rigid body on the table is a load no
dissection of it stands. The static check of `dissect sim`
(dissect.core.statics) under its table loads (dissect.core.protocol,
`static_loads`: gravity, the table's shake up to min(peak, mu) sideways and
its full peak vertically) answers it for the form as a single piece.

The voxelizer uses it to choose among grid placements that are equally
faithful to the mesh (docs/voxelizer.md, "Standing"), and warns when no
placement stands: a chair that a voxel layer leaves on one leg falls over
under its own weight, and a T-rex whose head and tail overhang its feet tips
over at 0.07 g sideways, whatever the cut.

A single rigid body's equilibrium on a floor depends on its shape and the
floor's friction only (forces scale with its weight; the fit does not act), so
the voxel edge is nominal here.
"""

from __future__ import annotations

import numpy as np

from dissect.core.protocol import Protocol, static_loads, table_sideways_g
from dissect.core.statics import StaticCheck

NOMINAL_VOXEL_MM = 8.0  # any size gives the same verdicts for one rigid body


def table_failures(occ: np.ndarray, protocol: Protocol | None = None) -> list[str]:
    """Names of the static check's table loads (e.g. "shake-table-y-") that the
    form `occ` ((nx, ny, nz) bool, +z up) fails as one rigid body standing on
    its lowest layer, under `protocol` (the tests' protocol at its defaults
    when None). Empty when it stands every one of them."""
    p = protocol or Protocol()
    lab = np.asarray(occ, dtype=bool).astype(np.int32)
    if not lab.any():
        return []
    sc = StaticCheck(lab, p.material(NOMINAL_VOXEL_MM))
    loads = static_loads(lab, NOMINAL_VOXEL_MM, p, tests=("shake",))
    return [ld.name for ld in loads if ld.support == "table" and not sc.holds(ld)[0]]


def stance_warning(name: str, failures: list[str]) -> str:
    """The one-line warning for a form that does not stand (`failures` from
    table_failures, not empty)."""
    what = (
        "falls over under its own weight"
        if "shake-table-z-" in failures
        else "tips over or slides under the table's sideways shake"
    )
    return (
        f"{name}: as one rigid body the voxelized form {what} "
        f"(fails {', '.join(failures)}); no puzzle of it can be steady on a table by the "
        f"static check (try another up axis or resolution)"
    )


STANCE_DIRECTIONS = 16  # horizontal directions the support polygon is checked along


def sideways_g(protocol: Protocol | None = None) -> float:
    """The table's sideways load (g) under `protocol` (the tests' protocol at its
    defaults when None), as the static check's table loads use it
    (dissect.core.protocol.table_sideways_g)."""
    return table_sideways_g(protocol or Protocol())


def support_sets(
    occ: np.ndarray, sideways: float, directions: int = STANCE_DIRECTIONS
) -> list[np.ndarray]:
    """What keeps the form `occ` ((nx, ny, nz) bool, +z up) from tipping: for
    each of `directions` horizontal unit vectors u, the voxels of its lowest
    layer (rows of (x, y, z) indices) whose square on the table reaches at
    least `sideways` h beyond the centre of mass along u (h: the centre of
    mass's height above the table, voxels). A form whose kept lowest layer has
    a voxel of every set has a support polygon holding the disc of radius
    `sideways` h around the centre of mass (checked along the directions):
    `sideways` g sideways at the centre of mass does not tip it. The centre of
    mass is the whole form's, deletions aside."""
    vox = np.argwhere(occ)
    if not len(vox):
        return []
    com = vox.mean(0) + 0.5  # voxel centres
    z0 = int(vox[:, 2].min())
    h = com[2] - z0
    feet = vox[vox[:, 2] == z0]
    ang = 2 * np.pi * np.arange(directions) / directions
    u = np.stack([np.cos(ang), np.sin(ang)], 1)
    # the farthest corner of each foot square along u, from the centre of mass
    reach = (feet[:, :2] + 0.5 - com[:2]) @ u.T + 0.5 * np.abs(u).sum(1)
    return [feet[reach[:, k] >= sideways * h] for k in range(directions)]
