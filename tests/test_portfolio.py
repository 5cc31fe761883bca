"""Seed portfolios (dissect design --jobs, --cluster) and batch builds
(dissect batch), in local processes and on a Ray cluster that the tests
start on this machine (ray.init on the loopback, 2 CPUs).

On the L-block/box pair at 8 voxels, 4 pieces (a few seconds a seed):
- method plan (the default): seed 0 needs 57 search steps, seed 1 130, so
  seed 0 wins seeds 0..1 under `first`;
- method paper: seed 1 needs 60 steps and deletes 3 + 3 boundary voxels,
  seed 2 120 steps and 2 + 2, so seeds 1..2 give seed 1 under `first` and
  seed 2 under `best`.
"""

import json
import os
import signal
import time

import pytest
import trimesh

from tests.conftest import ROOT, run_cli

LBLOCK, BOX = ROOT / "examples" / "lblock.stl", ROOT / "examples" / "box.stl"
# an ample limit: a loaded machine must not cut a seed
PAIR = [
    LBLOCK,
    BOX,
    "--pieces",
    4,
    "-r",
    8,
    "--up-a",
    "z",
    "--up-b",
    "z",
    "--time-limit",
    300,
    "--quiet",
]
WINNER, LOSER = 0, 1  # of seeds 0..1, method plan


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """reference(method, seed): puzzle.json of a --jobs 1 run (made once)."""
    d = tmp_path_factory.mktemp("ref")
    done = {}

    def get(method, seed):
        if (method, seed) not in done:
            out = d / f"{method}{seed}"
            r = run_cli("design", *PAIR, "--method", method, "--seed", seed, "-o", out)
            assert r.returncode == 0, r.stderr
            done[method, seed] = (out / "puzzle.json").read_bytes()
        return done[method, seed]

    return get


def _report(out):
    return json.loads((out / "report.json").read_text())


@pytest.mark.slow
def test_local_portfolio_first_is_the_one_seed_run(tmp_path, reference):
    out = tmp_path / "p"
    r = run_cli("design", *PAIR, "--jobs", 2, "-o", out)
    assert r.returncode == 0, r.stderr
    assert (out / "puzzle.json").read_bytes() == reference("plan", WINNER)
    pf = _report(out)["portfolio"]
    assert pf["winner"] == WINNER and pf["seeds"] == [0, 1] and pf["rule"] == "first"
    assert pf["engine"] == "processes" and pf["method"] == "plan"
    st = {o["seed"]: o for o in pf["outcomes"]}
    assert st[WINNER]["status"] == "valid" and st[LOSER]["status"] in ("cancelled", "valid")
    assert st[LOSER]["steps"] > st[WINNER]["steps"]


@pytest.mark.slow
@pytest.mark.parametrize("rule, winner", [("first", 1), ("best", 2)])
def test_paper_portfolio_rules(tmp_path, reference, rule, winner):
    """The tree's seeds 1..2: first keeps the fewer search steps, best the fewer
    deleted boundary voxels; each answer is the one-seed run of its winner."""
    out = tmp_path / "p"
    r = run_cli(
        "design",
        *PAIR,
        "--method",
        "paper",
        "--seed",
        1,
        "--jobs",
        2,
        "--portfolio",
        rule,
        "-o",
        out,
    )
    assert r.returncode == 0, r.stderr
    pf = _report(out)["portfolio"]
    assert pf["winner"] == winner and pf["seeds"] == [1, 2] and pf["rule"] == rule
    assert (out / "puzzle.json").read_bytes() == reference("paper", winner)


def test_jobs_argument(tmp_path):
    r = run_cli("design", *PAIR, "--jobs", 0, "-o", tmp_path / "x")
    assert r.returncode == 2 and "--jobs" in r.stderr
    r = run_cli("design", *PAIR, "--jobs", "many", "-o", tmp_path / "x")
    assert r.returncode == 2


