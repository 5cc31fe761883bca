"""A small progress display on stderr.

On a terminal it redraws one line; elsewhere (logs, CI) it prints a line at
most every few seconds so logs stay short. `quiet=True` silences it.
"""

import sys
import time


class Progress:
    def __init__(
        self,
        label: str,
        total: int | None = None,
        quiet: bool = False,
        stream=None,
        min_interval: float = 0.1,
    ):
        self.label = label
        self.total = total
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.start = time.monotonic()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.min_interval = min_interval if self.tty else 5.0
        self._last = 0.0
        self._shown = False

    def elapsed(self) -> float:
        return time.monotonic() - self.start

    def update(self, done: int | None = None, note: str = "", force: bool = False) -> None:
        if self.quiet:
            return
        now = time.monotonic()
        if not force and now - self._last < self.min_interval:
            return
        self._last = now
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
