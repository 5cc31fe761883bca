"""The fab manifest (`DIR/manifest.json`): schema in docs/architecture.md,
section "fab output". Plain dicts of rounded numbers, so the same inputs give
byte-identical JSON (dissect.jsonfmt). Units: mm, mm^2, mm^3, g, s.
"""

from __future__ import annotations

from dissect import __version__
from dissect.core.grid import DIR_NAMES
from dissect.core.puzzle import Puzzle

from .fabparams import FabSettings
from .plates import SPACING_MM


def rounded(x, nd: int = 3):
    return None if x is None else round(float(x), nd)


def fmt_duration(seconds: int) -> str:
    """Seconds -> '1d 2h 3m 4s' (PrusaSlicer's style)."""
    d, rem = divmod(int(seconds), 86400)
    h, rem = divmod(rem, 3600)
    m, sec = divmod(rem, 60)
    parts = [f"{d}d"] if d else []
    if d or h:
        parts.append(f"{h}h")
    if d or h or m:
        parts.append(f"{m}m")
    parts.append(f"{sec}s")
    return " ".join(parts)


def plate_entry(index: int, pieces: list[int], supports: bool) -> dict:
    """A plate before slicing: the slicer fields are filled in by fab.slicer."""
    return {
        "index": index,
        "file": f"plate_{index}.3mf",
        "pieces": pieces,
        "supports": supports,
        "ini": None,
        "gcode": None,
        "print_time_s": None,
        "print_time": None,
        "filament_g": None,
        "filament_mm": None,
    }


def slicer_note(printer, sliced: bool) -> str | None:
    if not printer.sliceable:
        return f"{printer.name} is a resin printer: prepare the plates in the vendor's software"
    if not sliced:
        return "prusa-slicer not found on PATH (or --no-gcode): no G-code"
    return None


def piece_entry(job, name: str, density: float) -> dict:
    """One piece (a fab.printjob.PieceJob after engraving and packing)."""
    vol = job.final.volume()
    st = job.stance
    size = (st.size_mm[1], st.size_mm[0], st.size_mm[2]) if job.slot.turned else st.size_mm
    lab = None
    if job.label is not None:
        lab = job.label.to_dict()
        lab["removed_mm3"] = rounded(job.info["label_removed_mm3"])
    return {
        "id": job.id,
        "file": f"pieces/{name}.stl",
        "voxels": int(len(job.voxels)),
        "volume_mm3": rounded(vol, 2),
        "mass_g": rounded(vol * density / 1000.0, 2),
        "orientation": {"rotation": job.rotation.astype(int).tolist(), "down": DIR_NAMES[st.down]},
        "supported_area_mm2": rounded(st.supported_area_mm2, 2),
        "bed_contact_mm2": rounded(st.bed_contact_mm2, 2),
        "size_mm": [rounded(v) for v in size],
        "label": lab,
        "plate": job.slot.plate,
        "position_mm": [rounded(job.slot.x_mm), rounded(job.slot.y_mm), 0.0],
    }


def build(
    puzzle: Puzzle,
    printer,
    settings: FabSettings,
    *,
    jobs: list,
    names: dict[int, str],
    plates: list[dict],
    gaps: dict[str, float | None],
    slicer_version: str | None,
    slicer_config,
    form_files: dict[str, str],
) -> dict:
    """The whole manifest of a print job: `printer` (fab.profiles.Printer), the
    pieces (fab.printjob.PieceJob after engraving and packing; `names` their
    file stems), the plates (fab.manifest.plate_entry after slicing), the
    smallest gap per form (mm), the slicer's version (None when no slicer
    ran) and config, and the file of each assembled form."""
    dens = printer.material.density_g_cm3
    pieces = [piece_entry(j, names[j.id], dens) for j in jobs]
    times = [p["print_time_s"] for p in plates]
    fil = [p["filament_g"] for p in plates]
    total_time = sum(times) if times and all(t is not None for t in times) else None
    total_vol = sum(p["volume_mm3"] for p in pieces)
    sliced = slicer_version is not None
    # a planar puzzle's tiles of their own thickness (none: one voxel, and no key, as before)
    tile = {} if settings.z_mm is None else {"tile_thickness_mm": settings.z_mm}
    return {
        "printer": printer.key,
        "printer_name": printer.name,
        "technology": printer.technology,
        "build_volume_mm": list(printer.build_volume_mm),
        "bed_margin_mm": printer.bed_margin_mm,
        "voxel_size_mm": settings.voxel_mm,
        **tile,
        "clearance_mm": settings.clearance_mm,
        "labels": bool(settings.labels),
        "label_depth_mm": settings.label_depth_mm,
        "material": printer.material.name,
        "density_g_cm3": dens,
        "plate_spacing_mm": SPACING_MM,
        "pieces": pieces,
        "plates": plates,
        "totals": {
            "pieces": len(pieces),
            "plates": len(plates),
            "volume_mm3": rounded(total_vol, 2),
            "mass_g": rounded(total_vol * dens / 1000.0, 2),
            "print_time_s": total_time,
            "print_time": fmt_duration(total_time) if total_time is not None else None,
            "filament_g": rounded(sum(fil), 2) if fil and all(f is not None for f in fil) else None,
        },
        "checks": {"manifold": True, "min_gap_mm": gaps},
        "slicer": {
            "program": " ".join(filter(None, ["PrusaSlicer", slicer_version or None]))
            if sliced
            else None,
            "config": str(slicer_config) if slicer_config else ("generated" if sliced else None),
            "note": slicer_note(printer, sliced),
        },
        "forms": [{"name": f.name, "file": form_files[f.name]} for f in puzzle.forms],
        "tool_version": __version__,
    }
