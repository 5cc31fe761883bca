"""How many ways do the pieces go together? Every assembly of each form, found by SAT.

    count_puzzle(puzzle, CountParams(...)) -> {"parameters", "solver", "forms": [...]}
    count_form(labels, pieces, time_limit_s=..., name=...) -> one form's count

An assembly of a form is a placement of every piece (one of its 24 proper
rotations and a translation) that fills the form's voxels exactly: an exact
cover. The formula has one literal per placement of a piece inside the form,
exactly one placement per piece (exactly k of them for k congruent pieces)
and exactly one placement over every voxel of the form. CaDiCaL
(`dissect.solver.sat.SOLVER`) gives one assembly at a time; each is then
blocked together with its images under the form's own rotations (those that
map the form's voxels onto themselves), so that an assembly and the same
assembly turned around are counted once. The search also breaks the form's
symmetry as BurrTools does: one piece (of those without a congruent twin,
the one left with the fewest) may take only one placement of each orbit of
its placements under the form's rotations; every assembly has an image that
places it so, and the formula's search space shrinks by up to the number of
those rotations (the Soma cube's 480 assemblies, up to rotation: 41 s CPU
without it, 1.5 s with it; docs/export.md). The designed assembly is blocked
first: the count is 1 + the assemblies found after it, and a count of 1 with
the search complete means the designed assembly is the only one (`unique`).

What is counted, and why:
- Pieces turn but are never mirrored: they are printed solids (BurrTools, the
  puzzle designers' tool, likewise places pieces in their 24 rotations only).
- Congruent pieces (equal under some rotation) are interchangeable: two
  assemblies that differ only by swapping them are one assembly, as a
  puzzler sees it (the engraved ids aside). BurrTools, given one shape per
  piece as `dissect export` writes them, counts each such swap again.
- Geometry only: an assembly counts whether or not it can be put together.
  `come_apart` says how many of the assemblies found come apart one piece at
  a time along straight lines (puzzle.json's model of a disassembly:
  dissect.core.blocking.greedy_disassembly finds such an order iff one
  exists); BurrTools' "solutions" also allow groups and moves of finite
  length, so its count of solutions is at least this one.
- The time limit is each form's, read between solver calls of
  CHUNK_CONFLICTS conflicts (CaDiCaL cannot be interrupted within one through
  python-sat), so a search may run on by about one call (1 to 3 s on the demo's box).
  A search that ends within
  it gives the same count on every machine; one stopped by it says "at least
  N", and N then depends on the machine's speed.

Plain data in and out: a puzzle (dissect.core.puzzle.Puzzle), or a label
grid and the pieces' voxels, in; a dict out (report.json's `count`, what
`dissect count --json` prints). Seconds are wall-clock seconds.
"""

from __future__ import annotations

import time

import numpy as np

from dissect.core.blocking import greedy_disassembly
from dissect.core.errors import InputError
from dissect.core.grid import ROTATIONS

from .countparams import CountParams
from .sat import SOLVER

# conflicts per solver call between clock readings: an exact cover's conflicts are slow
# (about 1 ms each on the demo's box, several on a loaded machine), so fewer than the other searches' CHUNK_CONFLICTS
CHUNK_CONFLICTS = 1000

PAIRWISE_MAX = 6  # at-most-one over this many literals or fewer: pairwise clauses


def normalized(voxels) -> np.ndarray:
    """The voxels moved to a minimum corner of 0, rows sorted (x, then y, then z)."""
    v = np.asarray(voxels, dtype=np.int64).reshape(-1, 3)
    v = v - v.min(0)
    return v[np.lexsort(v.T[::-1])]


def orientations(voxels) -> list[np.ndarray]:
    """The distinct orientations of a piece under the 24 proper rotations
    (dissect.core.grid.ROTATIONS, in their order), each `normalized`."""
    seen: dict[bytes, np.ndarray] = {}
    for R in ROTATIONS:
        o = normalized(np.asarray(voxels, dtype=np.int64) @ R.T)
        seen.setdefault(o.tobytes(), o)
    return list(seen.values())


def shape_key(voxels) -> tuple:
    """The same for congruent pieces (equal under a proper rotation), different otherwise."""
    return min(tuple(map(tuple, o.tolist())) for o in orientations(voxels))


def form_symmetries(filled: np.ndarray) -> list[np.ndarray]:
    """The form's own rotations: for each of the 24 that maps the filled
    voxels onto themselves (after a translation), the permutation of the
    voxels it makes (perm[i] = index of the image of voxel i, voxels indexed
    in C order). The identity comes first."""
    cells = np.argwhere(filled)
    index = np.full(filled.shape, -1, dtype=np.int64)
    index[tuple(cells.T)] = np.arange(len(cells))
    lo, dims = cells.min(0), np.array(filled.shape)
    perms = []
    for R in ROTATIONS:
        q = cells @ R.T
        q = q - q.min(0) + lo
        if (q >= dims).any() or not filled[tuple(q.T)].all():
            continue
        perms.append(index[tuple(q.T)])
    return perms


