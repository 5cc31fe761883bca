"""`dissect interlock`: one shape cut into interlocking pieces.

Results are checked three ways: by `dissect.core.verify` (what `dissect verify`
runs), by the method's own check, and here by brute force over every subset
of pieces (which sets can translate along which directions), which is also
how the checker's conventional/recursive interlocking report is tested."""

import itertools
import json

import numpy as np
import pytest

from dissect.core.errors import InputError
from dissect.core.grid import DIR_INDEX, DIR_NAMES, shift
from dissect.core.puzzle import load
from dissect.core.verify import verify
from dissect.solver.interlock import exact as interlock_sat
from dissect.solver.interlock.methods import interlock, size_bounds, to_puzzle
from dissect.solver.interlock.request import Request
from dissect.solver.interlock.shape import load_shape, primitive

# --------------------------------------------------------------- brute force


def mobile(labels: np.ndarray, S, present, d: int) -> bool:
    """Can the pieces S translate one voxel along d without hitting the other
    pieces of `present`? (No voxel of S has its d-neighbour in the others.)"""
    inS = np.isin(labels, list(S))
    rest = np.isin(labels, [p for p in present if p not in S])
    return not (inS & shift(rest, d, fill=False)).any()


def moves(labels, present):
    """{subset (tuple): [directions]} for every nonempty proper subset that moves."""
    out = {}
    for k in range(1, len(present)):
        for S in itertools.combinations(present, k):
            ds = [d for d in range(6) if mobile(labels, S, present, d)]
            if ds:
                out[S] = ds
    return out


def brute_generalized(labels, present) -> bool:
    return all(len(ds) <= 1 for ds in moves(labels, present).values())


def brute_key(labels, present):
    """The single key of a conventional interlocking assembly (>= 3 pieces):
    the piece k such that the only sets that move are {k} and the others."""
    mv = set(moves(labels, present))
    for key in present:
        if mv == {(key,), tuple(p for p in present if p != key)}:
            return key
    return None


def brute_recursive(labels, order) -> bool:
    """Every intermediate assembly of >= 3 pieces is interlocking with the next piece as key."""
    present = sorted(set(np.unique(labels).tolist()) - {0})
    for pid in order:
        if len(present) < 3:
            break
        if brute_key(labels, present) != pid:
            return False
        present.remove(pid)
    return True


def cube(n=4):
    return np.ones((n, n, n), bool)


def solved(m, model="generalized", equal=True, method="exact", seed=0, shape="cube:4"):
    sh = primitive(shape)
    res = interlock(
        sh.occupancy,
        Request(m, equal=equal, model=model, method=method, seed=seed, time_limit_s=60.0),
    )
    assert res.labels is not None, res.report
    return sh, res, to_puzzle(sh, res.labels, res.directions, 8.0, {"seed": seed})


# -------------------------------------------------------------------- shapes


def test_primitives():
    assert primitive("cube:4").occupancy.shape == (4, 4, 4)
    b = primitive("box:4x3x6")
    assert b.occupancy.shape == (4, 3, 6) and b.occupancy.all() and b.name == "box4x3x6"
    assert b.source == {"primitive": "box:4x3x6", "dims": [4, 3, 6]}


@pytest.mark.parametrize(
    "spec, message",
    [
        ("sphere:3", "unknown primitive 'sphere'"),
        ("cube:0", "sides must be 1..64"),
        ("cube:four", "write cube:N"),
        ("box:4x4", "write box:AxBxC"),
        ("/nonexistent/shape.stl", "no such file"),
    ],
)
def test_bad_shapes(spec, message):
    with pytest.raises(InputError, match=message):
        load_shape(spec)


def test_size_bounds():
    assert size_bounds(64, 10, True) == (6, 7)
    assert size_bounds(64, 8, True) == (8, 8)
    assert size_bounds(64, 10, False) == (4, 8)  # [0.6 M, 1.4 M], M = 6.4


# -------------------------------------------------------------------- methods


@pytest.mark.parametrize("m", [4, 6])
def test_exact_generalized_equal(m):
    sh, res, puzzle = solved(m)
    sizes = np.bincount(res.labels.ravel())[1:]
    assert len(sizes) == m and sizes.max() - sizes.min() <= 1 and sizes.sum() == 64
    rep = verify(puzzle)
    assert rep["valid"], rep["reasons"]
    assert brute_generalized(res.labels, list(range(1, m + 1)))
    fr = rep["forms"][0]
    assert fr["deleted_boundary"] == fr["deleted_internal"] == fr["added"] == 0
    # the checker's conventional/recursive report agrees with brute force
    present = list(range(1, m + 1))
    assert fr["conventional_interlocking"]["key"] == brute_key(res.labels, present)
    assert fr["recursive_interlocking"]["interlocking"] == brute_recursive(
        res.labels, list(range(1, m))
    )


