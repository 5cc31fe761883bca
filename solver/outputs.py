"""Writing a solver run's output directory (`dissect design`, `dissect interlock`).

On success DIR/puzzle.json, DIR/report.json, a picture per form
(DIR/<form>.png) and DIR/overview.png; on failure DIR/partial/report.json plus
whatever the caller's partial writer adds, never DIR/puzzle.json. Everything
is staged and moved into place only at the end (dissect.io.staged_output); a
success removes a stale partial/ of an earlier failure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from dissect.core.io import staged_output, write_json_atomic
from dissect.core.puzzle import save
from dissect.render.preview import form_image, puzzle_overview


def write_run(
    out_dir, puzzle, report: dict, write_partial: Callable[[Path], None] | None = None
) -> None:
    """`puzzle` (solver.puzzle.Puzzle, or None for a failed run) and its
    report into out_dir; `write_partial(dir)` adds a failed run's partial
    result to DIR/partial/."""
    with staged_output(out_dir, stale=("partial",)) as tmp:
        if puzzle is not None:
            save(puzzle, tmp / "puzzle.json")
            for f in puzzle.forms:
                form_image(f.labels).save(tmp / f"{f.name}.png")
            puzzle_overview(puzzle).save(tmp / "overview.png")
            write_json_atomic(tmp / "report.json", report)
        else:
            part = tmp / "partial"
            part.mkdir()
            write_json_atomic(part / "report.json", report)
            if write_partial is not None:
                write_partial(part)