def _placements(filled: np.ndarray, index: np.ndarray, orients) -> list[tuple[int, ...]]:
    """Every placement of the orientations inside the filled voxels, as the
    sorted voxel indices it covers (orientation order, then translations in C order)."""
    dims = np.array(filled.shape)
    out = []
    for o in orients:
        room = dims - (o.max(0) + 1) + 1
        if (room <= 0).any():
            continue
        ok = np.ones(tuple(room), dtype=bool)
        for a, b, c in o.tolist():
            ok &= filled[a : a + room[0], b : b + room[1], c : c + room[2]]
        for t in np.argwhere(ok):
            out.append(tuple(sorted(index[tuple((o + t).T)].tolist())))
    return out


def summary_line(rep: dict) -> str:
    """One line for a form's count (count_form's dict), as `dissect count` prints it."""
    extra = [f"{rep['come_apart']} of {rep['assemblies']} come apart one piece at a time"]
    if rep["congruent"]:
        extra.append(
            "congruent pieces " + "; ".join(", ".join(map(str, c)) for c in rep["congruent"])
        )
    if rep["symmetries"] > 1:
        extra.append(f"the form has {rep['symmetries']} rotations of its own")
    return f"{rep['form']}: {rep['verdict']} ({'; '.join(extra)}; {rep['seconds']:.1f} s)"


def verdict(assemblies: int, complete: bool, seconds: float) -> str:
    """`unique`, `N solutions`, or `at least N, search stopped at T s`."""
    if not complete:
        return f"at least {assemblies}, search stopped at {seconds:.1f} s"
    return "unique" if assemblies == 1 else f"{assemblies} solutions"


class _Formula:
    """The exact cover of one form: placement literals 1..n, then auxiliaries."""

    def __init__(self, filled: np.ndarray, pieces: dict[int, np.ndarray], name: str):
        self.cells = np.argwhere(filled)
        self.index = np.full(filled.shape, -1, dtype=np.int64)
        self.index[tuple(self.cells.T)] = np.arange(len(self.cells))
        need = sum(len(v) for v in pieces.values())
        if need != len(self.cells):
            raise InputError(
                f"form {name!r} has {len(self.cells)} voxels and the pieces {need}: "
                "no assembly can fill it"
            )
        groups: dict[tuple, list[int]] = {}
        for pid in sorted(pieces):
            groups.setdefault(shape_key(pieces[pid]), []).append(pid)
        self.classes = sorted(groups.values())  # ids of congruent pieces, by first id
        self.class_of = {pid: c for c, ids in enumerate(self.classes) for pid in ids}
        self.lit: dict[tuple[int, tuple[int, ...]], int] = {}
        self.covers: list[tuple[int, ...]] = []  # literal - 1 -> voxel indices
        self.kind: list[int] = []  # literal - 1 -> class
        for c, ids in enumerate(self.classes):
            for cov in _placements(filled, self.index, orientations(pieces[ids[0]])):
                self.lit[(c, cov)] = len(self.covers) + 1
                self.covers.append(cov)
                self.kind.append(c)
        self.n = len(self.covers)
        self.top = self.n
        self.clauses: list[list[int]] = []
        for c, ids in enumerate(self.classes):
            self._exactly([i + 1 for i in range(self.n) if self.kind[i] == c], len(ids))
        over: list[list[int]] = [[] for _ in range(len(self.cells))]
        for i, cov in enumerate(self.covers):
            for v in cov:
                over[v].append(i + 1)
        for lits in over:
            self._exactly(lits, 1)

    def _exactly(self, lits: list[int], k: int) -> None:
        from pysat.card import CardEnc, EncType

        if k == 1:
            self.clauses.append(list(lits))
            if len(lits) <= PAIRWISE_MAX:
                self.clauses += [[-a, -b] for j, a in enumerate(lits) for b in lits[j + 1 :]]
                return
            enc = CardEnc.atmost(lits, bound=1, top_id=self.top, encoding=EncType.seqcounter)
        else:
            enc = CardEnc.equals(lits, bound=k, top_id=self.top, encoding=EncType.seqcounter)
        self.top = max(self.top, enc.nv)
        self.clauses += enc.clauses

    def designed(self, labels: np.ndarray, name: str) -> list[int]:
        """The literals of the form's own assembly (its labels)."""
        out = []
        for pid in sorted(self.class_of):
            cov = tuple(sorted(self.index[labels == pid].tolist()))
            lit = self.lit.get((self.class_of[pid], cov))
            if lit is None:
                raise InputError(
                    f"form {name!r}: the voxels labelled {pid} are not a placement of piece {pid}"
                )
            out.append(lit)
        return sorted(out)

    def image(self, lit: int, perm: np.ndarray) -> int:
        """The placement literal `lit` turned by the rotation `perm` (one of the form's)."""
        cov = tuple(sorted(perm[list(self.covers[lit - 1])].tolist()))
        return self.lit[(self.kind[lit - 1], cov)]

    def symmetry_breaker(self, perms: list[np.ndarray]) -> tuple[int | None, list[int]]:
        """(the piece, its literals to forbid): of the pieces with no congruent
        twin, the one left with the fewest placements when only the first
        (lowest literal) of each orbit under `perms` is kept; (None, []) when the
        form has no rotation of its own but the identity."""
        best: tuple[int, int | None, list[int]] = (self.n + 1, None, [])
        if len(perms) < 2:
            return None, []
        for c, ids in enumerate(self.classes):
            if len(ids) != 1:
                continue
            lits = [i + 1 for i in range(self.n) if self.kind[i] == c]
            drop = [v for v in lits if min(self.image(v, p) for p in perms) != v]
            if len(lits) - len(drop) < best[0]:
                best = (len(lits) - len(drop), ids[0], drop)
        return best[1], best[2]

    def images(self, chosen: list[int], perms: list[np.ndarray]) -> set[tuple[int, ...]]:
        """The assembly `chosen` (literals) turned by each of the form's rotations."""
        out = set()
        for perm in perms:
            out.add(tuple(sorted(self.image(lit, perm) for lit in chosen)))
        return out

    def labels(self, chosen: list[int], shape) -> np.ndarray:
        """The label grid of an assembly (congruent pieces take their ids in literal order)."""
        lab = np.zeros(shape, dtype=np.int32)
        free = [list(ids) for ids in self.classes]
        for lit in sorted(chosen):
            pid = free[self.kind[lit - 1]].pop(0)
            lab[tuple(self.cells[list(self.covers[lit - 1])].T)] = pid
        return lab