@pytest.mark.parametrize("m, seed", [(4, 0), (5, 1)])
def test_exact_recursive(m, seed):
    sh, res, puzzle = solved(m, "recursive", seed=seed)
    rep = verify(puzzle)
    assert rep["valid"], rep["reasons"]
    fr = rep["forms"][0]
    assert fr["conventional_interlocking"] == {"interlocking": True, "key": 1}
    assert fr["recursive_interlocking"] == {"interlocking": True}
    assert brute_recursive(res.labels, list(range(1, m)))
    # the puzzle's key leaves along its listed direction only; every later key
    # can leave along its listed direction
    present = list(range(1, m + 1))
    for j, step in enumerate(puzzle.forms[0].disassembly):
        free = [d for d in range(6) if mobile(res.labels, [step.piece], present, d)]
        assert DIR_INDEX[step.direction] in free and (j > 0 or len(free) == 1)
        present.remove(step.piece)


def random_partition(rng, dims=(3, 3, 3), m=4):
    """Random face-connected pieces grown from m seeds (a test fixture)."""
    from dissect.core.grid import DIR_VECTORS

    g = np.zeros(dims, np.int32)
    cells = np.argwhere(np.ones(dims, bool))
    for i, c in enumerate(cells[rng.choice(len(cells), m, replace=False)], start=1):
        g[tuple(c)] = i
    while (g == 0).any():
        v = cells[rng.integers(len(cells))]
        if g[tuple(v)]:
            continue
        nb = [tuple(v + d) for d in DIR_VECTORS if np.all(v + d >= 0) and np.all(v + d < dims)]
        ids = [g[q] for q in nb if g[q]]
        if ids:
            g[tuple(v)] = ids[rng.integers(len(ids))]
    return g


def test_checker_interlocking_report_matches_brute_force():
    """The checker's conventional key and recursive verdict against brute
    force, on the solver's recursive results (positives) and on random
    partitions with a valid removal order (mostly negatives)."""
    from dissect.core.blocking import greedy_disassembly
    from dissect.core.samples import make_puzzle

    cases = []
    for m in (4, 5):
        res = solved(m, "recursive", seed=1)[1]
        cases.append((res.labels, [(i + 1, DIR_NAMES[d]) for i, d in enumerate(res.directions)]))
    rng = np.random.default_rng(0)
    while len(cases) < 40:
        g = random_partition(rng)
        seq = greedy_disassembly(g, [1, 2, 3, 4])
        if seq is not None:
            cases.append((g, seq))
    found = 0
    for g, seq in cases:
        ids = sorted(set(np.unique(g).tolist()) - {0})
        fr = verify(make_puzzle(g, seq, "cube"))["forms"][0]
        assert fr["conventional_interlocking"]["key"] == brute_key(g, ids)
        assert fr["recursive_interlocking"]["interlocking"] == brute_recursive(
            g, [p for p, _ in seq]
        )
        found += fr["recursive_interlocking"]["interlocking"]
    assert 2 <= found < len(cases)


def test_tree_method_on_one_shape():
    sh, res, puzzle = solved(5, equal=False, method="tree")
    assert res.method == "tree"
    rep = verify(puzzle)
    assert rep["valid"], rep["reasons"]
    assert (res.labels > 0).all()  # nothing deleted: a true dissection
    lo, hi = size_bounds(64, 5, False)
    sizes = np.bincount(res.labels.ravel())[1:]
    assert lo <= sizes.min() and sizes.max() <= hi


def test_exact_proves_infeasible():
    """Two pieces cannot interlock in a 2x2x2 cube: the exact search proves
    it, for equal sizes and then (without --equal) for the whole size band."""
    res = interlock(
        cube(2),
        Request(2, equal=True, model="generalized", method="exact", seed=0, time_limit_s=30.0),
    )
    assert res.labels is None and res.failure == "infeasible"
    res = interlock(
        cube(2),
        Request(2, equal=False, model="generalized", method="exact", seed=0, time_limit_s=30.0),
    )
    assert res.labels is None and res.failure == "infeasible"
    assert res.report["equal_first"]["infeasible"] and res.report["stage"] == "whole size band"


def test_exact_without_equal_tries_equal_sizes_first():
    res = interlock(
        cube(4),
        Request(5, equal=False, model="generalized", method="auto", seed=0, time_limit_s=60.0),
    )
    assert res.method == "exact" and res.report["stage"] == "equal sizes first"
    sizes = np.bincount(res.labels.ravel())[1:]
    assert sizes.max() - sizes.min() <= 1


def test_first_directions_follow_symmetry():
    assert interlock_sat.first_directions(cube(4)) == {4: [0, 4, 5]}
    # a 3x4x5 box has only the half turns: three orbits of directions
    assert sorted(interlock_sat.first_directions(np.ones((3, 4, 5), bool))) == [0, 2, 4]


