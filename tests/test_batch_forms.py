"""`dissect batch` jobs of three or more shapes (`meshes`, `up`) and planar jobs
(2D primitives, `tile_thickness`): how a job is read and checked before any job
runs, what build call it makes, the summary's columns, and one real job of each.

Small inputs: three 36-voxel shapes made here (an L-block, a 3x4x3 box and a T,
cubes of 1 mm at resolution 4; the 3-form job with 2 pieces took 13.3 s on the
shared 2-core machine, design 4.7 s, fab 3.8 s, sim 3.9 s at 1 drop per floor), and
square:6 with rect:9x4 (36 cells; 4 pieces, seed 2: 15-19 s, steady; the planar
simulation's shakes and tilts take no `drops`).
"""

import csv
import io
import json
import pickle

import numpy as np
import pytest

from dissect.core.errors import InputError
from tests.conftest import run_cli

HEAD = '[[job]]\npieces = 3\nprinter = "formlabs-form3"\n'


def _cells(kind):
    """The unit cubes of a 4 x 4 x 3 L-block, T, or a 3 x 4 x 3 box (36 each)."""
    if kind == "box":
        return [(x, y, z) for x in range(3) for y in range(4) for z in range(3)]
    keep = (lambda x, y: x < 2 or y < 2) if kind == "ell" else (lambda x, y: y >= 2 or 1 <= x < 3)
    return [(x, y, z) for x in range(4) for y in range(4) for z in range(3) if keep(x, y)]


@pytest.fixture(scope="module")
def shapes(tmp_path_factory):
    """ell.stl, box.stl, tee.stl (closed meshes, unions of unit cubes) in one folder."""
    import manifold3d as m3
    import trimesh

    d = tmp_path_factory.mktemp("shapes")
    for kind in ("ell", "box", "tee"):
        cubes = [m3.Manifold.cube([1, 1, 1]).translate(list(map(float, c))) for c in _cells(kind)]
        m = m3.Manifold.batch_boolean(cubes, m3.OpType.Add).to_mesh()
        verts = np.asarray(m.vert_properties)[:, :3]
        trimesh.Trimesh(verts, np.asarray(m.tri_verts)).export(d / f"{kind}.stl")
    return d


def _jobs(tmp_path, body, name="jobs.toml"):
    from dissect.batch import load_jobs

    f = tmp_path / name
    f.write_text(body)
    return load_jobs(f)


# ------------------------------------------------------------------ reading and mapping
def test_a_list_of_three_shapes_maps_to_a_three_form_build(tmp_path):
    from dissect.batch import _params

    (job,) = _jobs(
        tmp_path,
        HEAD + 'meshes = ["a.stl", "sub/b.stl", "c.stl"]\nup = ["z", "y", "-x"]\n',
    )
    assert job["name"] == "a-b-c-m3-r16-s0"
    assert job["meshes"] == [str(tmp_path / p) for p in ("a.stl", "sub/b.stl", "c.stl")]
    # job.json's options: the list form's keys in place of mesh_a, mesh_b, up_a, up_b
    assert list(job)[:6] == ["name", "meshes", "pieces", "printer", "resolution", "up"]
    assert not {"mesh_a", "mesh_b", "up_a", "up_b", "tile_thickness"} & set(job)
    p = _params(job)
    assert (p.up_a, p.up_b, p.up_more) == ("z", "y", ("-x",))
    assert p.tile_thickness_mm is None and p.design.pieces == 3
    (one,) = _jobs(tmp_path, HEAD + 'meshes = ["a.stl", "b.stl", "c.stl", "d.stl"]\nup = "y"\n')
    assert one["up"] == ["y"] * 4 and _params(one).up_more == ("y", "y")
    (auto,) = _jobs(tmp_path, HEAD + 'meshes = ["a.stl", "b.stl"]\n')
    assert auto["up"] == ["auto", "auto"] and _params(auto).up_more == ()


