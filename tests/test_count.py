"""`dissect count`: the distinct assemblies of a form, on cases small enough to count by hand.

What is counted (solver/count.py): rotations of the whole form once,
congruent pieces interchangeable, no mirror images.
"""

import json

import numpy as np
import pytest

from dissect.core import samples
from dissect.core.errors import InputError
from dissect.core.puzzle import save
from dissect.solver.count import (
    count_form,
    count_puzzle,
    form_symmetries,
    shape_key,
    summary_line,
)
from dissect.solver.countparams import CountParams


def grid(cells_by_piece: dict[int, list[tuple]], dims) -> np.ndarray:
    g = np.zeros(dims, dtype=np.int32)
    for pid, cells in cells_by_piece.items():
        for c in cells:
            g[c] = pid
    return g


def pieces_of(labels: np.ndarray) -> dict[int, np.ndarray]:
    return {
        int(p): np.argwhere(labels == p) - np.argwhere(labels == p).min(0)
        for p in np.unique(labels)
        if p
    }


def count(labels, **kw):
    return count_form(labels, pieces_of(labels), time_limit_s=kw.pop("t", 60.0), **kw)


def test_p_pentomino_has_two_assemblies():
    """The P pentomino (a plate: (0,0) (1,0) (0,1) (1,1) (0,2)) from a domino and
    an L tromino: the domino fills (0,1)-(0,2) or (0,0)-(1,0), the L the rest;
    every other domino leaves no L. The plate has no rotation of its own
    (turned over it is the mirror P), so both count: 2."""
    lab = grid({1: [(0, 1, 0), (0, 2, 0)], 2: [(0, 0, 0), (1, 0, 0), (1, 1, 0)]}, (2, 3, 1))
    rep = count(lab, name="P")
    assert rep["symmetries"] == 1
    assert (rep["assemblies"], rep["complete"], rep["unique"]) == (2, True, False)
    assert rep["verdict"] == "2 solutions"
    assert rep["come_apart"] == 2  # both slide apart in the plane


def test_a_symmetric_form_counts_its_turns_once():
    """A 2 x 2 square from an L tromino and a single voxel: the voxel can take
    any of the 4 corners, but those are the square turned about z: 1 (the
    square has 8 rotations: 4 about z, each also turned over). The
    3-voxel bar from a domino and a voxel: the two ends are the bar turned: 1."""
    square = grid({1: [(0, 0, 0)], 2: [(1, 0, 0), (0, 1, 0), (1, 1, 0)]}, (2, 2, 1))
    rep = count(square)
    assert rep["symmetries"] == 8
    assert (rep["assemblies"], rep["complete"], rep["verdict"]) == (1, True, "unique")
    bar = grid({1: [(0, 0, 0)], 2: [(1, 0, 0), (2, 0, 0)]}, (3, 1, 1))
    rep = count(bar)
    assert rep["symmetries"] == 8  # 4 turns about x, each also end over end
    assert rep["verdict"] == "unique" and rep["symmetry_breaker"] is not None


def test_congruent_pieces_are_interchangeable():
    """A 2 x 2 x 2 cube from 4 dominoes has 9 tilings: the 3 with every domino
    parallel (one up to turning the cube) and 6 of two 2 x 2 layers whose
    dominoes cross (one too); swapping dominoes is no new assembly: 2."""
    cube = grid({1: [(0, 0, 0), (1, 0, 0)], 2: [(0, 1, 0), (1, 1, 0)],
                 3: [(0, 0, 1), (1, 0, 1)], 4: [(0, 1, 1), (1, 1, 1)]}, (2, 2, 2))  # fmt: skip
    rep = count(cube)
    assert rep["congruent"] == [[1, 2, 3, 4]]
    assert rep["symmetries"] == 24
    assert (rep["assemblies"], rep["complete"], rep["verdict"]) == (2, True, "2 solutions")
    # the 4 x 1 x 1 bar from two dominoes: only one way
    bar = grid({1: [(0, 0, 0), (1, 0, 0)], 2: [(2, 0, 0), (3, 0, 0)]}, (4, 1, 1))
    assert count(bar)["verdict"] == "unique"


def test_a_plate_turned_over_is_the_same_assembly():
    """Two L trominoes in a 2 x 3 plate: two tilings, mirror images of each
    other in the plane, so one is the other turned over: 1 assembly."""
    lab = grid(
        {1: [(0, 0, 0), (1, 0, 0), (0, 1, 0)], 2: [(1, 1, 0), (0, 2, 0), (1, 2, 0)]}, (2, 3, 1)
    )
    rep = count(lab)
    assert rep["verdict"] == "unique" and rep["congruent"] == [[1, 2]]


def test_a_stopped_search_says_at_least():
    cube = samples.nested_cups_grid()
    rep = count(cube, t=1e-9, name="cups")
    assert rep["complete"] is False and rep["unique"] is None
    assert rep["verdict"].startswith("at least 1, search stopped at ")


def test_pieces_that_do_not_fill_the_form_are_refused():
    lab = grid({1: [(0, 0, 0)], 2: [(1, 0, 0)]}, (2, 1, 1))
    with pytest.raises(InputError, match="voxels"):
        count_form(lab, {1: np.zeros((1, 3), int), 2: np.array([[0, 0, 0], [1, 0, 0]])},
                   time_limit_s=5)  # fmt: skip


def test_shape_key_and_symmetries():
    l_piece = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    assert shape_key(l_piece) == shape_key(np.array([[0, 0, 0], [0, 1, 0], [0, 1, 1]]))
    assert shape_key(l_piece) != shape_key(np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]]))
    assert len(form_symmetries(np.ones((2, 3, 4), bool))) == 4
    assert len(form_symmetries(np.ones((3, 3, 3), bool))) == 24


def test_count_puzzle_and_cli(cli, tmp_path):
    """Every form of the nested cups (the second is the first turned): unique."""
    puzzle = samples.nested_cups(forms=2)
    rep = count_puzzle(puzzle, CountParams(count_time_limit_s=30))
    assert [f["verdict"] for f in rep["forms"]] == ["unique", "unique"]
    assert rep["parameters"] == {"count_time_limit_s": 30, "mirror_images": False}
    path = tmp_path / "cups.json"
    save(puzzle, path)
    r = cli("count", path, "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert [f["assemblies"] for f in data["forms"]] == [1, 1]
    assert summary_line(data["forms"][0]).startswith("cups_a: unique (1 of 1 come apart")
    r = cli("count", path, "--time-limit", "-1")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--time-limit" in r.stderr


def test_manual_reads_the_count_of_a_report(tmp_path):
    """`dissect manual --count`: report.json's `count` or `dissect count --json`,
    refused (one line) when it has no count or counts other forms."""
    from dissect.cli.cmd_manual import read_count

    puzzle = samples.nested_cups(forms=2)
    rep = count_puzzle(puzzle, CountParams(count_time_limit_s=30))
    (tmp_path / "count.json").write_text(json.dumps(rep))
    (tmp_path / "report.json").write_text(json.dumps({"seed": 1, "count": rep}))
    assert read_count(tmp_path / "count.json", puzzle) == rep
    assert read_count(tmp_path / "report.json", puzzle) == rep
    (tmp_path / "other.json").write_text(json.dumps({"seed": 1}))
    with pytest.raises(InputError, match="no count of assemblies"):
        read_count(tmp_path / "other.json", puzzle)
    with pytest.raises(InputError, match="counts the forms"):
        read_count(tmp_path / "count.json", samples.nested_cups(forms=1))
