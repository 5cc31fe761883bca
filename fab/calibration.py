"""The fit calibration print: one peg in one slot per clearance, to measure how
tightly a printer's pieces fit (docs/fab.md, "Calibrating the fit").

    calibrate(printer_name, out_dir, clearance_mm=None, ...) -> calibration dict

The peg and its holder are `dissect.core.fitcal`'s: a 10 x 10 x 20 mm peg in
a 10 mm long, 10 mm square slot over a relief chamber, 400 mm^2 clamped (the
sim's definition), on a 5 mm grid. Each part is made the way `dissect fab`
makes a piece: its voxels become an inset solid with the pair's clearance
(fab.solid, so peg and slot are exactly the clearance apart, as two pieces
of a puzzle fabricated with it), the clearance is engraved in hundredths of a
millimetre on the peg's top end and the holder's side (fab.labels), the parts
are packed onto one plate (fab.plates) and written as STL and 3MF
(fab.meshio), and the plate is sliced when PrusaSlicer is installed
(fab.slicer). Both parts stand upright (fab.orient's stance on -z): the
holder on the mouth of its slot (no overhang), the peg on an end, so that
every clamped face is printed as a vertical wall. The folder is built beside
`out_dir` and swapped in whole (dissect.core.io.replaced_dir); bad input
raises InputError before any work.
Units: mm, mm^2, mm^3, g, N, kPa; +z up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dissect.core import fitcal
from dissect.core.errors import InputError, RunFailure
from dissect.core.grid import DIR_NAMES
from dissect.core.io import (
    check_output_dir,
    replaced_dir,
    write_bytes_atomic,
    write_json_atomic,
    write_text_atomic,
)
from dissect.core.progress import Progress

from . import manifest as fab_manifest
from . import meshio, orient, plates, profiles, slicer
from .calibration_text import instructions
from .fabparams import FabParams, clearance
from .labels import FILL, MIN_DEPTH_MM, TextCutter, engrave, label_text
from .printjob import (
    _TURN,
    GAP_TOLERANCE_MM,
    _affine,
    _centred_mesh,
    _oriented_mesh,
    check_slicer_config,
    placement_affine,
)
from .solid import MIN_INSET_MM, SolidMesh, from_manifold, inset_solid, to_manifold

STEPS_MM = (-0.05, 0.0, 0.05, 0.10)  # the clearances printed, around the one asked for
DOWN = DIR_NAMES.index("-z")  # both parts stand on their -z face in print
# print <- use: the holder is printed upside down (the slot's mouth on the bed), turned about x
HOLDER_TO_PRINT = np.diag([1, -1, -1])
HOLDER_TEXT_BOX = (0.6, 0.45)  # the holder's engraving: share of the side's width, height


def clearances(clearance_mm: float) -> list[float]:
    """The clearances of the print: STEPS_MM around `clearance_mm`, none below 0
    (mm, ascending, without repeats)."""
    return sorted({round(max(0.0, clearance_mm + d), 6) for d in STEPS_MM})


def clearance_text(clearance_mm: float) -> str:
    """What is engraved for a clearance: hundredths of a millimetre ("15" for
    0.15 mm), with fab's dot for numbers that read as another upside down."""
    h = round(clearance_mm * 100, 4)
    return label_text(int(h)) if h == int(h) else f"{h:g}"


def _mm_name(clearance_mm: float) -> str:
    two = f"{clearance_mm:.2f}"
    return two if abs(float(two) - clearance_mm) < 1e-9 else f"{clearance_mm:.4f}".rstrip("0")


def max_label_depth_mm(clearance_max_mm: float) -> float:
    """Half the thinnest wall behind an engraving (the holder's chamber wall
    less the widest clearance), as fab's rule for labels wants."""
    return (fitcal.WALL_VOX * fitcal.CAL_VOXEL_MM - clearance_max_mm) / 2