def test_the_build_gets_every_shape(tmp_path, monkeypatch):
    """run_job calls pipeline.build with the first two shapes and the rest as more_meshes."""
    from dissect import batch, pipeline

    (job,) = _jobs(tmp_path, HEAD + 'meshes = ["a.stl", "b.stl", "c.stl"]\nup = "z"\n')
    seen = {}

    def fake_build(mesh_a, mesh_b, params, out, **kw):
        seen.update(a=mesh_a, b=mesh_b, more=kw["more_meshes"], up_more=params.up_more)
        raise pipeline.StageFailure("design", "stopped by the test", 1)

    monkeypatch.setattr(pipeline, "build", fake_build)
    rec = batch.run_job(lambda ev: None, job, str(tmp_path / "o"))
    assert seen == {
        "a": str(tmp_path / "a.stl"),
        "b": str(tmp_path / "b.stl"),
        "more": (str(tmp_path / "c.stl"),),
        "up_more": ("z",),
    }
    assert rec["stopped"] == "design" and rec["options"] == job


def test_planar_job_keeps_its_primitives_and_passes_the_tile_thickness(tmp_path):
    from dissect.batch import _params, check_batch_dir

    (job,) = _jobs(tmp_path, HEAD + 'meshes = ["square:6", "rect:9x4"]\ntile_thickness = 4\n')
    assert job["meshes"] == ["square:6", "rect:9x4"]  # not files next to jobs.toml
    assert job["name"] == "square6-rect9x4-m3-r16-s0" and job["tile_thickness"] == 4.0
    assert _params(job).tile_thickness_mm == 4.0
    # the two-shape keys take primitives too
    (pair,) = _jobs(tmp_path, HEAD + 'mesh_a = "square:6"\nmesh_b = "disk:7"\n')
    assert (pair["mesh_a"], pair["mesh_b"]) == ("square:6", "disk:7")
    assert pair["name"] == "square6-disk7-m3-r16-s0" and "tile_thickness" not in pair
    # no primitive counts as an input that the output folder would hold
    out = check_batch_dir(tmp_path / "out", [job, pair])
    assert out == tmp_path / "out"


def test_two_shape_jobs_are_read_as_before(tmp_path):
    """mesh_a/mesh_b jobs: the same options, order and name as before the list form
    (their job.json, and so resuming an earlier batch, do not change)."""
    (job,) = _jobs(tmp_path, HEAD + 'mesh_a = "a.stl"\nmesh_b = "b.stl"\nup_a = "y"\n')
    assert list(job) == [
        "name", "mesh_a", "mesh_b", "pieces", "printer", "resolution", "up_a", "up_b", "seed",
        "time_limit", "voxel_size", "method", "clearance", "gif", "drops",
    ]  # fmt: skip
    assert job["name"] == "a-b-m3-r16-s0" and (job["up_a"], job["up_b"]) == ("y", "auto")


