"""The puzzle model: typed access to `puzzle.json` (shared/puzzle-format.md).

`load`/`from_dict` validate the file and raise `PuzzleFormatError` naming the
offending field (the CLI prints it on one line and exits 2); `save` writes the
exact format atomically and deterministically. Keys this module does not know
are kept in `extra` and written back, since the format allows optional keys.

Units: voxel coordinates are integers in voxel units; `voxel_size_mm` is the
edge of one voxel in millimetres. +z is up in every form.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError
from .grid import DIR_NAMES, is_proper_axis_rotation
from .io import write_json_atomic

FORMAT = "steady-dissection-puzzle"
VERSION = 1


class PuzzleFormatError(InputError):
    """The file is not a well-formed puzzle; the message names the field."""


@dataclass(frozen=True)
class Placement:
    """Piece -> form: the piece occupies R @ v + t for each local voxel v."""

    rotation: np.ndarray  # (3, 3) int, a proper axis rotation
    translation: np.ndarray  # (3,) int, voxel units

    def apply(self, voxels: np.ndarray) -> np.ndarray:
        return np.asarray(voxels, dtype=np.int64) @ self.rotation.T + self.translation

    def to_dict(self):
        return {"rotation": self.rotation.tolist(), "translation": self.translation.tolist()}


@dataclass(frozen=True)
class Piece:
    id: int
    voxels: np.ndarray  # (n, 3) int, local coordinates, all >= 0
    placements: list[Placement]  # one per form, in the order of Puzzle.forms
    extra: dict = field(default_factory=dict)

    @property
    def size(self) -> int:
        return len(self.voxels)

    def placed(self, k: int) -> np.ndarray:
        """(n, 3) voxel coordinates of this piece in form k."""
        return self.placements[k].apply(self.voxels)

    def to_dict(self):
        d = {
            "id": int(self.id),
            "voxels": self.voxels.tolist(),
            "placements": [p.to_dict() for p in self.placements],
        }
        d.update(self.extra)
        return d


@dataclass(frozen=True)
class Step:
    """One disassembly step: `piece` translates to infinity along `direction`."""

    piece: int
    direction: str  # one of +x -x +y -y +z -z

    def to_dict(self):
        return {"piece": int(self.piece), "direction": self.direction}


@dataclass
class Form:
    name: str
    labels: np.ndarray  # (nx, ny, nz) int32, piece id per voxel, 0 empty
    original: np.ndarray | None = None  # (nx, ny, nz) bool, the voxelized input
    disassembly: list[Step] = field(default_factory=list)
    source: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    @property
    def dims(self) -> tuple[int, int, int]:
        return tuple(int(v) for v in self.labels.shape)

    def to_dict(self):
        d = {"name": self.name, "dims": list(self.dims), "labels": self.labels.ravel().tolist()}
        if self.original is not None:
            d["original"] = self.original.astype(np.int64).ravel().tolist()
        d["disassembly"] = [s.to_dict() for s in self.disassembly]
        d["source"] = self.source
        d.update(self.extra)
        return d


@dataclass(frozen=True)
class Puzzle:
    voxel_size_mm: float
    pieces: list[Piece]
    forms: list[Form]
    meta: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    @property
    def ids(self) -> list[int]:
        return [p.id for p in self.pieces]

    def piece(self, pid: int) -> Piece:
        for p in self.pieces:
            if p.id == pid:
                return p
        raise KeyError(pid)

    def form(self, name: str) -> Form:
        for f in self.forms:
            if f.name == name:
                return f
        raise KeyError(name)

    def to_dict(self):
        d = {
            "format": FORMAT,
            "version": VERSION,
            "voxel_size_mm": float(self.voxel_size_mm),
            "pieces": [p.to_dict() for p in self.pieces],
            "forms": [f.to_dict() for f in self.forms],
            "meta": self.meta,
        }
        d.update(self.extra)
        return d


# ----------------------------------------------------------------- validation


def _fail(where: str, what: str):
    raise PuzzleFormatError(f"{where}: {what}")


def _req(obj: dict, key: str, where: str):
    if not isinstance(obj, dict):
        _fail(where, "must be an object")
    if key not in obj:
        _fail(f"{where}.{key}" if where else key, "is missing")
    return obj[key]


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _int_list(v, where: str, n: int | None = None, min_value: int | None = None) -> np.ndarray:
    if not isinstance(v, list):
        _fail(where, "must be a list")
    if n is not None and len(v) != n:
        _fail(where, f"has {len(v)} values, expected {n}")
    if not all(_is_int(x) for x in v):
        _fail(where, "must contain only integers")
    arr = np.asarray(v, dtype=np.int64).reshape(-1)
    if min_value is not None and arr.size and arr.min() < min_value:
        _fail(where, f"has a value below {min_value}")
    return arr


def _placement(obj, where: str) -> Placement:
    rot = _req(obj, "rotation", where)
    if not (
        isinstance(rot, list)
        and len(rot) == 3
        and all(isinstance(r, list) and len(r) == 3 for r in rot)
    ):
        _fail(f"{where}.rotation", "must be a 3x3 matrix")
    R = np.array([_int_list(r, f"{where}.rotation") for r in rot], dtype=np.int64)
    if not is_proper_axis_rotation(R):
        _fail(
            f"{where}.rotation",
            f"{R.tolist()} is not a proper axis rotation "
            "(a signed permutation matrix with determinant +1; pieces cannot be mirrored)",
        )
    t = _int_list(_req(obj, "translation", where), f"{where}.translation", n=3)
    return Placement(R, t)


def from_dict(data) -> Puzzle:
    """Validate and convert a parsed puzzle.json; raises PuzzleFormatError."""
    if not isinstance(data, dict):
        _fail("puzzle", "top level must be a JSON object")
    fmt = _req(data, "format", "")
    if fmt != FORMAT:
        _fail("format", f"is {fmt!r}, expected {FORMAT!r}")
    ver = _req(data, "version", "")
    if ver != VERSION:
        _fail("version", f"is {ver!r}, this tool reads version {VERSION}")
    vs = _req(data, "voxel_size_mm", "")
    if not isinstance(vs, (int, float)) or isinstance(vs, bool) or not (vs > 0) or vs != vs:
        _fail("voxel_size_mm", f"must be a positive number, got {vs!r}")
    pieces_raw = _req(data, "pieces", "")
    forms_raw = _req(data, "forms", "")
    if not isinstance(pieces_raw, list) or not pieces_raw:
        _fail("pieces", "must be a non-empty list")
    if not isinstance(forms_raw, list) or not forms_raw:
        _fail("forms", "must be a non-empty list")
    nforms = len(forms_raw)
    motion = data.get("motion", "spatial")
    if motion not in ("spatial", "planar"):
        _fail("motion", f"is {motion!r}, expected 'spatial' or 'planar'")

    pieces: list[Piece] = []
    seen: set[int] = set()
    for i, p in enumerate(pieces_raw):
        where = f"pieces[{i}]"
        pid = _req(p, "id", where)
        if not _is_int(pid) or pid < 1:
            _fail(f"{where}.id", f"must be an integer >= 1, got {pid!r}")
        if pid in seen:
            _fail(f"{where}.id", f"{pid} is used by another piece")
        seen.add(pid)
        vox = _req(p, "voxels", where)
        if not isinstance(vox, list) or not vox:
            _fail(f"{where}.voxels", "must be a non-empty list of [x, y, z]")
        if not all(isinstance(v, list) and len(v) == 3 and all(_is_int(c) for c in v) for v in vox):
            _fail(f"{where}.voxels", "every voxel must be [x, y, z] with integer coordinates")
        arr = np.asarray(vox, dtype=np.int64)
        if arr.min() < 0:
            _fail(f"{where}.voxels", "coordinates must be >= 0")
        if len(np.unique(arr, axis=0)) != len(arr):
            _fail(f"{where}.voxels", "lists a voxel twice")
        pls = _req(p, "placements", where)
        if not isinstance(pls, list):
            _fail(f"{where}.placements", "must be a list")
        if len(pls) != nforms:
            _fail(f"{where}.placements", f"has {len(pls)} placements for {nforms} forms")
        placements = [_placement(pl, f"{where}.placements[{k}]") for k, pl in enumerate(pls)]
        extra = {k: v for k, v in p.items() if k not in ("id", "voxels", "placements")}
        pieces.append(Piece(int(pid), arr, placements, extra))

    forms: list[Form] = []
    names: set[str] = set()
    for k, f in enumerate(forms_raw):
        where = f"forms[{k}]"
        name = _req(f, "name", where)
        if not isinstance(name, str) or not name:
            _fail(f"{where}.name", "must be a non-empty string")
        if name in names:
            _fail(f"{where}.name", f"{name!r} is used by another form")
        names.add(name)
        dims_raw = _req(f, "dims", where)
        dims = _int_list(dims_raw, f"{where}.dims", n=3, min_value=1)
        if motion == "planar" and dims[2] != 1:
            _fail(f"{where}.dims", "a planar puzzle is one voxel thick (dims[2] = 1)")
        ncell = int(np.prod(dims))
        labels = _int_list(_req(f, "labels", where), f"{where}.labels", n=ncell, min_value=0)
        unknown = sorted(set(np.unique(labels).tolist()) - seen - {0})
        if unknown:
            _fail(
                f"{where}.labels", f"label {unknown[0]} names no piece (piece ids: {sorted(seen)})"
            )
        original = None
        if "original" in f:
            o = _int_list(f["original"], f"{where}.original", n=ncell, min_value=0)
            if o.size and o.max() > 1:
                _fail(f"{where}.original", "must contain only 0 and 1")
            original = o.astype(bool).reshape(tuple(dims))
        steps = []
        dis = f.get("disassembly", [])
        if not isinstance(dis, list):
            _fail(f"{where}.disassembly", "must be a list")
        for j, s in enumerate(dis):
            sw = f"{where}.disassembly[{j}]"
            pid = _req(s, "piece", sw)
            if not _is_int(pid) or pid not in seen:
                _fail(f"{sw}.piece", f"{pid!r} names no piece")
            d = _req(s, "direction", sw)
            if d not in DIR_NAMES:
                _fail(f"{sw}.direction", f"{d!r} is not one of {' '.join(DIR_NAMES)}")
            steps.append(Step(int(pid), d))
        source = f.get("source", {})
        if not isinstance(source, dict):
            _fail(f"{where}.source", "must be an object")
        extra = {
            kk: v
            for kk, v in f.items()
            if kk not in ("name", "dims", "labels", "original", "disassembly", "source")
        }
        forms.append(
            Form(name, labels.astype(np.int32).reshape(tuple(dims)), original, steps, source, extra)
        )

    meta = data.get("meta", {})
    if not isinstance(meta, dict):
        _fail("meta", "must be an object")
    extra = {
        k: v
        for k, v in data.items()
        if k not in ("format", "version", "voxel_size_mm", "pieces", "forms", "meta")
    }
    return Puzzle(float(vs), pieces, forms, meta, extra)


def loads(text: str, name: str = "puzzle") -> Puzzle:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PuzzleFormatError(
            f"{name} is not JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
        )
    return from_dict(data)


def load(path) -> Puzzle:
    """Read and validate a puzzle file (PuzzleFormatError / InputError on failure)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        candidate = path / "puzzle.json"
        if not candidate.exists():
            raise InputError(f"{path} is a directory without a puzzle.json")
        path = candidate
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise PuzzleFormatError(f"{path} is not JSON (not UTF-8 text)")
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})")
    try:
        return loads(text, str(path))
    except PuzzleFormatError as exc:
        msg = str(exc)
        raise PuzzleFormatError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from None


