"""puzzle -> print job: the whole of `dissect fab`, callable in-process.

    fabricate(puzzle, printer_name, out_dir, ...) -> manifest dict

Steps (docs/fab.md): validate every input; per piece the inset solid, its
exterior faces, print orientation and label face; the fit check; plates;
engraving; self-checks (every solid manifold, the smallest gap between
pieces in every assembled form >= clearance - 1 um, material removed by
every label); then all files are written into a staging directory beside
`out_dir` and moved into place only when everything (slicing included)
succeeded, replacing the folder of an earlier run whole (files it does not
write again, such as plate_3.* when there are two plates now, go with it).
Bad input raises InputError before anything is written.
Units: mm, mm^2, mm^3, g, seconds; +z up.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dissect.core.errors import InputError, RunFailure
from dissect.core.io import check_output_dir, replaced_dir, write_bytes_atomic, write_json_atomic
from dissect.core.planar import is_planar
from dissect.core.progress import Progress, warn
from dissect.core.puzzle import Puzzle, load

from . import exposure, meshio, orient, plates, profiles, slicer
from . import manifest as fab_manifest
from .fabparams import FabParams, FabSettings, settle
from .labels import (
    MIN_DEPTH_MM,
    LabelPlacement,
    TextCutter,
    engrave,
    up_direction,
)
from .lasercut import LaserSettings, write_sheets
from .solid import SolidMesh, from_manifold, inset_solid, to_manifold

GAP_TOLERANCE_MM = 1e-3  # the clearance check allows 1 micrometre
_TURN = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])  # 90 degrees about +z


@dataclass
class PieceJob:
    id: int
    voxels: np.ndarray
    base: SolidMesh  # inset solid, local mm
    stance: orient.Stance | None = None
    label: LabelPlacement | None = None
    rotation: np.ndarray | None = None  # final local -> print rotation
    final: object = None  # manifold3d.Manifold, labelled, local mm
    slot: plates.Slot | None = None
    info: dict = field(default_factory=dict)


def _load_puzzle(puzzle) -> Puzzle:
    if isinstance(puzzle, Puzzle):
        return puzzle
    if isinstance(puzzle, (str, Path)):
        return load(puzzle)
    raise InputError(f"puzzle must be a Puzzle or a path, got {type(puzzle).__name__}")


MAX_STEM = 64  # characters of a form name used in a file name (file systems allow 255 bytes)


def assembled_names(form_names: list[str]) -> dict[str, str]:
    """Form name -> `assembled/<name>.3mf`, the name made safe as a file name
    (and unique: "a b" and "a_b" become a_b and a_b_2). A name longer than
    MAX_STEM is cut and ends in 8 hex digits of its hash; the manifest and
    the 3MF title keep it whole."""
    import hashlib

    out, used = {}, set()
    for name in form_names:
        base = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "form"
        if len(base) > MAX_STEM:
            base = base[: MAX_STEM - 9] + "_" + hashlib.sha256(name.encode("utf-8")).hexdigest()[:8]
        stem, k = base, 2
        while stem.lower() in used:
            stem, k = f"{base}_{k}", k + 1
        used.add(stem.lower())
        out[name] = f"assembled/{stem}.3mf"
    return out


def placement_affine(rotation, translation, voxel_size_mm):
    """(R, offset mm) taking piece-local mm to form mm: voxel v's cube
    [v, v+1] goes to the cube of voxel R v + t. `voxel_size_mm`: a voxel's
    edge, or its edges along x, y, z (3,) when it is not a cube (a planar
    tile: R keeps z along +-z and x, y share the pitch, so R commutes with
    the scaling)."""
    R = np.asarray(rotation, float)
    off = voxel_size_mm * (np.asarray(translation, float) + 0.5 * (1.0 - R @ np.ones(3)))
    return R, off


def _affine(R, off) -> list:
    return np.hstack([np.asarray(R, float), np.asarray(off, float)[:, None]]).tolist()


def adjacent_pairs(labels: np.ndarray) -> list[tuple[int, int]]:
    """Piece pairs with voxels that touch (faces, edges or corners) in a form."""
    pairs = set()
    L = np.pad(labels, 1)
    core = L[1:-1, 1:-1, 1:-1]
    for off in np.ndindex(3, 3, 3):
        if off <= (1, 1, 1):  # half of the 26 offsets suffices (pairs are unordered)
            continue
        nb = L[
            off[0] : off[0] + core.shape[0],
            off[1] : off[1] + core.shape[1],
            off[2] : off[2] + core.shape[2],
        ]
        m = (core > 0) & (nb > 0) & (core != nb)
        a, b = core[m], nb[m]
        pairs.update(zip(np.minimum(a, b).tolist(), np.maximum(a, b).tolist()))
    return sorted(pairs)


def _oriented_mesh(mesh: SolidMesh, R, slot: plates.Slot) -> SolidMesh:
    """The mesh turned by R, its bounding box's minimum corner at the slot (z = 0)."""
    pts = mesh.vertices @ np.asarray(R, float).T
    pts -= pts.min(0)
    pts += np.array([slot.x_mm, slot.y_mm, 0.0])
    return SolidMesh(pts, mesh.faces)