@dataclass
class Part:
    """One object of the print (a holder or a peg) at one clearance."""

    kind: str  # "holder" | "peg"
    clearance_mm: float
    name: str
    voxels: np.ndarray  # print-local voxels
    to_use: tuple  # (rotation, translation voxels): print-local voxel -> the form's voxel
    base: SolidMesh | None = None
    stance: orient.Stance | None = None
    final: object = None  # manifold3d.Manifold, engraved, print-local mm
    rotation: np.ndarray | None = None  # print-local -> plate (a turn about z, or none)
    slot: plates.Slot | None = None
    label: dict = field(default_factory=dict)


def _parts(cs: list[float]) -> list[Part]:
    """A holder and a peg per clearance, with their voxels in print orientation."""
    labels = fitcal.calibration_labels()
    out = []
    for c in cs:
        for kind, lab, R in (
            ("holder", fitcal.HOLDER, HOLDER_TO_PRINT),
            ("peg", fitcal.PEG, np.eye(3, dtype=int)),
        ):
            use = np.argwhere(labels == lab)
            p = use @ R.T
            t0 = -p.min(0)
            # use = R^T (print - t0)
            to_use = (R.T, -(R.T @ t0))
            out.append(Part(kind, c, f"{kind}_{_mm_name(c)}mm", p + t0, to_use))
    return out


def _extent_mm(voxels: np.ndarray) -> tuple:
    return tuple(float(v) * fitcal.CAL_VOXEL_MM for v in voxels.max(0) - voxels.min(0) + 1)


def _one_plate(sizes: list[tuple], printer) -> list[plates.Slot]:
    """Footprints packed onto the bed (fab.plates); InputError unless one plate holds them."""
    usable, height = printer.usable_bed_mm, printer.build_volume_mm[2]
    slots = None
    if all(plates.fits(sz, usable, height) for sz in sizes):
        slots = plates.pack([(sz[0], sz[1]) for sz in sizes], usable)
    if slots is None or max(sl.plate for sl in slots) > 1:
        X, Y, Z = printer.build_volume_mm
        raise InputError(
            f"the calibration print ({len(sizes) // 2} holders of {sizes[0][0]:g} x "
            f"{sizes[0][1]:g} x {sizes[0][2]:g} mm and their pegs) does not fit one build plate "
            f"of {printer.name} ({X:g} x {Y:g} x {Z:g} mm, {printer.bed_margin_mm:g} mm edge "
            "margin)"
        )
    return slots


def validate(printer_name, out_dir, params: FabParams):
    """Every input check, before any work: (printer, clearance, clearances, user_ini).
    Messages name the parameter, or the printer profile a default came from."""
    if params.voxel_size_mm is not None:
        raise InputError("`voxel_size_mm` does not apply: the calibration pegs have a fixed size")
    if params.tile_thickness_mm is not None:
        raise InputError("`tile_thickness_mm` does not apply: the calibration pegs are not tiles")
    if not params.labels:
        raise InputError("`labels` cannot be off: the calibration pegs are told apart by them")
    printer = profiles.load(printer_name)
    c, c_what = clearance(params, printer)
    cs = clearances(c)
    half = fitcal.CAL_VOXEL_MM / 2
    if cs[-1] >= half:
        raise InputError(
            f"{c_what} ({c:g} mm) is too wide for the calibration print: its widest peg gets "
            f"{cs[-1]:g} mm, which must be below half its {fitcal.CAL_VOXEL_MM:g} mm grid "
            f"({half:g} mm)"
        )
    depth = params.label_depth_mm
    deepest = max_label_depth_mm(cs[-1])
    if not MIN_DEPTH_MM <= depth <= deepest:
        raise InputError(
            f"`label_depth_mm` must be between {MIN_DEPTH_MM:g} and {deepest:g} mm for the "
            f"calibration print (its clearances are engraved), got {depth:g} mm"
        )
    user_ini = check_slicer_config(printer, params.slicer_config)
    _one_plate([_extent_mm(p.voxels) for p in _parts(cs)], printer)
    check_output_dir(out_dir, inputs=[params.slicer_config, printer_name])
    return printer, c, cs, user_ini