def dumps(puzzle: Puzzle) -> str:
    from . import jsonfmt

    return jsonfmt.dumps(puzzle.to_dict())


def save(puzzle: Puzzle, path) -> None:
    """Write `puzzle` to `path` atomically (temp file + rename)."""
    write_json_atomic(path, puzzle.to_dict())


# ------------------------------------------------------------- constructors


def from_label_grids(
    grids: list[np.ndarray],
    names: list[str],
    voxel_size_mm: float = 6.0,
    originals: list[np.ndarray] | None = None,
    disassembly: list[list[tuple[int, str]]] | None = None,
    meta: dict | None = None,
) -> Puzzle:
    """Build a puzzle from labelled grids (one per form) whose pieces are
    congruent by a proper axis rotation + translation in every form.

    Each piece's local voxels are its voxels in form 0, shifted to start at 0;
    the placement in form k is found by trying the 24 rotations. Raises
    ValueError if a piece is not congruent across the forms."""
    from .grid import ROTATIONS

    ids = sorted(set(np.unique(grids[0]).tolist()) - {0})
    pieces = []
    for pid in ids:
        base = np.argwhere(grids[0] == pid)
        lo = base.min(0)
        local = base - lo
        placements = [Placement(np.eye(3, dtype=np.int64), lo.astype(np.int64))]
        for k in range(1, len(grids)):
            target = np.argwhere(grids[k] == pid)
            found = None
            key = set(map(tuple, target.tolist()))
            for R in ROTATIONS:
                rv = local @ R.T
                t = target.min(0) - rv.min(0)
                if len(target) == len(rv) and set(map(tuple, (rv + t).tolist())) == key:
                    found = Placement(R.copy(), t.astype(np.int64))
                    break
            if found is None:
                raise ValueError(f"piece {pid} is not congruent between form 0 and form {k}")
            placements.append(found)
        pieces.append(Piece(pid, local, placements))
    forms = []
    for k, g in enumerate(grids):
        steps = [Step(p, d) for p, d in (disassembly[k] if disassembly else [])]
        orig = originals[k] if originals is not None else (g > 0)
        forms.append(Form(names[k], g.astype(np.int32), orig.astype(bool), steps, {}))
    return Puzzle(voxel_size_mm, pieces, forms, meta or {})