def test_portfolio_params_are_checked():
    from dissect.core.errors import InputError
    from dissect.solver.design.portfolio import PortfolioParams

    assert not PortfolioParams().many and PortfolioParams(jobs=0).many
    assert PortfolioParams(cluster="auto").many
    for bad in (dict(jobs=-1), dict(jobs=1.5), dict(rule="fastest")):
        with pytest.raises(InputError, match="`(jobs|rule)`"):
            PortfolioParams(**bad)


def _sleeper(report, seconds):
    report({"pid": os.getpid()}, force=True)
    time.sleep(seconds)
    return os.getpid()


def test_a_killed_process_is_retried_then_skipped():
    from dissect.core.workers import ProcessPool

    with ProcessPool(2, min_interval=0) as pool:
        pool.submit("once", _sleeper, 1.0)
        pool.submit("always", _sleeper, 1.0)
        killed, seen, t = set(), {}, time.monotonic()
        while pool.pending() and time.monotonic() - t < 60:
            for kind, key, value in pool.events(0.1):
                seen.setdefault(key, []).append(kind)
                if kind == "start" and (key == "always" or key not in killed):
                    killed.add(key)
                    os.kill(value["pid"], signal.SIGKILL)
    assert not pool.pending(), "the pool hung"
    assert seen["once"][-1] == "done" and "retry" in seen["once"]
    assert seen["always"][-1] == "lost"


def test_batch_rejects_a_per_job_jobs_option(tmp_path):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(
        '[[job]]\nmesh_a = "a.stl"\nmesh_b = "b.stl"\npieces = 4\nprinter = "prusa-mk4"\n'
        'name = "x"\nseed = [0, 1]\njobs = 2\n'
    )
    r = run_cli("batch", jobs, "-o", tmp_path / "out")
    assert r.returncode == 2 and "'jobs'" in r.stderr and "--jobs" in r.stderr


@pytest.mark.parametrize(
    "line, said",
    [
        ('method = "fast"', "plan, paper"),
        ("seed = -1", "seed = -1 should be >= 0"),
        ("resolution = 99", "resolution = 99 should be >= 4 and <= 64"),
        ('up_a = "w"', "up_a = 'w'"),
    ],
)
def test_batch_refuses_bad_values_before_any_work(tmp_path, line, said):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(
        '[[job]]\nmesh_a = "a.stl"\nmesh_b = "b.stl"\npieces = 4\nprinter = "prusa-mk4"\n'
        + line
        + "\n"
    )
    r = run_cli("batch", jobs, "-o", tmp_path / "out")
    assert r.returncode == 2 and said in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


def test_batch_refuses_a_folder_of_other_files(tmp_path):
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(
        '[[job]]\nmesh_a = "a.stl"\nmesh_b = "b.stl"\npieces = 4\nprinter = "prusa-mk4"\n'
    )
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    r = run_cli("batch", jobs, "-o", tmp_path / "out")
    assert r.returncode == 2 and "not an earlier batch" in r.stderr, r.stderr


# ------------------------------------------------------------------ Ray
@pytest.fixture(scope="module")
def cluster():
    """A Ray cluster of this machine, 2 CPUs, for this module; its address on the loopback."""
    ray = pytest.importorskip("ray")
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        object_store_memory=100 * 2**20,
        log_to_driver=False,
        logging_level="ERROR",
    )
    port = ray.get_runtime_context().gcs_address.rsplit(":", 1)[1]
    yield f"127.0.0.1:{port}"
    ray.shutdown()


@pytest.mark.slow
def test_ray_portfolio_matches_the_one_seed_run(tmp_path, cluster, reference):
    out = tmp_path / "p"
    r = run_cli("design", *PAIR, "--jobs", 2, "--cluster", cluster, "-o", out)
    assert r.returncode == 0, r.stderr
    assert (out / "puzzle.json").read_bytes() == reference("plan", WINNER)
    pf = _report(out)["portfolio"]
    assert pf["winner"] == WINNER and pf["engine"] == "ray" and pf["cluster"] == cluster


