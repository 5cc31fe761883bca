"""The manual stage: puzzle.json (+ fab manifest, sim report, read as files) -> a PDF and HTML
assembly manual.

Folder manual/, installed as `dissect.manual`. Entry point:
`write_manual(puzzle, out_dir, fab_dir=None, sim_report=None, gif=False, progress=None,
title=None, image_width=1000) -> dict` (manual.writer), used by `dissect manual`
and `dissect build`. From a puzzle (and optionally the fab manifest and the sim
report) it writes a PDF and a self-contained HTML manual: cover, parts list,
one page per assembly / disassembly step of every form, and a check page. See
docs/manual.md. Imported on first use (dissect.core.lazy), so the command
line stays fast.
"""

from dissect.core.lazy import entry_points

__all__ = ["write_manual"]
__getattr__, __dir__ = entry_points(__name__, {"write_manual": ".writer:write_manual"})