@pytest.mark.parametrize(
    "body, said",
    [
        ('meshes = ["a.stl"]', "meshes lists 1 shape; a dissection puzzle needs 2 or more"),
        ('meshes = "a.stl"', "meshes = 'a.stl' should be a list"),
        ('meshes = ["square:6", "b.stl"]', "meshes: square:6 is a 2D input and"),
        ('mesh_a = "square:6"\nmesh_b = "b.stl"', "mesh_a, mesh_b: square:6 is a 2D input"),
        ('meshes = ["square:4", "rect:8x2", "disk:5"]', "meshes: a planar (2D) puzzle has two"),
        ('meshes = ["sqare:4", "rect:8x2"]', "unknown primitive 'sqare' in 'sqare:4'"),
        (
            'meshes = ["a.stl", "b.stl", "c.stl"]\nup = ["z", "y"]',
            "up lists 2 axes for the 3 shapes of meshes",
        ),
        ('meshes = ["a.stl", "b.stl"]\nup = ["z", "w"]', "'w' is not an axis"),
        ('meshes = ["a.stl", "b.stl"]\nmesh_a = "a.stl"', "meshes and mesh_a are both given"),
        ('meshes = ["a.stl", "b.stl"]\nup_b = "z"', "meshes and up_b are both given"),
        ('mesh_a = "a.stl"\nmesh_b = "b.stl"\nup = "z"', "up and mesh_a are both given"),
        ('up = "z"', "meshes is missing"),
        ('meshes = ["a.stl", "b.stl"]\nshapes = 3', "unknown option 'shapes'"),
        (
            'meshes = ["a.stl", "b.stl", "c.stl"]\nmethod = "paper"',
            "`method` paper designs two forms only, got 3 shapes",
        ),
        (
            'meshes = ["a.stl", "b.stl"]\ntile_thickness = 3',
            "`tile_thickness` (3 mm) is for planar puzzles (2D inputs), and the first shape of "
            "meshes",
        ),
        (
            'mesh_a = "a.stl"\nmesh_b = "b.stl"\ntile_thickness = 3',
            "`tile_thickness` (3 mm) is for planar puzzles (2D inputs), and mesh_a",
        ),
        (
            'meshes = ["square:6", "rect:9x4"]\ntile_thickness = 0',
            "tile_thickness = 0.0 should be >",
        ),
        ('meshes = ["square:6", "rect:9x4"]\ntile_thickness = "4"', "should be a float"),
        (
            'meshes = ["square:6", "rect:9x4"]\ntile_thickness = 0.2',
            "must be below half the `tile_thickness` (0.2 mm)",
        ),
    ],
)
def test_bad_shapes_are_refused_naming_the_key(tmp_path, body, said):
    with pytest.raises(InputError) as exc:
        _jobs(tmp_path, HEAD + body + "\n")
    msg = str(exc.value)
    assert said in msg and "job 1" in msg and "\n" not in msg, msg


