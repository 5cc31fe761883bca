"""Steadiness while designing: the static check of both forms as a number to climb.

The planned design's improvement steps (design.planned) judge every candidate
puzzle by the static check of `dissect sim` (dissect.core.statics) under the
loads of the tests' protocol (dissect.core.protocol: held and shaken, on a
shaken table, landing flat on each side onto the blanket): for each form and
load the shortfall max(0, 1 - held / load), summed (`deficit`, 0 when both
forms are steady by the static check). A step re-solves a few pieces around
the group of pieces held worst for its load (`weak_pieces`: the weakest fit in
the hand, or on a table, dissect.core.hold), and is kept when the deficit falls,
or stays and the holes shrink; a form that is steady stays steady.

Units: loads and holds in g; voxel edges in mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.grid import DIR_NAMES, DIR_VECTORS
from dissect.core.hold import hold_g, weakest_sets
from dissect.core.protocol import Protocol, shake_peak_g, static_loads
from dissect.core.statics import StaticCheck

from .state import State


@dataclass(frozen=True)
class Judgement:
    """The static check of a candidate's two forms."""

    deficit: float  # sum over forms and loads of max(0, 1 - held / load): 0 = steady
    failing: tuple[int, ...]  # loads each form fails
    weakest_g: tuple  # each form's weakest fit in the hand (g; None: nothing can slide)

    def keeps(self, other: "Judgement") -> bool:
        """No form that `other` finds steady fails here."""
        return all(f == 0 for f, o in zip(self.failing, other.failing) if o == 0)

    def to_dict(self) -> dict:
        return {
            "deficit": round(self.deficit, 4),
            "failing_loads": list(self.failing),
            "weakest_fit_g": [None if g is None else round(g, 2) for g in self.weakest_g],
        }


def labels_of(state: State, k: int) -> np.ndarray:
    """Form k's label grid (0: no piece) of a design state."""
    return np.where(state.lab[k] > 0, state.lab[k], 0).astype(np.int32)


def weakest_g(lab: np.ndarray, voxel_mm: float, p: Protocol) -> float | None:
    ws = weakest_sets(lab)
    if not ws:
        return None
    return hold_g(ws[0].faces_per_voxel, voxel_mm, p.friction, p.fit_pressure_kpa, p.density_g_cm3)


def _padded(lab: np.ndarray, side: int) -> tuple[np.ndarray, int]:
    """lab with a layer of a new piece (a floor) beyond its extreme layer on
    `side` (a DIR_NAMES index), and that piece's id."""
    ax, sign = side // 2, 1 if side % 2 == 0 else -1
    floor = int(lab.max()) + 1
    widths = [(0, 0)] * 3
    widths[ax] = (0, 1) if sign > 0 else (1, 0)
    g = np.pad(lab, widths)
    idx = [slice(None)] * 3
    idx[ax] = -1 if sign > 0 else 0
    g[tuple(idx)] = floor
    return g, floor


def upper_bounds(lab: np.ndarray, voxel_mm: float, p: Protocol, loads) -> list[float]:
    """An upper bound (g) of the static check's capacity along each load, from
    the weakest fits (max-flows: milliseconds, against the check's linear
    programmes). A set that can slide along d holds at most its fit, so a load
    with a component u.d > 0 along it is held to at most hold(d) / (u.d). Valid
    where nothing but the fit resists a slide along d: every load in the hand
    and the table's vertical load; inf for the table's sideways loads (the
    floor's friction adds to the fit) and the landings (the form may turn, and
    the inertial load of its turn can offset a group's own)."""

    def holds(g, held=None):
        out = {}
        for w in weakest_sets(g, held=held):
            out[w.direction] = hold_g(
                w.faces_per_voxel, voxel_mm, p.friction, p.fit_pressure_kpa, p.density_g_cm3
            )
        return out

    hand = holds(lab)
    cache = {}
    out = []
    for ld in loads:
        u = np.asarray(ld.load_g, float)
        size = float(np.linalg.norm(u))
        u = u / size if size > 0 else u
        if ld.support == "hand":
            w = hand
        elif ld.support == "table":
            if abs(u[0]) > 1e-9 or abs(u[1]) > 1e-9:
                out.append(np.inf)
                continue
            side = DIR_NAMES.index("-z")
            w = cache.setdefault(side, holds(*_padded(lab, side)))
        else:
            out.append(np.inf)
            continue
        bound = np.inf
        for d, name in enumerate(DIR_NAMES):
            c = float(u @ DIR_VECTORS[d])
            if c > 1e-9 and name in w:
                bound = min(bound, w[name] / c)
        out.append(bound)
    return out