def _engrave(part: Part, cutter: TextCutter, depth_mm: float) -> None:
    """Cut the clearance into the holder's front (print -y, reading upright when
    the holder stands on its chamber) or the peg's top end; sets part.final."""
    s = fitcal.CAL_VOXEL_MM
    h = max(part.clearance_mm / 2, MIN_INSET_MM)
    w, d, z = _extent_mm(part.voxels)
    if part.kind == "holder":
        frame = (np.array([w / 2, h, z / 2]), np.array([-1.0, 0, 0]), np.array([0, 0, -1.0]))
        box = (HOLDER_TEXT_BOX[0] * w, HOLDER_TEXT_BOX[1] * z)
        face = "side"
    else:
        frame = (np.array([w / 2, d / 2, z - h]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
        flat = fitcal.PEG_SECTION_VOX * s - 2 * h
        box = (FILL * flat, FILL * flat)
        face = "top"
    centre, right, up = frame
    text = clearance_text(part.clearance_mm)
    cut, tw, th = cutter.text_solid(text, (centre, right, up, np.cross(right, up)), box, depth_mm)
    solid = to_manifold(part.base)
    engraved = engrave(solid, cut)
    if engraved.status().name != "NoError" or engraved.is_empty():
        raise RunFailure(f"internal check failed: engraving {part.name} failed")
    removed = solid.volume() - engraved.volume()
    if not removed > 0:
        raise RunFailure(f"internal check failed: the label of {part.name} removed no material")
    part.final = engraved
    part.label = {
        "text": text,
        "face": face,
        "depth_mm": fab_manifest.rounded(depth_mm),
        "height_mm": fab_manifest.rounded(th),
        "width_mm": fab_manifest.rounded(tw),
        "removed_mm3": fab_manifest.rounded(removed),
    }


def _in_use(part: Part):
    """The part's final solid where it sits in the assembled calibration form."""
    R, t = part.to_use
    return part.final.transform(_affine(*placement_affine(R, t, fitcal.CAL_VOXEL_MM)))


def measure_fit(holder: Part, peg: Part) -> dict:
    """The fit of a peg in its slot, measured on the solids (mm, mm^2): the gap,
    the peg's section, the slot's wall length (print: from the bed to the
    chamber's floor), the printed contact (4 x section x wall length) and the
    clamped area by the sim's definition: the nominal faces, before each moved
    in by the inset (4 x (section + gap) x (wall length + 2 insets))."""
    gap = _in_use(holder).min_gap(_in_use(peg), holder.clearance_mm + 1.0)
    c = holder.clearance_mm
    if gap < c - GAP_TOLERANCE_MM:
        raise RunFailure(
            f"internal check failed: {peg.name} is {gap:.4f} mm from its slot, below the "
            f"clearance {c:g} mm"
        )
    h = max(c / 2, MIN_INSET_MM)
    pm = from_manifold(peg.final)
    a = float(pm.vertices[:, 0].max() - pm.vertices[:, 0].min())
    hm = from_manifold(holder.final)
    v = hm.vertices[hm.faces]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    up = n[:, 2] > 1e-9 * np.linalg.norm(n, axis=1)
    centroid = v.mean(1)
    s = fitcal.CAL_VOXEL_MM
    lo = fitcal.WALL_VOX * s + h - 1e-6  # the chamber's footprint (print, mm)
    hi = (fitcal.calibration_labels().shape[0] - fitcal.WALL_VOX) * s - h + 1e-6
    inside = ((centroid[:, :2] >= lo) & (centroid[:, :2] <= hi)).all(1)
    top = hm.vertices[:, 2].max()
    # the chamber's floor in print (the slot's inner end): faces up, inside the chamber
    floor = centroid[up & inside & (centroid[:, 2] < top - 1e-6), 2]
    wall = float(floor.max() - hm.vertices[:, 2].min())
    return {
        "min_gap_mm": float(gap),
        "peg_section_mm": a,
        "slot_width_mm": a + 2 * float(gap),
        "slot_length_mm": wall,
        "contact_area_mm2": 4 * a * wall,
        "clamped_area_mm2": 4 * (a + float(gap)) * (wall + 2 * h),
    }


def calibrate(
    printer_name: str,
    out_dir,
    params: FabParams | None = None,
    *,
    progress: Progress | None = None,
) -> dict:
    """Write the fit calibration print for `printer_name` into `out_dir`
    (module docstring) with `params` (FabParams: the clearance the pegs are
    printed around, the engraving depth, slicing; its voxel size and labels
    are the print's own, so it refuses them): pieces/<part>.stl, plate_1.3mf
    (+ plate_1.ini and plate_1.gcode when PrusaSlicer runs), calibration.json
    (returned) and calibration.md. InputError for bad input (nothing
    written), RunFailure when slicing fails."""
    params = params or FabParams()
    label_depth_mm = params.label_depth_mm
    printer, c, cs, user_ini = validate(printer_name, out_dir, params)
    slicer_config = params.slicer_config
    exe = slicer.find() if (params.gcode and printer.sliceable) else None
    parts = _parts(cs)
    state = {"done": 0, "total": len(parts) + 2 + (1 if exe else 0)}

    def step(note):
        state["done"] += 1
        if progress:
            progress(state["done"], state["total"], note)

    cutter = TextCutter()
    for p in parts:
        p.base = inset_solid(p.voxels, fitcal.CAL_VOXEL_MM, p.clearance_mm / 2)
        p.stance = orient.stance(p.base, DOWN)
        if p.stance.supported_area_mm2 > 1e-9:
            raise RunFailure(f"internal check failed: {p.name} would need support")
        _engrave(p, cutter, label_depth_mm)
        step(f"{p.name}: solid and label")
    fits = [measure_fit(parts[k], parts[k + 1]) for k in range(0, len(parts), 2)]
    area = fitcal.calibration_peg_area_mm2()
    for p, f in zip(parts[::2], fits):
        if abs(f["clamped_area_mm2"] - area) > 1e-3:
            raise RunFailure(
                f"internal check failed: the peg at {p.clearance_mm:g} mm has "
                f"{f['clamped_area_mm2']:.3f} mm^2 clamped, the sim counts {area:g}"
            )
    step("fit check")

    slots = _one_plate([p.stance.size_mm for p in parts], printer)
    sizes = []
    for p, sl in zip(parts, slots):
        p.rotation = _TURN.copy() if sl.turned else np.eye(3, dtype=int)
        x, y, _ = p.stance.size_mm
        sizes.append((y, x) if sl.turned else (x, y))
    for p, sl in zip(parts, plates.centre(slots, sizes, printer.build_volume_mm[:2])):
        p.slot = sl

    from dissect.render.draw import piece_color

    meshes = {p.name: from_manifold(p.final) for p in parts}
    plate = fab_manifest.plate_entry(1, [p.name for p in parts], False)
    with replaced_dir(out_dir) as tmp:
        for p in parts:
            write_bytes_atomic(
                tmp / "pieces" / f"{p.name}.stl",
                meshio.stl_bytes(_centred_mesh(meshes[p.name], p.rotation)),
            )
        objs = [
            (
                p.name,
                _oriented_mesh(meshes[p.name], p.rotation, p.slot),
                piece_color(1 + cs.index(p.clearance_mm)),
            )
            for p in parts
        ]
        write_bytes_atomic(tmp / plate["file"], meshio.threemf_bytes(objs, "fit calibration"))
        if exe:
            slicer.slice_plates(
                exe, printer, user_ini, slicer_config, tmp, [plate], lambda pl: step("sliced")
            )
        doc = _document(
            printer,
            parts,
            fits,
            plate,
            clearance_mm=c,
            clearances_mm=cs,
            label_depth_mm=label_depth_mm,
            exe=exe,
            slicer_config=slicer_config,
        )
        write_json_atomic(tmp / "calibration.json", doc)
        write_text_atomic(tmp / "calibration.md", instructions(doc))
        step("outputs written")
    return doc


def _document(
    printer, parts, fits, plate, *, clearance_mm, clearances_mm, label_depth_mm, exe, slicer_config
) -> dict:
    """calibration.json: docs/fab.md, "Calibrating the fit"."""
    c, cs, depth = clearance_mm, clearances_mm, label_depth_mm
    from dissect import __version__

    r = fab_manifest.rounded
    peg = fitcal.calibration_peg()
    dens = printer.material.density_g_cm3
    objects = []
    for p in parts:
        vol = p.final.volume()
        size = p.stance.size_mm
        objects.append(
            {
                "name": p.name,
                "kind": p.kind,
                "clearance_mm": p.clearance_mm,
                "file": f"pieces/{p.name}.stl",
                "volume_mm3": r(vol, 2),
                "mass_g": r(vol * dens / 1000.0, 2),
                "size_mm": [r(v) for v in ((size[1], size[0], size[2]) if p.slot.turned else size)],
                "plate": p.slot.plate,
                "position_mm": [r(p.slot.x_mm), r(p.slot.y_mm), 0.0],
                "label": p.label,
            }
        )
    pegs = []
    for holder, pg, f in zip(parts[::2], parts[1::2], fits):
        area = f["clamped_area_mm2"]
        push = fitcal.push_from_fit_pressure(fitcal.FIT_PRESSURE_KPA, area)
        pegs.append(
            {
                "clearance_mm": holder.clearance_mm,
                "label": holder.label["text"],
                "holder": holder.name,
                "peg": pg.name,
                "clamped_area_mm2": r(area, 2),
                "contact_area_mm2": r(f["contact_area_mm2"], 2),
                "min_gap_mm": r(f["min_gap_mm"], 4),
                "peg_section_mm": r(f["peg_section_mm"], 4),
                "slot_width_mm": r(f["slot_width_mm"], 4),
                "slot_length_mm": r(f["slot_length_mm"], 4),
                "push_n_at_reference": r(push, 3),
                "scale_g_at_reference": r(push / fitcal.G_N_PER_GRAM, 1),
            }
        )
    sliced = exe is not None
    plate = {("objects" if k == "pieces" else k): v for k, v in plate.items()}
    return {
        "kind": "fit calibration",
        "printer": printer.key,
        "printer_name": printer.name,
        "technology": printer.technology,
        "material": printer.material.name,
        "build_volume_mm": list(printer.build_volume_mm),
        "bed_margin_mm": printer.bed_margin_mm,
        "clearance_mm": c,
        "clearances_mm": cs,
        "friction": fitcal.FRICTION,
        "reference_fit_pressure_kpa": fitcal.FIT_PRESSURE_KPA,
        "formula": "fit_pressure_kpa = 1000 * push_n / (friction * clamped_area_mm2)",
        "push_from_scale": "push_n = scale_g * 0.00980665",
        "peg": {
            "section_mm": peg["section_mm"],
            "length_mm": peg["length_mm"],
            "slot_length_mm": peg["slot_length_mm"],
            "grid_mm": peg["voxel_size_mm"],
            "clamped_faces": peg["clamped_faces"],
            "clamped_area_mm2": peg["clamped_area_mm2"],
            "push_n_at_reference": r(peg["push_n_at_default"], 3),
        },
        "holder": {"size_mm": peg["holder_size_mm"], "chamber_mm": peg["chamber_mm"]},
        "pegs": pegs,
        "objects": objects,
        "plates": [plate],
        "label_depth_mm": depth,
        "checks": {"manifold": True, "min_gap_mm": {p["peg"]: p["min_gap_mm"] for p in pegs}},
        "slicer": {
            "program": " ".join(filter(None, ["PrusaSlicer", slicer.version(exe)]))
            if sliced
            else None,
            "config": str(slicer_config) if slicer_config else ("generated" if sliced else None),
            "note": fab_manifest.slicer_note(printer, sliced),
        },
        "tool_version": __version__,
    }
