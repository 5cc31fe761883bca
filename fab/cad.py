"""A puzzle's pieces for CAD programs: one solid per piece, as STL files or one STEP file.

    piece_meshes(puzzle, k) -> [(name, SolidMesh)]   the pieces as assembled in form k, mm
    stl_files(puzzle, k) -> {file name: bytes}        binary STL per piece (fab.meshio)
    step_bytes(puzzle, k) -> bytes                    one STEP assembly, a named solid per piece

The solids are fab's (fab.solid.inset_solid) with no clearance and no
engraved label: the voxels of the piece, every face moved in by only
fab.solid.MIN_INSET_MM (0.5 micrometre), the least fab uses, which keeps
each solid a closed 2-manifold where two voxels of a piece meet only along
an edge. So the pieces are the design's exact size, and CAD users add their
own clearance (`dissect fab` makes the print job with one). They stand where
they are in form k, in millimetres with +z up (voxel (x, y, z) of the form is
the cube [x, x+1] x [y, y+1] x [z, z+1] times the voxel size), so that opening
every file at once shows the assembled form.

STEP: each piece's triangles become planar faces, sewn into a shell, made a
solid and its coplanar faces merged (OpenCascade's UnifySameDomain, through
cadquery), so that a piece of n voxels has a few dozen faces, not hundreds
of triangles; the solids go into an assembly named after the form, each
part named like its STL file (piece_01, ...). Parts carry no colour:
OpenCascade writes colours in an order that changes from run to run, and
these files are the same bytes for the same puzzle (the header's time stamp
is fixed and the assembly links are numbered in order).
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

from dissect.core.puzzle import Puzzle

from . import meshio
from .printjob import placement_affine
from .solid import SolidMesh, inset_solid

FIXED_TIME = "2000-01-01T00:00:00"  # the STEP header's time stamp


def piece_names(puzzle: Puzzle) -> dict[int, str]:
    """Piece id -> piece_01 ... (two digits at least, as fab names its files)."""
    width = max(2, len(str(max(puzzle.ids))))
    return {p.id: f"piece_{p.id:0{width}d}" for p in puzzle.pieces}


def piece_meshes(puzzle: Puzzle, k: int) -> list[tuple[str, SolidMesh]]:
    """Each piece (in id order) as a closed mesh placed as in form k, mm."""
    s = float(puzzle.voxel_size_mm)
    names = piece_names(puzzle)
    out = []
    for p in sorted(puzzle.pieces, key=lambda p: p.id):
        R, off = placement_affine(p.placements[k].rotation, p.placements[k].translation, s)
        out.append((names[p.id], inset_solid(p.voxels, s, 0.0).transformed(R, off)))
    return out


def stl_files(puzzle: Puzzle, k: int) -> dict[str, bytes]:
    """{piece_NN.stl: binary STL} for every piece, placed as in form k."""
    return {f"{name}.stl": meshio.stl_bytes(mesh) for name, mesh in piece_meshes(puzzle, k)}


def _solid(mesh: SolidMesh):
    """The mesh as an OpenCascade solid with its coplanar faces merged (a cadquery Solid)."""
    import cadquery as cq
    from OCP.BRepBuilderAPI import (
        BRepBuilderAPI_MakeFace,
        BRepBuilderAPI_MakePolygon,
        BRepBuilderAPI_MakeSolid,
        BRepBuilderAPI_Sewing,
    )
    from OCP.gp import gp_Pnt
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
    from OCP.TopoDS import TopoDS

    sew = BRepBuilderAPI_Sewing(1e-6)
    pts = [gp_Pnt(*map(float, v)) for v in mesh.vertices]
    for a, b, c in mesh.faces.tolist():
        wire = BRepBuilderAPI_MakePolygon(pts[a], pts[b], pts[c], True).Wire()
        sew.Add(BRepBuilderAPI_MakeFace(wire, True).Face())
    sew.Perform()
    solid = BRepBuilderAPI_MakeSolid(TopoDS.Shell_s(sew.SewedShape())).Solid()
    unify = ShapeUpgrade_UnifySameDomain(solid, True, True, False)
    unify.Build()
    out = cq.Solid(unify.Shape())
    if not out.isValid():
        raise RuntimeError("internal check failed: a piece's STEP solid is not valid")
    return out


def step_bytes(puzzle: Puzzle, k: int) -> bytes:
    """One STEP file (AP214): an assembly named after form k with a solid per piece."""
    import cadquery as cq

    assy = cq.Assembly(name=puzzle.forms[k].name)
    for name, mesh in piece_meshes(puzzle, k):
        assy.add(_solid(mesh), name=name)
    with tempfile.TemporaryDirectory(prefix="dissect-step-") as tmp:
        path = Path(tmp) / "out.step"
        assy.export(str(path), exportType="STEP")
        text = path.read_text(encoding="utf-8", errors="surrogateescape")
    return _steady_header(text).encode("utf-8", errors="surrogateescape")


def _steady_header(text: str) -> str:
    """The STEP text with a fixed time stamp and the assembly links numbered
    1, 2, ... in order (OpenCascade counts them on from earlier exports in
    the same process)."""
    text = re.sub(
        r"(FILE_NAME\('(?:[^']|'')*',)'[^']*'", lambda m: f"{m.group(1)}'{FIXED_TIME}'", text, 1
    )
    n = iter(range(1, 1 << 30))
    return re.sub(
        r"NEXT_ASSEMBLY_USAGE_OCCURRENCE\('\d+'",
        lambda m: f"NEXT_ASSEMBLY_USAGE_OCCURRENCE('{next(n)}'",
        text,
    )
