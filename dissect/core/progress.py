"""Progress: the one callback type every stage reports its work through, and its displays.

    Progress = Callable[[int | None, int | None, str], None]
# a construction search's own step: progress(pieces placed, its statistics or phase)
SearchProgress = Callable[[int, object], None]
    progress(done, total, note)

`done` of `total` steps of the work are finished (either is None when it is
not known: the exact interlocking search counts conflicts, not pieces);
`note` says what was done last ("piece 3: label", "sofa drop-soft-2"). A
stage's `total` may grow as the work becomes known (fab, once the plates are
packed). Every public function that reports progress (dissect.fab.fabricate,
dissect.sim.simulate, dissect.manual.write_manual, dissect.solver.design.design,
dissect.solver.interlock.run_interlock, ...) takes `progress: Progress | None`
and calls it after each step; `dissect build` tells each stage's Progress to
the batch's `watch` as well. Inside the designer the construction searches
report a step of their own, `SearchProgress`: progress(depth, info) with
the pieces placed and the search's statistics or phase (design.search.search,
design.planned, interlock.tree), which `design` and `run_interlock` turn into
a Progress.

`ProgressBar` draws one on stderr and is itself a Progress; `MultiProgress`
keeps a line per worker (a seed of a portfolio, a job of a batch).
On a terminal they redraw in place; elsewhere (logs, CI) they print a line at
most every few seconds so logs stay short. `quiet=True` silences them.
"""

import sys
import time
from collections.abc import Callable

Progress = Callable[[int | None, int | None, str], None]
# a construction search's own step: progress(pieces placed, its statistics or phase)
SearchProgress = Callable[[int, object], None]


class _Display:
    """What both displays share: the stream, whether it is a terminal, and the
    pace of redrawing (at most every `min_interval` s on a terminal, every 5 s
    in a log)."""

    def __init__(self, label: str, quiet: bool, stream, min_interval: float):
        self.label = label
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.start = time.monotonic()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.min_interval = min_interval if self.tty else 5.0
        self._last = 0.0

    def _due(self, force: bool) -> bool:
        """Whether to draw now (and if so, the clock starts again)."""
        if self.quiet:
            return False
        now = time.monotonic()
        if not force and now - self._last < self.min_interval:
            return False
        self._last = now
        return True


class ProgressBar(_Display):
    """One line of progress on stderr; `bar(done, total, note)` makes it a Progress."""

    def __init__(
        self,
        label: str,
        total: int | None = None,
        quiet: bool = False,
        stream=None,
        min_interval: float = 0.1,
    ):
        super().__init__(label, quiet, stream, min_interval)
        self.total = total
        self._shown = False

    def elapsed(self) -> float:
        return time.monotonic() - self.start

    def __call__(self, done: int | None, total: int | None, note: str = "") -> None:
        """Progress: `done` of `total` (the total may change between calls)."""
        self.total = total
        self.update(done, note)

    def update(self, done: int | None = None, note: str = "", force: bool = False) -> None:
        if not self._due(force):
            return
        parts = [self.label]
        if done is not None and self.total:
            width = 20
            fill = int(width * min(done, self.total) / self.total)
            parts.append("[" + "#" * fill + "." * (width - fill) + f"] {done}/{self.total}")
        elif done is not None:
            parts.append(str(done))
        if note:
            parts.append(note)
        parts.append(f"{self.elapsed():.1f}s")
        line = " ".join(parts)
        if self.tty:
            self.stream.write("\r\x1b[2K" + line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
        self._shown = True

    def close(self, note: str = "") -> None:
        if self.quiet:
            return
        if note or self._shown:
            self.update(note=note, force=True)
        if self.tty and self._shown:
            self.stream.write("\n")
            self.stream.flush()


def warn(message: str) -> None:
    """One-line warning on stderr (always shown: warnings are not progress)."""
    sys.stderr.write(f"dissect: warning: {' '.join(str(message).split())}\n")
    sys.stderr.flush()


class MultiProgress(_Display):
    """One line per worker (a seed of a portfolio, a job of a batch) on stderr.

    On a terminal the block of lines is redrawn in place; elsewhere every
    line is printed again at most every few seconds (and when a line's
    state changes to a final one). `set(key, text)` replaces a line."""

    def __init__(
        self, label: str, keys, quiet: bool = False, stream=None, min_interval: float = 0.2
    ):
        super().__init__(label, quiet, stream, min_interval)
        self.keys = list(keys)
        self.lines = {k: "waiting" for k in self.keys}
        self._drawn = 0

    def set(self, key, text: str, force: bool = False) -> None:
        if self.lines.get(key) == text:
            return
        self.lines[key] = text
        self.draw(force=force)

    def draw(self, force: bool = False) -> None:
        if not self._due(force):
            return
        rows = [f"{self.label} {k}: {self.lines[k]}" for k in self.keys]
        if self.tty:
            up = f"\x1b[{self._drawn}F" if self._drawn else ""
            self.stream.write(up + "".join("\x1b[2K" + r + "\n" for r in rows))
            self._drawn = len(rows)
        else:  # a log: only the lines that changed since they were last printed
            shown = getattr(self, "_shown", {})
            self.stream.write(
                "".join(r + "\n" for k, r in zip(self.keys, rows) if shown.get(k) != r)
            )
            self._shown = dict(zip(self.keys, rows))
        self.stream.flush()

    def close(self) -> None:
        if not self.quiet and self.tty:
            self.draw(force=True)