def count_form(
    labels: np.ndarray, pieces: dict[int, np.ndarray], *, time_limit_s: float, name: str = ""
) -> dict:
    """Every assembly of `pieces` ({id: local voxels (n, 3)}) into the voxels of
    `labels` (the form: piece id per voxel, 0 empty), up to the form's own
    rotations, searching at most `time_limit_s` seconds. Returns {"form",
    "assemblies" (the designed one included), "complete" (the search ended
    before the time limit), "unique" (None when not complete and nothing
    else found), "verdict", "come_apart", "symmetries" (the form's own
    rotations, the identity included), "placements", "symmetry_breaker" (the
    piece whose placements break the form's symmetry, None for none),
    "congruent" (ids of interchangeable pieces), "seconds"}."""
    from pysat.solvers import Solver

    t0 = time.perf_counter()
    labels = np.asarray(labels)
    filled = labels > 0
    f = _Formula(filled, pieces, name)
    perms = form_symmetries(filled)
    designed = f.designed(labels, name)
    ids = sorted(pieces)
    found, apart, complete = 1, int(greedy_disassembly(labels, ids) is not None), False
    breaker, forbid = f.symmetry_breaker(perms)
    with Solver(name=SOLVER, bootstrap_with=f.clauses) as s:
        for v in forbid:
            s.add_clause([-v])
        for img in f.images(designed, perms):
            s.add_clause([-v for v in img])
        while time.perf_counter() - t0 < time_limit_s:
            s.conf_budget(CHUNK_CONFLICTS)
            res = s.solve_limited()
            if res is None:
                continue
            if res is False:
                complete = True
                break
            model = s.get_model()
            chosen = [v for v in model[: f.n] if v > 0]
            found += 1
            apart += greedy_disassembly(f.labels(chosen, labels.shape), ids) is not None
            for img in f.images(chosen, perms):
                s.add_clause([-v for v in img])
    seconds = time.perf_counter() - t0
    return {
        "form": name,
        "assemblies": found,
        "complete": complete,
        "unique": (found == 1) if complete or found > 1 else None,
        "verdict": verdict(found, complete, seconds),
        "come_apart": apart,
        "symmetries": len(perms),
        "placements": f.n,
        "symmetry_breaker": breaker,
        "congruent": [ids for ids in f.classes if len(ids) > 1],
        "seconds": round(seconds, 3),
    }


def count_puzzle(puzzle, params: CountParams | None = None, *, progress=None) -> dict:
    """The count of every form of `puzzle` (a dissect.core.puzzle.Puzzle), each
    searching at most params.count_time_limit_s seconds. progress(done,
    total, note) after each form. Returns report.json's `count`:
    {"parameters": {"count_time_limit_s", "mirror_images": false},
    "solver", "forms": [count_form's dict per form]}."""
    params = params or CountParams()
    pieces = {p.id: p.voxels for p in puzzle.pieces}
    forms = []
    for k, form in enumerate(puzzle.forms):
        rep = count_form(
            form.labels, pieces, time_limit_s=params.count_time_limit_s, name=form.name
        )
        forms.append(rep)
        if progress is not None:
            progress(k + 1, len(puzzle.forms), f"{form.name}: {rep['verdict']}")
    return {
        "parameters": {"count_time_limit_s": params.count_time_limit_s, "mirror_images": False},
        "solver": SOLVER,
        "forms": forms,
    }
