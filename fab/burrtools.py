"""A puzzle as a BurrTools file (.xmpuzzle), so that BurrTools' solver and viewer can open it.

    xmpuzzle_bytes(puzzle, source="") -> bytes   gzip-compressed XML, as BurrTools writes it

The format, as BurrTools' own source reads and writes it (github
burr-tools/burr-tools, src/lib: puzzle.cpp, voxel.cpp, voxel_0.cpp,
problem.cpp, solution.cpp, assembly.cpp, disassembly.cpp):

- `<puzzle version="2">` holds `<gridType type="0"/>` (cubes), `<colors/>`,
  `<shapes>`, `<problems>` and a `<comment>`.
- A shape is `<voxel x="X" y="Y" z="Z" type="0">` with one character per
  voxel, `#` filled and `_` empty, x fastest, then y, then z (voxel (x, y, z)
  is character x + X (y + Y z)). Shapes 0..m-1 are the pieces in id order
  (their voxels in puzzle.json's piece coordinates), then one shape per form:
  its filled voxels.
- One `<problem>` per form: every piece once (`<shape id="i" count="1"/>`),
  the form's shape as the `<result>`, and one `<solution>`: the designed
  assembly and its disassembly. `state="0"`: BurrTools' own solver has not
  run on it (it counts nothing here; `dissect count` does).
- An assembly is "x y z t" per piece. t (0..23) numbers BurrTools' rotation
  matrices M for cubes (new = M @ old; `ROTATIONS` below: M[4a + b] = B[a]
  Rx^b, Rx the quarter turn about +x and B = identity, quarter turns of 270,
  180 and 90 degrees about +y, of 90 and 270 degrees about +z; checked entry
  by entry against tabs_0/rotmatrix.inc). BurrTools turns a shape about its
  hotspot, the voxel (0, 0, 0) of its box unless a file says otherwise, and
  (x, y, z) is where the hotspot lands: the shape fills M v + (x, y, z) for
  each of its voxels v, which is puzzle.json's placement R v + t with M = R.
- A disassembly is a tree of `<separation>`s: `<pieces>` lists the pieces
  still together (by their place in the assembly), each `<state>` their
  positions (`<dx>`, `<dy>`, `<dz>`: the assembly's x y z, moved by the steps
  so far), and a piece is removed when it is more than 10000 units away:
  BurrTools writes its position plus 30000 along the way it leaves. The
  pieces left continue in a `<separation type="left">` (a removed group of
  more than one piece would go in `type="removed"`; here one piece leaves at
  a time). puzzle.json's disassembly is exactly such a sequence: each step
  moves one piece straight out, so a separation has two states, before and
  after its piece leaves.

The bytes depend only on the puzzle (and `source`): the gzip header carries
no time and no file name. Plain data in, bytes out; no geometry library.
"""

from __future__ import annotations

import gzip
import re

import numpy as np

from dissect.core.grid import DIR_INDEX, DIR_VECTORS
from dissect.core.puzzle import Puzzle

AWAY = 30000  # how far BurrTools moves a removed piece (it reads > 10000 as removed)


def _quarter(axis: int, k: int) -> np.ndarray:
    """k quarter turns about axis 0, 1 or 2 (x, y, z), counter-clockwise seen from its + end."""
    c, s = ((1, 0), (0, 1), (-1, 0), (0, -1))[k % 4]
    i, j = (axis + 1) % 3, (axis + 2) % 3  # (y, z), (z, x), (x, y): the turn takes i to j
    m = np.eye(3, dtype=np.int64)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def _burrtools_rotations() -> np.ndarray:
    bases = [
        np.eye(3, dtype=np.int64),
        _quarter(1, 3),
        _quarter(1, 2),
        _quarter(1, 1),
        _quarter(2, 1),
        _quarter(2, 3),
    ]
    return np.array(
        [b @ np.linalg.matrix_power(_quarter(0, 1), k) for b in bases for k in range(4)]
    )