def test_the_command_refuses_them_before_any_job(tmp_path):
    """Exit 2, one line, no output folder: the second job's error stops the first too."""
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(
        HEAD
        + 'meshes = ["square:6", "rect:9x4"]\n\n'
        + HEAD
        + 'meshes = ["a.stl", "b.stl", "c.stl"]\nup = ["z", "z"]\n'
    )
    r = run_cli("batch", jobs, "-o", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().count("\n") == 0 and "job 2: up lists 2 axes" in r.stderr
    assert not (tmp_path / "out").exists()


def _rec(name, forms):
    holes = {f: {"deleted_boundary": 1, "boundary_voxels": 10, "percent": p} for f, p in forms}
    return {"job": name, "valid": True, "holes": holes, "steady": True, "seconds": 1.0,
            "stopped": "done", "seed": 0}  # fmt: skip


def test_summary_columns_grow_only_for_a_third_form():
    from dissect.batch import COLUMNS, summary_csv

    two = summary_csv([_rec("p", [("a", 1.0), ("b", 2.0)])])
    assert two.splitlines() == [",".join(COLUMNS), "p,yes,a,1.0,b,2.0,yes,1.0,done,0"]
    three = list(
        csv.DictReader(
            io.StringIO(
                summary_csv(
                    [_rec("p", [("a", 1.0), ("b", 2.0)]), _rec("q", [("x", 3), ("y", 4), ("z", 5)])]
                )
            )
        )
    )
    assert list(three[0])[:8] == [
        "job", "valid", "form_a", "holes_a_percent", "form_b", "holes_b_percent", "form_c",
        "holes_c_percent",
    ]  # fmt: skip
    assert (three[0]["form_c"], three[0]["holes_c_percent"]) == ("", "")
    assert (three[1]["form_c"], three[1]["holes_c_percent"], three[1]["seed"]) == ("z", "5", "0")


def test_the_driver_voxelizes_every_shape_and_2d_inputs(tmp_path, shapes):
    """What a cluster batch sends its workers (batch_forms.voxelize): the models the
    build would make, in build(voxelized=...)'s order, and they pickle (Ray)."""
    from dissect.batch_forms import voxelize
    from dissect.solver.planar_input import rasterize_pair
    from dissect.solver.voxelize import form_names, voxelize_models

    (three,) = _jobs(
        shapes, HEAD + 'meshes = ["ell.stl", "box.stl", "tee.stl"]\nup = "z"\nresolution = 4\n'
    )
    a, b, params, c = voxelize(three)
    files = [str(shapes / f"{k}.stl") for k in ("ell", "box", "tee")]
    models, ref = voxelize_models(files, 4, ups=["z"] * 3, names=form_names(*files))
    assert [m.name for m in (a, b, c)] == ["ell", "box", "tee"] and params == ref
    for m, r in zip((a, b, c), models):
        assert (m.occupancy == r.occupancy).all()
    (flat,) = _jobs(tmp_path, HEAD + 'meshes = ["square:6", "rect:9x4"]\n')
    pa, pb, pparams = pickle.loads(pickle.dumps(voxelize(flat)))
    ra, rb, rparams = rasterize_pair("square:6", "rect:9x4", 16)
    assert pa.planar and pparams == rparams and (pb.occupancy == rb.occupancy).all()


# ------------------------------------------------------------------ real jobs
MIXED = (
    '[defaults]\nprinter = "formlabs-form3"\nvoxel_size = 10\ntime_limit = 120\ndrops = 1\n\n'
    '[[job]]\nmeshes = ["ell.stl", "box.stl", "tee.stl"]\nup = "z"\nresolution = 4\n'
    "pieces = 2\n\n"
    '[[job]]\nname = "flat"\nmeshes = ["square:6", "rect:9x4"]\npieces = 4\nseed = 2\n'
    "tile_thickness = 4\n"
)
THREE = "ell-box-tee-m2-r4-s0"


@pytest.fixture(scope="module")
def mixed(shapes, tmp_path_factory):
    """A batch of a 3-form job and a planar one, run once in local processes:
    (jobs.toml, its folder, the command's stdout)."""
    jobs = shapes / "mixed.toml"
    jobs.write_text(MIXED)
    out = tmp_path_factory.mktemp("mixed") / "out"
    r = run_cli("batch", jobs, "-o", out, "--quiet")
    assert r.returncode == 0, r.stderr
    return jobs, out, r.stdout


@pytest.mark.slow
def test_a_three_form_job_builds_and_resumes(mixed):
    jobs, out, stdout = mixed
    rec = json.loads((out / THREE / "job.json").read_text())
    assert rec["stopped"] == "done" and rec["valid"], rec.get("error")
    assert list(rec["holes"]) == ["ell", "box", "tee"] and rec["options"]["up"] == ["z"] * 3
    puzzle = json.loads((out / THREE / "puzzle.json").read_text())
    assert [f["name"] for f in puzzle["forms"]] == ["ell", "box", "tee"]
    rows = {r["job"]: r for r in csv.DictReader(io.StringIO((out / "summary.csv").read_text()))}
    assert rows[THREE]["form_c"] == "tee" and float(rows[THREE]["holes_c_percent"]) >= 0
    assert rows["flat"]["form_c"] == rows["flat"]["holes_c_percent"] == ""
    assert "ell " in stdout and "tee " in stdout  # the table's holes per form
    r2 = run_cli("batch", jobs, "-o", out, "--quiet")
    assert r2.returncode == 0 and "2 done before" in r2.stdout, r2.stdout


@pytest.mark.slow
def test_a_planar_job_prints_tiles_of_its_thickness(mixed):
    _, out, _ = mixed
    rec = json.loads((out / "flat" / "job.json").read_text())
    assert rec["valid"] and list(rec["holes"]) == ["square6", "rect9x4"], rec.get("error")
    assert rec["options"]["tile_thickness"] == 4.0
    assert json.loads((out / "flat" / "puzzle.json").read_text())["motion"] == "planar"
    manifest = (out / "flat" / "fab" / "manifest.json").read_text()
    assert '"tile_thickness_mm": 4.0' in manifest
