"""Atomic output.

Every file the tool writes goes to a temporary file in the same directory and
is renamed into place only when complete, so a crash or Ctrl-C never leaves a
half-written file and never clobbers an existing good output. Commands that
write a folder of outputs build the whole folder in a sibling temporary
folder and swap it in for the old one by renames (`replaced_dir`): a reader
sees the old result or the new one, never a mix, and on failure the old
result stays whole. Files get the permissions of the user's umask.
"""

import contextlib
import ctypes
import errno
import os
import shutil
import sys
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
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp makes 0600; use the umask like open() does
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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# What a folder written by one of the commands holds; a non-empty folder
# with none of these is not replaced (it may be the user's own folder).
OUTPUT_MARKERS = (
    "puzzle.json",
    "report.json",
    "partial",
    "manifest.json",
    "sim.json",
    "manual.json",
    "voxelization.json",
    "calibration.json",
    "export.json",
)


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def check_output_dir(path, inputs=()) -> Path:
    """Validate an output folder before any work is done (InputError, exit 2,
    if unusable). The folder is replaced whole by `replaced_dir`, so it must
    not hold the working directory or one of `inputs` (paths the run reads),
    and an existing non-empty folder must be an earlier output (OUTPUT_MARKERS)."""
    if str(path) == "":
        raise InputError("the output folder name is empty")
    path = Path(path)
    try:
        if path.exists() or path.is_symlink():
            if not path.is_dir():
                raise InputError(f"output {path} exists and is not a folder")
            if not os.access(path, os.W_OK | os.X_OK):
                raise InputError(f"output folder {path} is not writable")
        target = path.resolve()
        if _inside(Path.cwd().resolve(), target):
            raise InputError(
                f"output folder {path} is (or holds) the current folder; it is replaced "
                "whole: choose another folder"
            )
        for inp in inputs:
            if inp is not None and _inside(Path(inp).resolve(), target):
                raise InputError(
                    f"output folder {path} holds the input {inp}; it is replaced whole: "
                    "write to another folder"
                )
        if (
            path.is_dir()
            and any(path.iterdir())
            and not any((path / m).exists() for m in OUTPUT_MARKERS)
        ):
            raise InputError(
                f"output folder {path} holds files that are not an output of dissect; "
                "it would be replaced whole: choose a new or empty folder"
            )
        probe = target.parent
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir():
            raise InputError(f"output {path}: {probe} is not a folder")
        # The real test: can a sibling folder be made there (read-only file
        # systems, /proc, folders of another user)?
        os.rmdir(tempfile.mkdtemp(dir=probe, prefix=".dissect-probe-"))
    except OSError as exc:
        raise InputError(
            f"output folder {path} cannot be written ({exc.strerror or exc})"
        ) from None
    return path


def check_output_file(path, inputs=()) -> Path:
    """Validate an output file before any work is done (InputError, exit 2, if
    unusable): not a folder, not one of `inputs`, and a file can be made
    beside it (it is then written by `write_bytes_atomic`: aside, and renamed
    over the old one only when complete)."""
    if str(path) == "":
        raise InputError("the output file name is empty")
    path = Path(path)
    try:
        if path.is_dir():
            raise InputError(f"output {path} is a folder: name a file")
        target = path.resolve()
        for inp in inputs:
            if inp is not None and Path(inp).resolve() == target:
                raise InputError(f"output {path} is the input {inp}: write to another file")
        probe = target.parent
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir():
            raise InputError(f"output {path}: {probe} is not a folder")
        fd, tmp = tempfile.mkstemp(dir=probe, prefix=".dissect-probe-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise InputError(f"output file {path} cannot be written ({exc.strerror or exc})") from None
    return path


def remove_path(p: Path) -> None:
    """Delete a file, symlink or directory tree; nothing when it is absent."""
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p)
    elif p.exists() or p.is_symlink():
        p.unlink()


def _exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths in one atomic step (Linux renameat2
    RENAME_EXCHANGE); False when the system or file system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EPERM, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def swap_in(new, target) -> None:
    """Put the folder `new` in place of `target` (absent or a folder) by
    renames, so that `target` is the old folder or the new one, never a mix;
    then delete the old one. InputError (exit 2) when the swap is refused;
    the old folder is then unchanged. A leftover old folder that cannot be
    deleted is reported as a warning (the new result is in place)."""
    from .progress import warn

    new, target = Path(new), Path(target)
    old = holder = None
    try:
        if not (target.exists() or target.is_symlink()):
            os.rename(new, target)
            return
        if _exchange(new, target):
            old = new.with_name(new.name.removesuffix(".new") + ".old")
            try:  # the old folder now sits at the temporary name
                os.rename(new, old)
            except OSError:
                old = new
        else:
            holder = Path(
                tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".old")
            )
            old = holder / target.name
            os.rename(target, old)
            try:
                os.rename(new, target)
            except BaseException:
                os.rename(old, target)
                raise
    except OSError as exc:
        why = exc.strerror or exc
        if holder is not None and old is not None and old.exists() and not target.exists():
            raise InputError(
                f"cannot replace the output folder {target} ({why}); the previous "
                f"output is in {old}"
            ) from None
        if holder is not None:
            shutil.rmtree(holder, ignore_errors=True)
        raise InputError(
            f"cannot replace the output folder {target} ({why}); it was left as it was"
        ) from None
    try:
        shutil.rmtree(holder or old)
    except OSError as exc:
        warn(
            f"the new output is in {target}, but the previous one could not be deleted: "
            f"{holder or old} is left behind ({exc.strerror or exc})"
        )


@contextlib.contextmanager
def replaced_dir(final_dir):
    """Yield an empty temporary folder beside `final_dir`; when the block
    ends normally it replaces `final_dir` whole (`swap_in`). On any failure
    (KeyboardInterrupt included) it is deleted and `final_dir` is untouched;
    folders created above `final_dir` for it are removed again."""
    target = Path(final_dir).resolve()
    created = []
    probe = target.parent
    while not probe.exists():
        created.append(probe)
        probe = probe.parent
    try:
        for d in reversed(created):
            d.mkdir()
        tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".new"))
    except OSError as exc:
        _remove_empty(created)
        raise InputError(
            f"output folder {final_dir} cannot be written ({exc.strerror or exc})"
        ) from None
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700
        swap_in(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_empty(created)
        raise


def _remove_empty(folders) -> None:
    for d in folders:  # deepest first
        with contextlib.suppress(OSError):
            d.rmdir()
