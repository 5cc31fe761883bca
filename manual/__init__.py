"""The manual stage: puzzle.json (+ fab manifest, sim report, read as files) -> a PDF and HTML
assembly manual.

Folder manual/, installed as `dissect.manual`; `write_manual` is the entry
point of `dissect manual` and `dissect build`. From a puzzle.json (and optionally the fab manifest and the sim report) it
writes a PDF and a self-contained HTML manual: cover, parts list, one page
per assembly / disassembly step of every form, and a check page. See
docs/manual.md. This package imports nothing heavy at import time, so the
command line stays fast; `write_manual` loads the rendering code on first use.
"""


def write_manual(
    puzzle, out_dir, fab_dir=None, sim_report=None, gif=False, progress=None, **options
) -> dict:
    """Write DIR/manual.pdf, DIR/manual.html (+ images/, manual.json, reconfigure.gif with gif=True).

    puzzle: a solver.puzzle.Puzzle or a path to puzzle.json; fab_dir: the
    `dissect fab` output directory; sim_report: path to (or dict of) the
    `dissect sim` report; progress: optional callable progress(done, total, note).
    Options: title (str), image_width (pixels, default 1000).
    Returns {"pdf", "html", "gif", "index", "images", "pages", "steps", "valid", "warnings", "dir"}."""
    from .writer import write_manual as _write

    return _write(
        puzzle,
        out_dir,
        fab_dir=fab_dir,
        sim_report=sim_report,
        gif=gif,
        progress=progress,
        **options,
    )


__all__ = ["write_manual"]
