"""Printer profiles: the TOML files in `printers/` (one printer per file).

A profile names the printer's build volume, nozzle, layer height, default
clearance, minimum wall, material and density, plus the PrusaSlicer settings
a slicer needs (`[slicer]`, written as they are into the generated .ini), and
optionally the fit pressure measured with the calibration print
(`fit_pressure_kpa`, docs/fab.md "Calibrating the fit"; None when absent).
Field reference: docs/fab.md. Lengths are millimetres, temperatures degrees
Celsius, densities g/cm^3. `--printer` takes a profile name (the file name
without `.toml`) or the path of a profile file of the user's own.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from dissect.core.errors import InputError
from dissect.core.specs import FIT_PRESSURE_KPA


def _printers_dir() -> Path:
    """`printers/` beside the packages (a source tree or an editable install),
    else where a regular `pip install` puts it (pyproject data-files:
    <prefix>/share/dissect/printers)."""
    import sys

    here = Path(__file__).resolve().parents[1] / "printers"
    if here.is_dir():
        return here
    return Path(sys.prefix) / "share" / "dissect" / "printers"


PRINTERS_DIR = _printers_dir()
TECHNOLOGIES = ("fdm", "resin")


@dataclass(frozen=True)
class Material:
    name: str
    density_g_cm3: float
    filament_diameter_mm: float | None = None  # FDM only
    nozzle_temperature_c: float | None = None
    bed_temperature_c: float | None = None


@dataclass(frozen=True)
class Printer:
    key: str  # profile name, e.g. "prusa-mk4"
    name: str  # display name
    vendor: str
    technology: str  # "fdm" or "resin"
    build_volume_mm: tuple[float, float, float]
    bed_margin_mm: float
    nozzle_mm: float
    layer_height_mm: float
    first_layer_height_mm: float
    default_clearance_mm: float
    min_wall_mm: float
    material: Material
    slicer: dict = field(default_factory=dict)
    path: str = ""
    # the snug fit measured with `dissect fab --calibration` at default_clearance_mm (kPa);
    # None: not measured
    fit_pressure_kpa: float | None = None

    @property
    def usable_bed_mm(self) -> tuple[float, float]:
        """Bed width and depth left inside the edge margins."""
        x, y, _ = self.build_volume_mm
        return (x - 2 * self.bed_margin_mm, y - 2 * self.bed_margin_mm)

    @property
    def sliceable(self) -> bool:
        """PrusaSlicer makes G-code only for filament printers."""
        return self.technology == "fdm"


def _num(
    data: dict,
    key: str,
    where: str,
    minimum: float = 0.0,
    strict: bool = False,
    required: bool = True,
    maximum: float | None = None,
):
    if key not in data:
        if required:
            raise InputError(f"{where}: field {key} is missing")
        return None
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{where}: {key} must be a number, got {v!r}")
    if not math.isfinite(v):
        raise InputError(f"{where}: {key} must be a finite number, got {v}")
    if v < minimum or (strict and v == minimum):
        raise InputError(f"{where}: {key} must be {'>' if strict else '>='} {minimum}, got {v}")
    if maximum is not None and v > maximum:
        raise InputError(f"{where}: {key} must be <= {maximum:g}, got {v}")
    return float(v)


def parse_profile(data: dict, key: str, where: str) -> Printer:
    """Validate a parsed TOML profile (InputError naming the file and field)."""
    for k in ("name", "technology"):
        if not isinstance(data.get(k), str) or not data.get(k):
            raise InputError(f"{where}: field {k} must be a non-empty string")
    tech = data["technology"]
    if tech not in TECHNOLOGIES:
        raise InputError(
            f"{where}: technology must be one of {', '.join(TECHNOLOGIES)}, got {tech!r}"
        )
    bv = data.get("build_volume_mm")
    if (
        not isinstance(bv, list)
        or len(bv) != 3
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in bv)
    ):
        raise InputError(f"{where}: build_volume_mm must be three positive numbers [x, y, z]")
    mat = data.get("material")
    if not isinstance(mat, dict):
        raise InputError(f"{where}: section [material] is missing")
    mwhere = f"{where} [material]"
    if not isinstance(mat.get("name"), str):
        raise InputError(f"{mwhere}: field name must be a string")
    material = Material(
        name=mat["name"],
        density_g_cm3=_num(mat, "density_g_cm3", mwhere, strict=True),
        filament_diameter_mm=_num(
            mat, "filament_diameter_mm", mwhere, strict=True, required=tech == "fdm"
        ),
        nozzle_temperature_c=_num(mat, "nozzle_temperature_c", mwhere, required=False),
        bed_temperature_c=_num(mat, "bed_temperature_c", mwhere, required=False),
    )
    slicer = data.get("slicer", {})
    if not isinstance(slicer, dict) or any(isinstance(v, (dict, list)) for v in slicer.values()):
        raise InputError(f"{where}: [slicer] must hold plain key = value settings")
    layer = _num(data, "layer_height_mm", where, strict=True)
    return Printer(
        key=key,
        name=data["name"],
        vendor=str(data.get("vendor", "")),
        technology=tech,
        build_volume_mm=tuple(float(v) for v in bv),
        bed_margin_mm=_num(data, "bed_margin_mm", where, required=False) or 0.0,
        nozzle_mm=_num(data, "nozzle_mm", where, required=tech == "fdm", strict=tech == "fdm")
        or 0.0,
        layer_height_mm=layer,
        first_layer_height_mm=_num(
            data, "first_layer_height_mm", where, strict=True, required=False
        )
        or layer,
        default_clearance_mm=_num(data, "default_clearance_mm", where),
        min_wall_mm=_num(data, "min_wall_mm", where),
        material=material,
        slicer=dict(slicer),
        path=where,
        fit_pressure_kpa=_num(
            data,
            "fit_pressure_kpa",
            where,
            required=False,
            maximum=FIT_PRESSURE_KPA.hi,  # the highest `dissect sim` takes
        ),
    )


def available(directory: Path = PRINTERS_DIR) -> list[str]:
    """Profile names shipped in `printers/`, sorted."""
    return sorted(p.stem for p in Path(directory).glob("*.toml"))


def read_profile(path: Path, key: str) -> Printer:
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"printer profile {path}: cannot read ({exc.strerror})")
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"printer profile {path} is not valid TOML ({exc})")
    return parse_profile(data, key, str(path))


def load(name: str, directory: Path = PRINTERS_DIR) -> Printer:
    """The profile `name` from `printers/`, or a user's profile given as a
    path ending in .toml; an unknown name raises InputError listing the valid ones."""
    if name.endswith(".toml"):
        p = Path(name)
        if not p.is_file():
            raise InputError(f"printer profile {name}: no such file")
        return read_profile(p, p.stem)
    path = Path(directory) / f"{name}.toml"
    if not path.is_file():
        names = available(directory)
        raise InputError(
            f"unknown printer {name!r}; valid printers: {', '.join(names) or '(none found in ' + str(directory) + ')'}"
            " (or the path of a .toml profile)"
        )
    return read_profile(path, name)


def load_all(directory: Path = PRINTERS_DIR) -> list[Printer]:
    return [load(n, directory) for n in available(directory)]
