"""dissect.core.io: output folders replaced whole, atomic files with the umask's permissions."""

import os

import pytest

from dissect.core import io as dio
from dissect.core.errors import InputError
from dissect.core.io import check_output_dir, replaced_dir, write_json_atomic


def _tree(root):
    return {
        str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


def test_success_replaces_the_folder_whole(tmp_path):
    out = tmp_path / "out"
    (out / "partial").mkdir(parents=True)
    (out / "partial" / "report.json").write_text("old failure")
    (out / "puzzle.json").write_text("old")
    with replaced_dir(out) as tmp:
        (tmp / "puzzle.json").write_text("new")
    assert _tree(out) == {"puzzle.json": b"new"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # nothing left beside it


def test_failure_leaves_everything_as_it_was(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "puzzle.json").write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with replaced_dir(out) as tmp:
            (tmp / "puzzle.json").write_text("half")
            raise KeyboardInterrupt
    assert (out / "puzzle.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temp dir left behind


def test_folders_made_for_a_failed_output_are_removed(tmp_path):
    with pytest.raises(RuntimeError):
        with replaced_dir(tmp_path / "a" / "b" / "out"):
            raise RuntimeError
    assert list(tmp_path.iterdir()) == []


def test_a_refused_swap_keeps_the_old_result_whole(tmp_path, monkeypatch):
    """Issue 18, item 1: the old result stays whole when the swap fails (the
    immutable report.json of the issue), with one InputError line."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "puzzle.json").write_text("seed 1")
    (out / "report.json").write_text("seed 1")
    monkeypatch.setattr(dio, "_exchange", lambda a, b: False)
    real = os.rename

    def rename(src, dst):
        if str(dst) == str(out) and str(src).endswith(".new"):
            raise PermissionError(1, "Operation not permitted", str(dst))
        return real(src, dst)

    monkeypatch.setattr(dio.os, "rename", rename)
    with pytest.raises(InputError, match="cannot replace the output folder .* left as it was"):
        with replaced_dir(out) as tmp:
            (tmp / "puzzle.json").write_text("seed 2")
            (tmp / "report.json").write_text("seed 2")
    assert _tree(out) == {"puzzle.json": b"seed 1", "report.json": b"seed 1"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_an_old_folder_that_cannot_be_deleted_is_a_warning(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text("old")
    real = dio.shutil.rmtree

    def rmtree(p, *a, **k):
        if k.get("ignore_errors"):
            return real(p, *a, **k)
        raise PermissionError(1, "Operation not permitted", str(p))

    monkeypatch.setattr(dio.shutil, "rmtree", rmtree)
    with replaced_dir(out) as tmp:
        (tmp / "report.json").write_text("new")
    assert (out / "report.json").read_text() == "new"
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "could not be deleted" in err


def test_files_and_folders_follow_the_umask(tmp_path):
    """Issue 18, item 5: JSON/STL were 0600 (mkstemp), folders 0700 (mkdtemp)."""
    old = os.umask(0o022)
    try:
        with replaced_dir(tmp_path / "out") as tmp:
            write_json_atomic(tmp / "a.json", {"x": 1})
        assert (tmp_path / "out" / "a.json").stat().st_mode & 0o777 == 0o644
        assert (tmp_path / "out").stat().st_mode & 0o777 == 0o755
    finally:
        os.umask(old)


@pytest.mark.parametrize(
    "case, words",
    [
        ("file", "exists and is not a folder"),
        ("under_file", "is not a folder"),
        ("foreign", "not an output of dissect"),
        ("holds_input", "holds the input"),
        ("cwd", "current folder"),
        ("unwritable", "is not writable"),
        ("proc", "cannot be written"),
    ],
)
def test_unusable_output_folders(tmp_path, monkeypatch, case, words):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    inputs = ()
    target = tmp_path / "out"
    if case == "file":
        target = tmp_path / "afile"
    elif case == "under_file":
        target = tmp_path / "afile" / "sub"
    elif case == "foreign":
        target.mkdir()
        (target / "thesis.tex").write_text("mine")
    elif case == "holds_input":
        target.mkdir()
        (target / "puzzle.json").write_text("{}")
        inputs = (target / "puzzle.json",)
    elif case == "cwd":
        target = tmp_path
    elif case == "unwritable":
        target.mkdir()
        monkeypatch.setattr(dio.os, "access", lambda p, mode: False)
    elif case == "proc":
        target = "/proc/dissect-test"
    with pytest.raises(InputError, match=words):
        check_output_dir(target, inputs)
