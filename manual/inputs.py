"""Defensive readers for the optional manual inputs: the fab manifest and the
sim report (schemas: docs/architecture.md "fab output" and "sim output").

Both stages are young and their files may grow or lack fields, so every field
is optional here: a missing or mistyped value becomes None and the manual
says "not known" instead of failing. Only an unreadable file, invalid JSON or
a top level that is not an object is an input error (exit 2).
Units: millimetres, grams, seconds; displacements in voxels, rotations in degrees.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from dissect.core.errors import InputError


def _num(v) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v:
        return None
    return float(v)


def _int(v) -> int | None:
    if isinstance(v, bool) or not isinstance(v, int):
        return None
    return v


def _str(v) -> str | None:
    return v if isinstance(v, str) and v.strip() else None


def _bool(v) -> bool | None:
    return v if isinstance(v, bool) else None


def _dict(v) -> dict:
    return v if isinstance(v, dict) else {}


def _list(v) -> list:
    return v if isinstance(v, list) else []


def _read_json_object(path: Path, what: str) -> dict:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file")
    except UnicodeDecodeError:
        raise InputError(f"{path} is not a {what} (not UTF-8 text)")
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path} is not JSON ({exc.msg} at line {exc.lineno} column {exc.colno})")
    if not isinstance(data, dict):
        raise InputError(f"{path} is not a {what} (the top level is not a JSON object)")
    return data


def _check_kind(data: dict, source: str, what: str, keys: tuple[str, ...], made_by: str) -> None:
    """A document of another kind (a puzzle given as the sim report) is an
    input error, not a report with every field unknown."""
    if data.get("format") == "steady-dissection-puzzle":
        raise InputError(f"{source} is a puzzle, not a {what} (give the {made_by})")
    if not all(isinstance(data.get(k), list) for k in keys):
        raise InputError(
            f"{source} is not a {what}: it has no {' and '.join(keys)} list (give the {made_by})"
        )


def format_duration(seconds: float | None) -> str | None:
    """Seconds as the slicer writes them ('1h 25m 30s', '3m 5s', '40s'); None stays None."""
    if seconds is None:
        return None
    total = int(round(seconds))
    h, rest = divmod(total, 3600)
    m, s = divmod(rest, 60)
    if h:
        return f"{h}h {m}m {s}s"
    return f"{m}m {s}s" if m else f"{s}s"


# -------------------------------------------------------------------- fab


@dataclass
class Plate:
    index: int | None
    pieces: list[int]
    print_time_s: float | None
    print_time: str | None  # as the slicer reported it, else formatted from seconds
    filament_g: float | None
    filament_mm: float | None


@dataclass
class FabPiece:
    mass_g: float | None  # if printed solid
    plate: int | None
    label_text: str | None
    label_kind: str | None  # hidden | bed | exterior
    size_mm: list[float] | None = None  # printed bounding box


@dataclass
class FabInfo:
    path: str
    printer: str | None
    printer_name: str | None
    material: str | None
    voxel_size_mm: float | None
    clearance_mm: float | None
    labels: bool | None
    pieces: dict[int, FabPiece]
    plates: list[Plate]
    print_time_s: float | None  # totals; None when no slicer ran
    filament_g: float | None
    mass_g: float | None

    @property
    def sliced(self) -> bool:
        return self.print_time_s is not None or any(p.print_time_s is not None for p in self.plates)


def read_fab(fab_dir) -> FabInfo:
    """Read FAB_DIR/manifest.json (InputError if the directory or file is missing)."""
    d = Path(fab_dir)
    if not d.exists():
        raise InputError(f"`fab_dir` {d}: no such directory")
    path = d / "manifest.json" if d.is_dir() else d
    if d.is_dir() and not path.exists():
        raise InputError(f"`fab_dir` {d} has no manifest.json (run `dissect fab` first)")
    m = _read_json_object(path, "fab manifest")
    _check_kind(
        m,
        str(path),
        "fab manifest",
        ("pieces", "plates"),
        "manifest.json that `dissect fab` writes",
    )
    pieces = {}
    for p in _list(m.get("pieces")):
        p = _dict(p)
        pid = _int(p.get("id"))
        if pid is None:
            continue
        label = _dict(p.get("label"))
        size = [_num(v) for v in _list(p.get("size_mm"))]
        pieces[pid] = FabPiece(
            _num(p.get("mass_g")),
            _int(p.get("plate")),
            _str(label.get("text")),
            _str(label.get("kind")),
            size if len(size) == 3 and None not in size else None,
        )
    plates = []
    for q in _list(m.get("plates")):
        q = _dict(q)
        secs = _num(q.get("print_time_s"))
        plates.append(
            Plate(
                _int(q.get("index")),
                [v for v in _list(q.get("pieces")) if _int(v) is not None],
                secs,
                _str(q.get("print_time")) or format_duration(secs),
                _num(q.get("filament_g")),
                _num(q.get("filament_mm")),
            )
        )
    totals = _dict(m.get("totals"))
    t_secs = _num(totals.get("print_time_s"))
    t_fil = _num(totals.get("filament_g"))
    if t_secs is None and plates and all(p.print_time_s is not None for p in plates):
        t_secs = sum(p.print_time_s for p in plates)
    if t_fil is None and plates and all(p.filament_g is not None for p in plates):
        t_fil = sum(p.filament_g for p in plates)
    mass = _num(totals.get("mass_g"))
    if mass is None and pieces and all(p.mass_g is not None for p in pieces.values()):
        mass = sum(p.mass_g for p in pieces.values())
    return FabInfo(
        str(path),
        _str(m.get("printer")),
        _str(m.get("printer_name")),
        _str(m.get("material")),
        _num(m.get("voxel_size_mm")),
        _num(m.get("clearance_mm")),
        _bool(m.get("labels")),
        pieces,
        plates,
        t_secs,
        t_fil,
        mass,
    )


# -------------------------------------------------------------------- sim


@dataclass
class SimTest:
    test: str
    passed: bool | None
    max_displacement_voxels: float | None
    max_rotation_deg: float | None
    worst_piece: int | None


@dataclass
class SimForm:
    name: str
    steady: bool | None
    tests: list[SimTest]


@dataclass
class SimInfo:
    source: str
    steady: bool | None
    forms: list[SimForm]
    parameters: dict = field(default_factory=dict)  # scalar parameters only
    report: dict = field(
        default_factory=dict
    )  # the report as read (dissect.core.steadiness reads it)


def read_sim(report) -> SimInfo:
    """Read a sim report: a path to sim.json or the parsed dict."""
    if isinstance(report, dict):
        data, source = report, "sim report"
    else:
        path = Path(report)
        if path.is_dir():
            path = path / "sim.json"
        data, source = _read_json_object(path, "sim report"), str(path)
    _check_kind(
        data,
        source,
        "sim report",
        ("forms",),
        "sim.json that `dissect sim` writes, or its JSON report",
    )
    forms = []
    for k, f in enumerate(_list(data.get("forms"))):
        f = _dict(f)
        tests = []
        for t in _list(f.get("tests")):
            t = _dict(t)
            passed = _bool(t.get("pass"))
            if passed is None:
                passed = _bool(t.get("passed"))
            tests.append(
                SimTest(
                    _str(t.get("test")) or _str(t.get("name")) or "?",
                    passed,
                    _num(t.get("max_displacement_voxels")),
                    _num(t.get("max_rotation_deg")),
                    _int(t.get("worst_piece")),
                )
            )
        steady = _bool(f.get("steady"))
        if steady is None and tests and all(t.passed is not None for t in tests):
            steady = all(t.passed for t in tests)
        forms.append(SimForm(_str(f.get("name")) or f"form {k + 1}", steady, tests))
    steady = _bool(data.get("steady"))
    if steady is None and forms and all(f.steady is not None for f in forms):
        steady = all(f.steady for f in forms)
    params = {
        str(k): v
        for k, v in _dict(data.get("parameters")).items()
        if isinstance(v, (int, float, str, bool))
    }
    return SimInfo(source, steady, forms, params, data)
