"""puzzle -> a file other programs open: the whole of `dissect export`, callable in-process.

    export(puzzle, out, ExportParams(to=..., form=...), source=...) -> summary dict

  burrtools  OUT is one .xmpuzzle file: every piece a shape, every form a
             problem with its designed assembly and disassembly (fab.burrtools)
  step       OUT is one STEP file: an assembly with a solid per piece, as
             assembled in the form (fab.cad)
  stl        OUT is a folder: OUT/piece_NN.stl per piece, as assembled in the
             form, and OUT/export.json listing them (fab.cad)

Every option and the output are checked before any work (InputError);
files are written aside and renamed into place when complete, a folder is
built beside OUT and swapped in for it whole (dissect.core.io). The same
puzzle gives the same bytes.
"""

from __future__ import annotations

from pathlib import Path

from dissect.core.errors import InputError
from dissect.core.io import (
    check_output_dir,
    check_output_file,
    replaced_dir,
    write_bytes_atomic,
    write_json_atomic,
)
from dissect.core.puzzle import Puzzle, load

from .exportparams import ExportParams


def _form_index(puzzle: Puzzle, params: ExportParams) -> int | None:
    names = [f.name for f in puzzle.forms]
    if params.to == "burrtools":
        if params.form is not None:
            raise InputError(
                "`form` is for stl and step: the BurrTools file holds every form "
                f"({', '.join(names)})"
            )
        return None
    if params.form is None:
        return 0
    if params.form not in names:
        raise InputError(f"`form` {params.form!r} is not a form of the puzzle ({', '.join(names)})")
    return names.index(params.form)


def export(puzzle: Puzzle | str | Path, out, params: ExportParams, *, source=None) -> dict:
    """Write `puzzle` (a Puzzle or a path to puzzle.json) to `out` as
    params.to says. `source`: the puzzle's path when `puzzle` is a Puzzle
    (named in the BurrTools comment; never overwritten). Returns {"to",
    "path", "files" (relative to a folder output, else [the file's name]),
    "form" (the form the pieces stand in; None for burrtools), "pieces",
    "forms"}."""
    if not isinstance(puzzle, Puzzle):
        source = puzzle if source is None else source
        puzzle = load(puzzle)
    k = _form_index(puzzle, params)
    out = Path(out)
    if source is not None and Path(source).is_dir():  # a folder holding puzzle.json
        source = Path(source) / "puzzle.json"
    if params.to == "stl":
        check_output_dir(out, inputs=[source])
    else:
        check_output_file(out, inputs=[source])
    name = Path(source).name if source is not None else ""
    if params.to == "burrtools":
        from .burrtools import xmpuzzle_bytes

        write_bytes_atomic(out, xmpuzzle_bytes(puzzle, source=name))
        files = [out.name]
    elif params.to == "step":
        from .cad import step_bytes

        write_bytes_atomic(out, step_bytes(puzzle, k))
        files = [out.name]
    else:
        files = _write_stl(puzzle, k, out, name)
    return {
        "to": params.to,
        "path": str(out),
        "files": files,
        "form": None if k is None else puzzle.forms[k].name,
        "pieces": len(puzzle.pieces),
        "forms": [f.name for f in puzzle.forms],
    }


def _write_stl(puzzle: Puzzle, k: int, out: Path, source: str) -> list[str]:
    from dissect import __version__

    from .cad import piece_names, stl_files
    from .solid import MIN_INSET_MM

    files = stl_files(puzzle, k)
    names = piece_names(puzzle)
    index = {
        "format": "dissect-export",
        "to": "stl",
        "source": source,
        "form": puzzle.forms[k].name,
        "units": "mm",
        "voxel_size_mm": float(puzzle.voxel_size_mm),
        "inset_mm": MIN_INSET_MM,
        "pieces": [
            {"id": p.id, "file": f"{names[p.id]}.stl", "voxels": p.size}
            for p in sorted(puzzle.pieces, key=lambda p: p.id)
        ],
        "tool_version": __version__,
    }
    with replaced_dir(out) as tmp:
        for fname, data in files.items():
            write_bytes_atomic(tmp / fname, data)
        write_json_atomic(tmp / "export.json", index)
    return sorted(files) + ["export.json"]
