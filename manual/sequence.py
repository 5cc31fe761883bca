"""The order of the manual: which piece moves in which step, and how.

A form is built in the reverse of its `disassembly` list: the one piece the
list leaves out goes down first, then each listed piece is inserted against
its removal direction. Reconfiguring from form k to form k+1 takes form k apart
in list order, then builds form k+1 the same way. Directions are the puzzle's
axis names (+x -x +y -y +z -z, +z up); all geometry stays in voxel units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dissect.core.errors import InputError
from dissect.core.grid import DIR_INDEX, DIR_NAMES, opposite
from dissect.core.puzzle import Puzzle


@dataclass(frozen=True)
class Move:
    """One step of the manual: `piece` is placed, inserted or removed in form `form`.

    `removal` is the piece's removal direction from the form's disassembly list
    (None for the first piece of a build); `motion` is the direction the piece
    travels in this step (insertion = opposite of removal). `present` are the
    pieces in the form besides `piece` at that moment (already placed, or
    still there)."""

    kind: str  # "place" | "insert" | "remove"
    form: int  # index into puzzle.forms
    piece: int
    removal: str | None
    present: tuple[int, ...]
    number: int  # 1-based within its section
    of: int  # steps in the section

    @property
    def motion(self) -> str | None:
        if self.removal is None:
            return None
        if self.kind == "remove":
            return self.removal
        return DIR_NAMES[opposite(DIR_INDEX[self.removal])]


@dataclass(frozen=True)
class Section:
    kind: str  # "build" | "takeapart"
    form: int
    moves: tuple[Move, ...]


def form_pieces(labels: np.ndarray) -> list[int]:
    """Piece ids present in a labelled grid, ascending."""
    return sorted(int(v) for v in np.unique(labels) if v > 0)


def _checked_order(form, present: list[int]) -> tuple[list[tuple[int, str]], int]:
    """The disassembly list as (piece, direction) plus the unlisted piece;
    InputError when the list cannot drive a manual (the checker explains more)."""
    listed = [(s.piece, s.direction) for s in form.disassembly]
    ids = [p for p, _ in listed]
    if len(set(ids)) != len(ids):
        dup = next(p for p in ids if ids.count(p) > 1)
        raise InputError(f"form {form.name!r}: the disassembly list names piece {dup} twice")
    absent = [p for p in ids if p not in present]
    if absent:
        raise InputError(
            f"form {form.name!r}: the disassembly list names piece {absent[0]}, "
            "which is not in the form"
        )
    rest = [p for p in present if p not in ids]
    if len(rest) != 1:
        raise InputError(
            f"form {form.name!r}: the disassembly list covers {len(ids)} of "
            f"{len(present)} pieces; a manual needs all but one "
            "(see `dissect verify`)"
        )
    return listed, rest[0]


def build_section(form, k: int) -> Section:
    present = form_pieces(form.labels)
    listed, base = _checked_order(form, present)
    n = len(present)
    moves = [Move("place", k, base, None, (), 1, n)]
    placed = [base]
    for j, (pid, d) in enumerate(reversed(listed)):
        moves.append(Move("insert", k, pid, d, tuple(placed), j + 2, n))
        placed.append(pid)
    return Section("build", k, tuple(moves))


def takeapart_section(form, k: int) -> Section:
    present = form_pieces(form.labels)
    listed, _ = _checked_order(form, present)
    left = list(present)
    moves = []
    for j, (pid, d) in enumerate(listed):
        left.remove(pid)
        moves.append(Move("remove", k, pid, d, tuple(left), j + 1, len(listed)))
    return Section("takeapart", k, tuple(moves))


def plan(puzzle: Puzzle) -> list[Section]:
    """Build form 1; then for each further form: take the previous one apart
    and build it. Raises InputError for a disassembly list that does not
    cover all pieces but one."""
    sections = [build_section(puzzle.forms[0], 0)]
    for k in range(1, len(puzzle.forms)):
        sections.append(takeapart_section(puzzle.forms[k - 1], k - 1))
        sections.append(build_section(puzzle.forms[k], k))
    # a one-piece form has nothing to take apart
    return [s for s in sections if s.moves]
