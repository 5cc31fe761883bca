"""Steadiness while designing a planar (2D) puzzle: the snug fit's hold of every
group that can slide in the plane, as a number for the planned design to climb
(design.planned's improvement steps, as design.steadiness is for spatial puzzles).

A planar puzzle lies on a table that is shaken and tilted (sim/planar.py). Its
tiles rest on the table, so the static check on a table holds by the table's
friction alone (each tile's own), and says nothing; what parts a sliding form in
the simulator is a group that can slide in the plane with no clamped face to hold
it (dissect.core.hold). So, per form and per in-plane direction d, the weakest set
that can slide along d (`weakest_sets`, its clamped faces per voxel) must hold
NEED_G = sin(tilt) with its fit alone (`hold_g`: as if the table let go of it, the
downhill pull of the tilt test): shortfall max(0, 1 - hold / NEED_G), summed over
both forms and the four directions (`deficit`, 0 = every group held).
Units: g; voxel edges in mm.
"""

from __future__ import annotations

import numpy as np

from dissect.core.grid import DIR_NAMES
from dissect.core.hold import hold_g, weakest_sets
from dissect.core.planar import PLANAR_DIRS, TILT_DEG
from dissect.core.protocol import Protocol

from .state import State
from .steadiness import Judgement, labels_of

NEED_G = float(np.sin(np.radians(TILT_DEG)))
IN_PLANE = {DIR_NAMES[d] for d in PLANAR_DIRS}


def holds(lab: np.ndarray, voxel_mm: float, p: Protocol) -> list[tuple[float, tuple]]:
    """(hold g, pieces) of the weakest set sliding along each in-plane direction."""
    out = []
    for w in weakest_sets(lab):
        if w.direction in IN_PLANE:
            g = hold_g(w.faces_per_voxel, voxel_mm, p.friction, p.fit_pressure_kpa, p.density_g_cm3)
            out.append((float(g), tuple(w.pieces)))
    return out


def judge(state: State, voxel_mm: float, p: Protocol, reference=None) -> Judgement:
    """The planar hold of both forms of `state` (module docstring); `reference`
    is accepted for design.planned's interface (nothing is ruled out early)."""
    deficit, failing, weakest = 0.0, [], []
    for k in range(len(state.lab)):
        hs = holds(labels_of(state, k), voxel_mm, p)
        short = [max(0.0, 1.0 - min(g, NEED_G) / NEED_G) for g, _ in hs]
        deficit += sum(short)
        failing.append(sum(s > 0 for s in short))
        weakest.append(min((g for g, _ in hs), default=None))
    return Judgement(deficit, tuple(failing), tuple(weakest))


def weak_pieces(lab: np.ndarray, voxel_mm: float, p: Protocol) -> list[int]:
    """The pieces of the in-plane group held least (every piece when none can slide)."""
    hs = holds(lab, voxel_mm, p)
    if not hs:
        return sorted(set(np.unique(lab).tolist()) - {0})
    return list(min(hs)[1])


def steadiness(voxel_mm: float, slack: float):
    """design.planned.Steadiness for a planar design."""
    from .planned import Steadiness

    proto = Protocol()
    return Steadiness(
        # `bounded` (planned.solve's early rule-out) has nothing to bound here
        judge=lambda state, ref=None, bounded=True: judge(state, voxel_mm, proto, ref),
        weak=lambda state, k: weak_pieces(labels_of(state, k), voxel_mm, proto),
        slack=slack,
    )
