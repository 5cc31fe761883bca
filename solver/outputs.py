"""Writing a solver run's output directory (`dissect design`, `dissect interlock`).

On success DIR/puzzle.json, DIR/report.json, a picture per form
(DIR/<form>.png) and DIR/overview.png; on failure DIR/partial/report.json plus
whatever the caller's partial writer adds, never DIR/puzzle.json. A success
replaces DIR whole (dissect.core.io.replaced_dir: built in a sibling folder and
swapped in, so a stale partial/ of an earlier failure goes too); a failure
leaves the earlier result in DIR whole and replaces only DIR/partial/.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from dissect.core.io import replaced_dir, write_json_atomic
from dissect.core.puzzle import Puzzle, save
from dissect.render.preview import form_image, puzzle_overview


def write_run(
    out_dir,
    puzzle: Puzzle | None,
    report: dict,
    write_partial: Callable[[Path], None] | None = None,
) -> None:
    """`puzzle` (a dissect.core.puzzle.Puzzle, or None for a failed run) and its
    report into out_dir; `write_partial(dir)` adds a failed run's partial
    result to DIR/partial/."""
    if puzzle is not None:
        with replaced_dir(out_dir) as tmp:
            save(puzzle, tmp / "puzzle.json")
            for f in puzzle.forms:
                form_image(f.labels).save(tmp / f"{f.name}.png")
            puzzle_overview(puzzle).save(tmp / "overview.png")
            write_json_atomic(tmp / "report.json", report)
    else:
        with replaced_dir(Path(out_dir) / "partial") as part:
            write_json_atomic(part / "report.json", report)
            if write_partial is not None:
                write_partial(part)