def _centred_mesh(mesh: SolidMesh, R) -> SolidMesh:
    """The mesh turned by R, centred on x = y = 0 and standing on z = 0."""
    pts = mesh.vertices @ np.asarray(R, float).T
    lo, hi = pts.min(0), pts.max(0)
    pts -= np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    return SolidMesh(pts, mesh.faces)


def validate(puzzle: Puzzle | str | Path, printer_name: str, out_dir, params: FabParams):
    """Every input check that needs no geometry; returns (puzzle, printer,
    settings, user_ini), settings the FabSettings of this puzzle and printer
    (fab.fabparams.settle: messages name the parameter, or where a value not
    given came from, the puzzle's voxel_size_mm or the printer profile's
    clearance)."""
    slicer_config = params.slicer_config
    inputs = [puzzle if isinstance(puzzle, (str, Path)) else None, slicer_config, printer_name]
    puzzle = _load_puzzle(puzzle)
    printer = profiles.load(printer_name)
    settings = settle(params, puzzle.voxel_size_mm, printer, planar=is_planar(puzzle))
    user_ini = check_slicer_config(printer, slicer_config)
    check_output_dir(out_dir, inputs=inputs)
    return puzzle, printer, settings, user_ini


def check_slicer_config(printer, slicer_config):
    """The user's PrusaSlicer ini (`slicer.read_user_ini`), or None when not
    given; InputError if unreadable or the printer is not a filament printer."""
    if slicer_config is None:
        return None
    if not printer.sliceable:
        raise InputError(
            f"{printer.key} is a {printer.technology} printer: a PrusaSlicer configuration "
            "(`slicer_config`) is for filament printers"
        )
    return slicer.read_user_ini(slicer_config)


def _plan_pieces(puzzle: Puzzle, printer, fs: FabSettings, step) -> list[PieceJob]:
    """Solids, faces, stance and label per piece; InputError if one cannot fit."""
    s, c, h, depth = fs.voxel_mm, fs.clearance_mm, fs.inset_mm, fs.label_depth_mm
    z = fs.z_mm
    usable = printer.usable_bed_mm
    height = printer.build_volume_mm[2]
    jobs, misfits = [], []
    for p in sorted(puzzle.pieces, key=lambda p: p.id):
        job = PieceJob(p.id, p.voxels, inset_solid(p.voxels, s, h, z))
        faces, d = None, depth
        if fs.labels:
            faces = exposure.face_set(p, puzzle.forms, s, h, z)
            if z is not None and z < s:
                # a tile thinner than its cell: the id goes on a flat face (top or bed),
                # where it is as large as on a cube's face; a side wall is lower than that
                faces = exposure.flat_faces(faces)
            d = orient.effective_depth(faces, depth)
            if d < MIN_DEPTH_MM:
                warn(
                    f"piece {p.id}: no wall is thick enough for a {MIN_DEPTH_MM} mm engraving; "
                    "it gets no label"
                )
                faces = None
            elif d < depth:
                warn(
                    f"piece {p.id}: label engraved {d:.2f} mm deep (walls are thinner than "
                    f"twice {depth:g} mm)"
                )
        job.stance, job.label, _ = orient.plan(
            job.base, faces, d, p.id, fits=lambda st: plates.fits(st.size_mm, usable, height)
        )
        if job.stance is None:
            misfits.append(job)
        jobs.append(job)
        step(f"piece {p.id}: solid and orientation")
    if misfits:
        extents = [tuple(int(v) for v in j.voxels.max(0) - j.voxels.min(0) + 1) for j in jobs]
        best = min(plates.largest_fitting_voxel_size(e, usable, height, c) for e in extents)
        j = max(misfits, key=lambda j: len(j.voxels))
        e = tuple(int(v) for v in j.voxels.max(0) - j.voxels.min(0) + 1)
        X, Y, Z = printer.build_volume_mm
        names = ", ".join(str(m.id) for m in misfits if m is not j)
        raise InputError(
            f"piece {j.id} ({e[0]} x {e[1]} x {e[2]} voxels = {e[0] * s - c:g} x {e[1] * s - c:g} x "
            f"{e[2] * (z or s) - c:g} mm) does not fit the build volume of {printer.name} ({X:g} x {Y:g} x "
            f"{Z:g} mm, {printer.bed_margin_mm:g} mm edge margin)"
            + (
                f" (nor do pieces {names})"
                if len(misfits) > 2
                else f" (nor does piece {names})"
                if len(misfits) == 2
                else ""
            )
            + (
                f"; `voxel_size_mm` {best:g} or less fits every piece"
                if best > 2 * c
                else "; no voxel size fits"
            )
        )
    return jobs