ROTATIONS = _burrtools_rotations()  # (24, 3, 3): BurrTools' transformation t is ROTATIONS[t]


def transformation(rotation) -> int:
    """BurrTools' number (0..23) of a proper axis rotation matrix."""
    R = np.asarray(rotation, dtype=np.int64)
    hit = np.flatnonzero((ROTATIONS == R).all(axis=(1, 2)))
    if len(hit) != 1:
        raise ValueError(f"not a proper axis rotation: {R.tolist()}")
    return int(hit[0])


def voxel_string(occupied: np.ndarray) -> str:
    """A boolean (X, Y, Z) grid as BurrTools' voxel text: x fastest, then y, then z."""
    return "".join("#" if v else "_" for v in np.asarray(occupied, bool).ravel(order="F"))


def _piece_grid(voxels: np.ndarray) -> np.ndarray:
    v = np.asarray(voxels, dtype=np.int64)
    grid = np.zeros(tuple(v.max(0) + 1), dtype=bool)
    grid[tuple(v.T)] = True
    return grid


class _Writer:
    """BurrTools' XML layout: two spaces per level, text content on the tag's line."""

    def __init__(self):
        self.lines = ['<?xml version="1.0"?>']
        self.depth = 0

    @staticmethod
    def _attrs(attrs: dict) -> str:
        return "".join(f' {k}="{_escape(str(v))}"' for k, v in attrs.items())

    def open(self, tag: str, **attrs) -> None:
        self.lines.append("  " * self.depth + f"<{tag}{self._attrs(attrs)}>")
        self.depth += 1

    def close(self, tag: str) -> None:
        self.depth -= 1
        self.lines.append("  " * self.depth + f"</{tag}>")

    def leaf(self, tag: str, text: str | None = None, **attrs) -> None:
        pad = "  " * self.depth
        if text is None or text == "":
            self.lines.append(f"{pad}<{tag}{self._attrs(attrs)}/>")
        else:
            self.lines.append(f"{pad}<{tag}{self._attrs(attrs)}>{_escape(text)}</{tag}>")

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


def _escape(text: str) -> str:
    """The five entities BurrTools' parser knows (tools/xml.cpp)."""
    for a, b in (("&", "&amp;"), ("<", "&lt;"), (">", "&gt;"), ('"', "&quot;"), ("'", "&apos;")):
        text = text.replace(a, b)
    return text


def _separation(w: _Writer, order: list[int], steps, positions: dict[int, np.ndarray], sep_type):
    """The separation of pieces `order` (assembly indices) taken apart by `steps`
    ((index, direction vector) each), nested as BurrTools nests them."""
    idx, d = steps[0]
    w.open("separation", **({"type": sep_type} if sep_type else {}))
    w.leaf("pieces", " ".join(map(str, order)), count=len(order))
    before = np.array([positions[i] for i in order])
    after = before.copy()
    after[order.index(idx)] += AWAY * np.asarray(d)
    for state in (before, after):
        w.open("state")
        for axis, tag in enumerate(("dx", "dy", "dz")):
            w.leaf(tag, " ".join(str(int(v)) for v in state[:, axis]))
        w.close("state")
    rest = [i for i in order if i != idx]
    if len(rest) > 1:
        _separation(w, rest, steps[1:], positions, "left")
    w.close("separation")