def test_same_seed_same_result_other_seed_differs():
    a = solved(6, seed=3)[1].labels
    b = solved(6, seed=3)[1].labels
    c = solved(6, seed=4)[1].labels
    assert np.array_equal(a, b) and not np.array_equal(a, c)


# ------------------------------------------------------------------------ CLI


@pytest.mark.slow
def test_cli_writes_valid_puzzle_deterministically(cli, tmp_path):
    outs = []
    for k, tl in enumerate(("60", "300")):
        out = tmp_path / f"o{k}"
        r = cli(
            "interlock",
            "box:4x4x3",
            "--pieces",
            "4",
            "--equal",
            "--seed",
            "2",
            "--time-limit",
            tl,
            "--quiet",
            "-o",
            out,
        )
        assert r.returncode == 0, r.stderr
        assert r.stdout == "" and r.stderr == ""
        outs.append((out / "puzzle.json").read_bytes())
    assert outs[0] == outs[1]  # the time limit does not change the puzzle
    out = tmp_path / "o0"
    assert sorted(p.name for p in out.iterdir()) == [
        "box4x4x3.png",
        "overview.png",
        "puzzle.json",
        "report.json",
    ]
    v = cli("verify", out / "puzzle.json")
    assert v.returncode == 0, v.stdout
    p = load(out / "puzzle.json")
    assert len(p.forms) == 1 and [s.piece for s in p.forms[0].disassembly] == [1, 2, 3]
    rep = json.loads((out / "report.json").read_text())
    assert (
        rep["method"] == "exact"
        and rep["verify"]["valid"]
        and rep["piece_sizes"] == [12, 12, 12, 12]
    )


def test_cli_time_limit_exit_1_partial_and_keeps_old_output(cli, tmp_path):
    out = tmp_path / "o"
    assert cli("interlock", "cube:4", "-m", "3", "--quiet", "-o", out).returncode == 0
    before = (out / "puzzle.json").read_bytes()
    r = cli(
        "interlock",
        "cube:4",
        "-m",
        "12",
        "--model",
        "recursive",
        "--equal",
        "--time-limit",
        "0.01",
        "--quiet",
        "-o",
        out,
    )
    assert r.returncode == 1
    assert (
        "no puzzle of 12 recursive interlocking pieces of equal size within --time-limit 0.01 s"
        in r.stderr
    )
    assert len(r.stderr.strip().splitlines()) == 1
    assert (out / "puzzle.json").read_bytes() == before
    rep = json.loads((out / "partial" / "report.json").read_text())
    assert rep["failure"].startswith("no puzzle") and rep["search"]["solver"] == "cadical195"


def test_cli_tree_failure_writes_partial(cli, tmp_path):
    out = tmp_path / "t"
    r = cli(
        "interlock",
        "cube:4",
        "-m",
        "12",
        "--method",
        "tree",
        "--time-limit",
        "0.5",
        "--quiet",
        "-o",
        out,
    )
    assert r.returncode == 1 and "(tree search)" in r.stderr
    assert not (out / "puzzle.json").exists()
    part = json.loads((out / "partial" / "partial.json").read_text())
    assert part["pieces_wanted"] == 12 and part["forms"][0]["dims"] == [4, 4, 4]
    assert (out / "partial" / "cube4.png").exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["sphere:4", "-m", "4"], "unknown primitive 'sphere'"),
        (["cube:4", "-m", "1"], "argument --pieces/-m: must be a whole number >= 2, got 1"),
        (["cube:4", "-m", "17"], "--pieces 17 is too many for 64 voxels (at most 16"),
        (
            ["cube:4", "-m", "4", "--model", "recursive", "--method", "tree"],
            "--method tree builds generalized",
        ),
        (["cube:4", "-m", "4", "--time-limit", "0"], "argument --time-limit: must be > 0, got 0"),
    ],
)
def test_cli_bad_input_exit_2_nothing_written(cli, tmp_path, args, message):
    out = tmp_path / "never"
    r = cli("interlock", *args, "-o", out)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_mesh_shape(tmp_path):
    """A mesh file is voxelized as by `dissect voxelize` (resolution, up)."""
    import trimesh

    path = tmp_path / "bar.stl"
    trimesh.creation.box(extents=(3.0, 3.0, 4.0)).export(path)
    sh = load_shape(str(path), resolution=4, up="x")  # the long side becomes horizontal
    assert (
        sorted(sh.occupancy.shape) == [3, 3, 4] and sh.occupancy.shape[2] == 3 and sh.name == "bar"
    )
    res = interlock(
        sh.occupancy,
        Request(3, equal=True, model="generalized", method="auto", seed=0, time_limit_s=60.0),
    )
    assert res.labels is not None
    p = to_puzzle(sh, res.labels, res.directions, 8.0, {})
    assert verify(p)["valid"] and p.forms[0].source["mesh"] == "bar.stl"
    assert [s.direction in DIR_NAMES for s in p.forms[0].disassembly] == [True, True]