def _pitch(fs: FabSettings):
    """A voxel's edge (mm), or its edges along x, y, z when a planar tile has a
    thickness of its own (placement_affine takes either)."""
    return fs.voxel_mm if fs.z_mm is None else np.array(fs.pitch)


def _label_up(R: np.ndarray, face_dir: int) -> int:
    """Local direction of the text's up for a face, given the final rotation."""
    return orient.rotate_dir(R.T, up_direction(orient.rotate_dir(R, face_dir)))


def _gap_check(puzzle: Puzzle, jobs: list[PieceJob], fs: FabSettings) -> dict:
    """Smallest distance between two touching pieces in each assembled form (mm)."""
    s, c = _pitch(fs), fs.clearance_mm
    by_id = {j.id: j for j in jobs}
    out = {}
    for k, form in enumerate(puzzle.forms):
        placed = {}
        for p in puzzle.pieces:
            R, off = placement_affine(p.placements[k].rotation, p.placements[k].translation, s)
            placed[p.id] = by_id[p.id].final.transform(_affine(R, off))
        gap = None
        for a, b in adjacent_pairs(form.labels):
            g = placed[a].min_gap(placed[b], c + 1.0)  # gaps beyond c + 1 mm need no measuring
            gap = g if gap is None else min(gap, g)
        if gap is not None and gap < c - GAP_TOLERANCE_MM:
            raise RunFailure(
                f"internal check failed: pieces are {gap:.4f} mm apart in form "
                f"{form.name!r}, below the clearance {c:g} mm"
            )
        out[form.name] = fab_manifest.rounded(gap, 4)
    return out


