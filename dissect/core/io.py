"""Atomic output.

Every file the tool writes goes to a temporary file in the same directory and
is renamed into place only when complete, so a crash or Ctrl-C never leaves a
half-written file and never clobbers an existing good output. Commands that
write a directory of outputs stage them all in a sibling temporary directory
(`staged_output`) and move them into the destination only when the whole run
succeeded.
"""

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

from . import jsonfmt
from .errors import InputError


def write_bytes_atomic(path, data: bytes) -> None:
    """Write `data` to `path` via a temp file + rename (atomic on POSIX)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text_atomic(path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path, obj) -> None:
    """Deterministic JSON (see `dissect.jsonfmt`) written atomically."""
    write_text_atomic(path, jsonfmt.dumps(obj))


def check_output_dir(path) -> Path:
    """Validate an `-o DIR` argument before any work is done (exit 2 if unusable)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"output {path} exists and is not a directory")
    parent = path.resolve().parent
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK):
        raise InputError(f"output directory {path} is not writable")
    return path


def _merge_into(src: Path, dst: Path) -> None:
    """Move every file under src into dst, each by an atomic rename."""
    dst.mkdir(parents=True, exist_ok=True)
    for entry in sorted(src.iterdir()):
        target = dst / entry.name
        if entry.is_dir() and not entry.is_symlink():
            if target.exists() and not target.is_dir():
                target.unlink()
            _merge_into(entry, target)
        else:
            if target.is_dir():
                shutil.rmtree(target)
            os.replace(entry, target)


def remove_path(p: Path) -> None:
    """Delete a file, symlink or directory tree; nothing when it is absent."""
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p)
    elif p.exists() or p.is_symlink():
        p.unlink()


@contextlib.contextmanager
def staged_output(final_dir, stale=()):
    """Yield a temporary directory beside `final_dir`; on success move its
    contents into `final_dir` (file by file, each atomically); on any failure
    (including KeyboardInterrupt) delete it and leave `final_dir` untouched.
    `stale`: names of entries in `final_dir` that a successful output
    replaces as a whole: they are removed after the merge unless the new
    output has them (e.g. an earlier failure's `partial/` once a run succeeds)."""
    final_dir = Path(final_dir)
    parent = final_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{final_dir.name}.", suffix=".partial"))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    try:
        fresh = {e.name for e in tmp.iterdir()}
        _merge_into(tmp, final_dir)
        for name in stale:
            if name not in fresh:
                remove_path(final_dir / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