def xml_text(puzzle: Puzzle, source: str = "") -> str:
    """The BurrTools XML of `puzzle` (see the module doc); `source` names the
    puzzle file in the comment."""
    from dissect import __version__

    pieces = sorted(puzzle.pieces, key=lambda p: p.id)
    place = {p.id: i for i, p in enumerate(pieces)}
    w = _Writer()
    w.open("puzzle", version=2)
    w.leaf("gridType", type=0)
    w.leaf("colors")
    w.open("shapes")
    for p in pieces:
        g = _piece_grid(p.voxels)
        w.leaf("voxel", voxel_string(g), x=g.shape[0], y=g.shape[1], z=g.shape[2],
               name=f"piece {p.id}", type=0)  # fmt: skip
    for f in puzzle.forms:
        X, Y, Z = f.dims
        w.leaf("voxel", voxel_string(f.labels > 0), x=X, y=Y, z=Z, name=f.name, type=0)
    w.close("shapes")
    w.open("problems")
    for k, f in enumerate(puzzle.forms):
        w.open("problem", name=f.name, state=0)
        w.open("shapes")
        for i in range(len(pieces)):
            w.leaf("shape", id=i, count=1)
        w.close("shapes")
        w.leaf("result", id=len(pieces) + k)
        w.leaf("bitmap")
        w.open("solutions")
        w.open("solution")
        positions, words = {}, []
        for i, p in enumerate(pieces):
            pl = p.placements[k]
            positions[i] = np.asarray(pl.translation, dtype=np.int64)
            x, y, z = (int(v) for v in pl.translation)
            words.append(f"{x} {y} {z} {transformation(pl.rotation)}")
        w.leaf("assembly", " ".join(words))
        steps = [(place[s.piece], DIR_VECTORS[DIR_INDEX[s.direction]]) for s in f.disassembly]
        if steps:
            _separation(w, list(range(len(pieces))), steps, positions, None)
        w.close("solution")
        w.close("solutions")
        w.close("problem")
    w.close("problems")
    comment = (
        f"Exported by dissect {__version__}"
        + (f" from {source}" if source else "")
        + f": {len(pieces)} pieces (shapes 0..{len(pieces) - 1} are pieces "
        f"{pieces[0].id}..{pieces[-1].id}), one problem per form with its designed assembly "
        f"and disassembly; voxel {puzzle.voxel_size_mm:g} mm."
    )
    w.leaf("comment", comment)
    w.close("puzzle")
    return w.text()


def xmpuzzle_bytes(puzzle: Puzzle, source: str = "") -> bytes:
    """The .xmpuzzle file of `puzzle`: `xml_text` gzip-compressed (BurrTools
    reads it through zlib), with no time or name in the gzip header."""
    return gzip.compress(xml_text(puzzle, source).encode("utf-8"), compresslevel=9, mtime=0)


def burrtxt_assemblies(text: str, dims, ids=None) -> list[np.ndarray]:
    """The assemblies that BurrTools' command-line solver printed (`burrTxt -s`,
    lib/print.cpp: per assembly a border line of one `+---+` box per z layer,
    then a row per y, each with the layer's x characters between `!`s; piece
    i of the problem is the letter chr(ord('a') + i), empty is a space), as
    (X, Y, Z) grids of piece numbers 1 + i, 0 empty, for a result shape of
    `dims`, or of the piece ids `ids` (problem piece i is ids[i]) when given.
    The shapes burrTxt prints first have a bounding box note after their
    border line and are skipped. For tests and bench/count_bench.py."""
    X, Y, Z = (int(v) for v in dims)
    border = " " + " ".join(["+" + "-" * X + "+"] * Z)
    row_form = re.compile(" " + " ".join([f"![^!]{{{X}}}!"] * Z))
    lines = text.splitlines()
    out = []
    i = 0
    while i < len(lines):
        rows = lines[i + 1 : i + 1 + Y]
        if (
            lines[i] != border
            or i + Y + 1 >= len(lines)
            or lines[i + Y + 1] != border
            or not all(row_form.fullmatch(r) for r in rows)
        ):
            i += 1
            continue
        g = np.zeros((X, Y, Z), dtype=np.int64)
        for y in range(Y):
            row = lines[i + 1 + y]
            for z in range(Z):
                start = 2 + z * (X + 3)  # " !" then X characters then "!"
                for x, ch in enumerate(row[start : start + X]):
                    if ch != " ":
                        k = ord(ch) - ord("a")
                        g[x, y, z] = k + 1 if ids is None else ids[k]
        out.append(g)
        i += Y + 2
    return out