@pytest.mark.slow
def test_ray_killed_worker_does_not_hang(cluster, reference):
    """The first worker to start is killed: Ray runs its task again and the
    portfolio ends with the same puzzle."""
    from dissect.core.puzzle import dumps
    from dissect.solver.design.params import Params
    from dissect.solver.design.portfolio import PortfolioParams, design_portfolio
    from dissect.solver.voxelize import form_names, voxelize_pair

    names = tuple(form_names(LBLOCK, BOX))
    a, b, vparams = voxelize_pair(LBLOCK, BOX, 8, up_a="z", up_b="z", names=names)
    meta = {
        "voxelization": {k: v for k, v in vparams.items() if k != "count_search"},
        "meshes": [str(LBLOCK), str(BOX)],
        "resolution": 8,
        "up": ["z", "z"],
    }
    killed = []

    def on_event(kind, seed, value):
        if kind == "start" and not killed:
            killed.append(seed)
            os.kill(value["pid"], signal.SIGKILL)

    t = time.monotonic()
    res = design_portfolio(
        a,
        b,
        Params.default(pieces=4, seed=0, time_limit_s=300.0),
        PortfolioParams(jobs=2, rule="first", cluster=cluster),
        voxel_size_mm=8.0,
        extra_meta=meta,
        quiet=True,
        on_event=on_event,
    )
    # no hang: well inside the run's own deadline (1.5 x 300 s + 120 s); a loaded
    # machine took 208 s here, a quiet one about 20 s
    assert killed and time.monotonic() - t < 500
    assert res.puzzle is not None
    assert dumps(res.puzzle).encode() == reference("plan", WINNER)


@pytest.mark.slow
def test_ray_batch_of_three_matches_one_seed_runs(tmp_path, cluster):
    for name, ext in (("brick_a", (6, 4, 4)), ("brick_b", (4, 4, 6))):
        trimesh.creation.box(ext).export(tmp_path / f"{name}.stl")
    jobs = tmp_path / "jobs.toml"
    jobs.write_text(
        '[defaults]\nmesh_a = "brick_a.stl"\nmesh_b = "brick_b.stl"\npieces = 3\nresolution = 6\n'
        'printer = "formlabs-form3"\nvoxel_size = 10\ntime_limit = 300\ndrops = 1\n\n'
        '[[job]]\nname = "bricks"\nseed = [0, 1, 2]\n'
    )
    out = tmp_path / "out"
    r = run_cli("batch", jobs, "-o", out, "--cluster", cluster, "--quiet")
    assert r.returncode == 0, r.stderr
    names = ["bricks-s0", "bricks-s1", "bricks-s2"]
    for n in names:
        assert n in r.stdout
        for f in ("puzzle.json", "report.json", "sim.json", "fab", "manual", "job.json"):
            assert (out / n / f).exists(), (n, f)
    lines = (out / "summary.csv").read_text().splitlines()
    assert lines[0].startswith("job,valid,") and len(lines) == 4
    # the same seeds designed alone, in one process
    bricks = [tmp_path / "brick_a.stl", tmp_path / "brick_b.stl"]
    for seed, n in enumerate(names):
        d = tmp_path / f"one{seed}"
        r1 = run_cli(
            "design", *bricks, "--pieces", 3, "-r", 6, "--seed", seed, "--voxel-size", 10,
            "--time-limit", 300, "--quiet", "-o", d,
        )  # fmt: skip
        assert r1.returncode == 0, r1.stderr
        assert (d / "puzzle.json").read_bytes() == (out / n / "puzzle.json").read_bytes()
    # resumable: nothing is redone (and no cluster is needed for that)
    t = time.monotonic()
    r2 = run_cli("batch", jobs, "-o", out, "--quiet")
    assert r2.returncode == 0, r2.stderr
    assert "3 done before" in r2.stdout and time.monotonic() - t < 30
