"""dissect.io.staged_output: all-or-nothing outputs."""

import pytest

from dissect.core.io import staged_output


def test_success_merges_and_replaces_stale_entries(tmp_path):
    out = tmp_path / "out"
    (out / "partial").mkdir(parents=True)
    (out / "partial" / "report.json").write_text("old failure")
    (out / "keep.txt").write_text("kept")
    with staged_output(out, stale=("partial",)) as tmp:
        (tmp / "puzzle.json").write_text("new")
    assert (out / "puzzle.json").read_text() == "new"
    assert (out / "keep.txt").read_text() == "kept"
    assert not (out / "partial").exists()


def test_failure_leaves_everything_as_it_was(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "puzzle.json").write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with staged_output(out, stale=("puzzle.json",)) as tmp:
            (tmp / "puzzle.json").write_text("half")
            raise KeyboardInterrupt
    assert (out / "puzzle.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temp dir left behind


def test_a_new_failure_keeps_the_old_result_and_adds_its_partial(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "puzzle.json").write_text("old")
    with staged_output(out, stale=("partial",)) as tmp:
        (tmp / "partial").mkdir()
        (tmp / "partial" / "report.json").write_text("why")
    assert (out / "puzzle.json").read_text() == "old"
    assert (out / "partial" / "report.json").read_text() == "why"