REJECTED = None  # judge's answer for a candidate the bounds already rule out


def judge(
    state: State,
    voxel_mm: float,
    p: Protocol,
    reference: Judgement | None = None,
    bounded: bool = True,
) -> Judgement | None:
    """The static check of both forms of `state` at voxels of `voxel_mm`. With
    `reference` (the current puzzle's), a candidate that cannot be kept is
    rejected (None) from the weakest fits alone, before any linear programme:
    one that fails a load of a form `reference` finds steady, or (when
    `bounded`: the deficit must not rise) whose deficit is already above
    `reference`'s by the bounds."""
    forms = [labels_of(state, k) for k in range(len(state.lab))]
    loads = [static_loads(lab, voxel_mm, p) for lab in forms]
    if reference is not None:
        lower = 0.0
        for k, (lab, ls) in enumerate(zip(forms, loads)):
            for ld, b in zip(ls, upper_bounds(lab, voxel_mm, p, ls)):
                size = float(np.linalg.norm(ld.load_g))
                short = max(0.0, 1.0 - min(b, size) / size) if size > 0 else 0.0
                if short > 0 and reference.failing[k] == 0:
                    return REJECTED
                lower += short
        if bounded and lower > reference.deficit + 1e-9:
            return REJECTED
    if reference is not None and reference.deficit == 0:
        # every form steady, and a candidate must stay so: ask only whether
        # each load is carried (feasibility, about half the time of capacities)
        for lab, ls in zip(forms, loads):
            sc = StaticCheck(lab, p.material(voxel_mm))
            if not all(sc.carries(ld) for ld in ls):
                return REJECTED
        weak = [weakest_g(lab, voxel_mm, p) for lab in forms]
        return Judgement(0.0, tuple(0 for _ in forms), tuple(weak))
    deficit, failing, weak = 0.0, [], []
    for lab, ls in zip(forms, loads):
        sc = StaticCheck(lab, p.material(voxel_mm))
        n = 0
        for ld in ls:
            ok, cap = sc.holds(ld)
            size = float(np.linalg.norm(ld.load_g))
            deficit += max(0.0, 1.0 - cap / size) if size > 0 else 0.0
            n += not ok
        failing.append(n)
        weak.append(weakest_g(lab, voxel_mm, p))
    return Judgement(deficit, tuple(failing), tuple(weak))


def weak_pieces(lab: np.ndarray, voxel_mm: float, p: Protocol) -> list[int]:
    """The pieces of the group whose fit holds least for its load: of the
    weakest sets held by the largest piece (the shake in the hand: gravity
    plus the shake's peak) and of those standing on a table (a layer under the
    form held instead: gravity plus the table's peak), the one with the least
    hold over load. Every piece when nothing can slide."""
    a = shake_peak_g(p)

    def g(w):
        return hold_g(w.faces_per_voxel, voxel_mm, p.friction, p.fit_pressure_kpa, p.density_g_cm3)

    best = None
    for w in weakest_sets(lab):
        need = 1.0 + a if w.direction == "-z" else float(np.hypot(1.0, a))
        r = g(w) / need
        if best is None or r < best[0]:
            best = (r, w.pieces)
    table = int(lab.max()) + 1
    padded = np.zeros((lab.shape[0], lab.shape[1], lab.shape[2] + 1), np.int32)
    padded[:, :, 1:] = lab
    padded[:, :, 0] = table
    everything = set(np.unique(lab).tolist()) - {0}
    for w in weakest_sets(padded, held=table):
        if w.direction == "+z" or set(w.pieces) >= everything:
            continue  # lifting off the table, or the whole form sliding on it: no failure
        need = 1.0 + a if w.direction == "-z" else min(a, p.friction)
        r = g(w) / need
        if best is None or r < best[0]:
            best = (r, tuple(q for q in w.pieces if q != table))
    if not best or not best[1]:
        return sorted(set(np.unique(lab).tolist()) - {0})
    return list(best[1])
