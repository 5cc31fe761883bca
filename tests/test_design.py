"""`dissect design` end to end on small procedural pairs (meshes made here)."""

import json

import pytest
import trimesh

from dissect.core import puzzle as pz
from dissect.core.verify import verify


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    d = tmp_path_factory.mktemp("meshes")
    out = {}
    trimesh.creation.box((6, 6, 6)).export(d / "cube.stl")
    trimesh.creation.box((6, 4, 4)).export(d / "brick_a.stl")
    trimesh.creation.box((4, 4, 6)).export(d / "brick_b.stl")
    # an L-block (a 4^3 cube with a 4x4x2 slab at its foot) and a 4x4x6 box: same volume
    a = trimesh.creation.box((4, 4, 4))
    a.apply_translation((2, 2, 2))
    b = trimesh.creation.box((4, 4, 2))
    b.apply_translation((6, 2, 1))
    trimesh.boolean.union([a, b], engine="manifold").export(d / "lblock.stl")
    trimesh.creation.box((4, 4, 6)).export(d / "box.stl")
    for f in d.iterdir():
        out[f.stem] = f
    return out


def design(cli, tmp_path, a, b, *extra):
    out = tmp_path / "out"
    r = cli("design", a, b, "--quiet", "--time-limit", "120", "-o", out, *extra)
    return r, out


@pytest.mark.slow
@pytest.mark.parametrize(
    "pair,pieces,res",
    [(("cube", "cube"), 5, 6), (("brick_a", "brick_b"), 4, 6), (("lblock", "box"), 4, 8)],
)
def test_design_valid_end_to_end(cli, tmp_path, meshes, pair, pieces, res):
    r, out = design(cli, tmp_path, meshes[pair[0]], meshes[pair[1]], "--pieces", pieces, "-r", res)
    assert r.returncode == 0, r.stderr
    p = pz.load(out / "puzzle.json")
    rep = verify(p)
    assert rep["valid"], rep["reasons"]
    assert len(p.pieces) == pieces and len(p.forms) == 2
    assert all(f.original is not None for f in p.forms)
    report = json.loads((out / "report.json").read_text())
    for key in ("parameters", "seconds", "piece_sizes", "piece_shape", "appearance", "search"):
        assert key in report
    assert set(report["search"]) >= {"candidates_generated", "rejected", "backtracks"}
    for a in report["appearance"]:
        assert (
            a["after_postprocess"]["deleted_boundary"]
            <= a["before_postprocess"]["deleted_boundary"]
        )
    for f in p.forms:
        assert (out / f"{f.name}.png").stat().st_size > 1000
    # every piece's removal order and direction are in the file for both forms
    for f in p.forms:
        assert len(f.disassembly) == pieces - 1


@pytest.mark.slow
def test_same_seed_same_bytes(cli, tmp_path, meshes):
    r1, o1 = design(
        cli,
        tmp_path / "a",
        meshes["brick_a"],
        meshes["brick_b"],
        "--pieces",
        4,
        "-r",
        6,
        "--seed",
        3,
    )
    r2, o2 = design(
        cli,
        tmp_path / "b",
        meshes["brick_a"],
        meshes["brick_b"],
        "--pieces",
        4,
        "-r",
        6,
        "--seed",
        3,
    )
    assert r1.returncode == 0 and r2.returncode == 0
    assert (o1 / "puzzle.json").read_bytes() == (o2 / "puzzle.json").read_bytes()


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--pieces", "1"], "argument --pieces/-m: must be a whole number >= 2"),
        (["--pieces", "400", "-r", "6"], "too many"),
        (["--pieces", "4", "-r", "3"], "outside 4..64"),
        (["--pieces", "4", "--time-limit", "-1"], "argument --time-limit: must be > 0"),
    ],
)
def test_impossible_requests_exit_2(cli, tmp_path, meshes, args, needle):
    r, out = design(cli, tmp_path, meshes["cube"], meshes["cube"], *args)
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_time_limit_writes_partial_only(cli, tmp_path, meshes):
    out = tmp_path / "out"
    r = cli(
        "design",
        meshes["lblock"],
        meshes["box"],
        "--pieces",
        "5",
        "-r",
        "8",
        "--quiet",
        "--time-limit",
        "0.01",
        "-o",
        out,
    )
    assert r.returncode == 1 and "time limit" in r.stderr
    assert not (out / "puzzle.json").exists()
    assert (out / "partial" / "report.json").exists()


@pytest.mark.slow
def test_design_never_overwrites_with_a_failure(cli, tmp_path, meshes):
    r, out = design(cli, tmp_path, meshes["brick_a"], meshes["brick_b"], "--pieces", 4, "-r", 6)
    assert r.returncode == 0
    before = (out / "puzzle.json").read_bytes()
    r = cli(
        "design",
        meshes["lblock"],
        meshes["box"],
        "--pieces",
        "5",
        "-r",
        "8",
        "--quiet",
        "--time-limit",
        "0.01",
        "-o",
        out,
    )
    assert r.returncode == 1
    assert (out / "puzzle.json").read_bytes() == before