def fabricate(
    puzzle: Puzzle | str | Path,
    printer_name: str,
    out_dir,
    params: FabParams | None = None,
    *,
    progress: Progress | None = None,
) -> dict:
    """Fabricate `puzzle` (a dissect.core.puzzle.Puzzle or a path) for the
    printer profile `printer_name` into `out_dir` with `params` (FabParams:
    voxel edge, clearance, labels and their depth, slicing and its
    configuration; None: its defaults). Returns the
    manifest (also written as out_dir/manifest.json). `progress(done, total,
    note)` is called as work proceeds (total can grow once the plates are
    known). Raises InputError for bad input (nothing written) and RunFailure
    if slicing fails."""
    params = params or FabParams()
    puzzle, printer, fs, user_ini = validate(puzzle, printer_name, out_dir, params)
    slicer_config = params.slicer_config
    s, c, h = fs.voxel_mm, fs.clearance_mm, fs.inset_mm
    sp = _pitch(fs)
    if s - c < printer.min_wall_mm:
        warn(
            f"voxels of {s:g} mm less the {c:g} mm clearance leave walls thinner than "
            f"{printer.name}'s minimum wall of {printer.min_wall_mm:g} mm"
        )
    if fs.z_mm is not None and fs.z_mm - c < printer.min_wall_mm:
        warn(
            f"tiles of {fs.z_mm:g} mm less the {c:g} mm clearance are thinner than "
            f"{printer.name}'s minimum wall of {printer.min_wall_mm:g} mm"
        )
    exe = slicer.find() if (params.gcode and printer.sliceable) else None
    n = len(puzzle.pieces)
    state = {"done": 0, "total": 2 * n + len(puzzle.forms) + 1}

    def step(note, extra_total=0):
        state["done"] += 1
        state["total"] += extra_total
        if progress:
            progress(state["done"], state["total"], note)

    jobs = _plan_pieces(puzzle, printer, fs, step)

    # plates
    footprints = [(j.stance.size_mm[0], j.stance.size_mm[1]) for j in jobs]
    slots = plates.pack(footprints, printer.usable_bed_mm)
    placed_sizes = []
    for j, sl, fp in zip(jobs, slots, footprints):
        j.rotation = (_TURN @ j.stance.rotation) if sl.turned else j.stance.rotation.copy()
        placed_sizes.append((fp[1], fp[0]) if sl.turned else fp)
    bed_xy = printer.build_volume_mm[:2]
    slots = plates.centre(slots, placed_sizes, bed_xy)
    for j, sl in zip(jobs, slots):
        j.slot = sl
    nplates = max(sl.plate for sl in slots)
    if exe:
        state["total"] += nplates

    # engraving
    cutter = TextCutter() if any(j.label for j in jobs) else None
    for j in jobs:
        solid = to_manifold(j.base)
        if j.label is not None:
            j.label.up = _label_up(j.rotation, j.label.direction)
            cut = engrave(solid, cutter.cutter(j.label, s, h, fs.z_mm))
            if cut.status().name != "NoError":  # manifold3d 4 raises on volume() of a failed result
                raise RunFailure(
                    f"internal check failed: engraving piece {j.id} failed ({cut.status().name})"
                )
            removed = solid.volume() - cut.volume()
            if not removed > 0:
                raise RunFailure(
                    f"internal check failed: the label of piece {j.id} removed no material"
                )
            j.info["label_removed_mm3"] = removed
            solid = cut
        if solid.status().name != "NoError" or solid.is_empty():
            raise RunFailure(f"internal check failed: piece {j.id} is not a closed manifold solid")
        j.final = solid
        step(f"piece {j.id}: label" if j.label else f"piece {j.id}: solid")

    gaps = _gap_check(puzzle, jobs, fs)
    for _ in puzzle.forms:
        step("clearance check")

    width = max(2, len(str(max(j.id for j in jobs))))
    meshes = {j.id: from_manifold(j.final) for j in jobs}
    names = {j.id: f"piece_{j.id:0{width}d}" for j in jobs}
    from dissect.render.draw import piece_color

    form_files = assembled_names([f.name for f in puzzle.forms])
    plate_list = []
    with replaced_dir(out_dir) as tmp:
        for j in jobs:
            write_bytes_atomic(
                tmp / "pieces" / f"{names[j.id]}.stl",
                meshio.stl_bytes(_centred_mesh(meshes[j.id], j.rotation)),
            )
        for k, form in enumerate(puzzle.forms):
            objs = []
            for p in sorted(puzzle.pieces, key=lambda p: p.id):
                R, off = placement_affine(p.placements[k].rotation, p.placements[k].translation, sp)
                objs.append((names[p.id], meshes[p.id].transformed(R, off), piece_color(p.id)))
            write_bytes_atomic(
                tmp / form_files[form.name], meshio.threemf_bytes(objs, f"{form.name} (assembled)")
            )
        for plate in range(1, nplates + 1):
            on = [j for j in jobs if j.slot.plate == plate]
            objs = [
                (names[j.id], _oriented_mesh(meshes[j.id], j.rotation, j.slot), piece_color(j.id))
                for j in on
            ]
            write_bytes_atomic(
                tmp / f"plate_{plate}.3mf", meshio.threemf_bytes(objs, f"plate {plate}")
            )
            plate_list.append(
                fab_manifest.plate_entry(
                    plate, [j.id for j in on], any(j.stance.supported_area_mm2 > 0 for j in on)
                )
            )
        if exe:
            slicer.slice_plates(
                exe,
                printer,
                user_ini,
                slicer_config,
                tmp,
                plate_list,
                lambda pl: step(f"plate {pl['index']}: sliced"),
            )
        manifest = fab_manifest.build(
            puzzle,
            printer,
            fs,
            jobs=jobs,
            names=names,
            plates=plate_list,
            gaps=gaps,
            slicer_version=slicer.version(exe) if exe else None,
            slicer_config=slicer_config,
            form_files=form_files,
        )
        if is_planar(puzzle):  # tiles: also an SVG cut file per sheet (fab.lasercut)
            laser = LaserSettings(
                params.sheet_width_mm,
                params.sheet_height_mm,
                params.kerf_mm,
                c,
                s,
                labels=fs.labels,
            )
            manifest["laser"] = write_sheets(puzzle.pieces, laser, tmp / "laser")
        write_json_atomic(tmp / "manifest.json", manifest)
        step("outputs written")
    return manifest
