"""`dissect build` end to end on a small procedural pair: every output exists
and the piece ids agree across puzzle.json, the fab manifest and the manual."""

import json
import shutil

import pytest
import trimesh

pytestmark = pytest.mark.slow  # designs, fabricates or simulates whole puzzles


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    import subprocess
    import sys

    from tests.conftest import ROOT

    d = tmp_path_factory.mktemp("build")
    # the MK4 with a measured fit (docs/fab.md, "Calibrating the fit"): the sim uses it
    mk4 = (ROOT / "printers" / "prusa-mk4.toml").read_text()
    (d / "mk4-measured.toml").write_text("fit_pressure_kpa = 25.0\n" + mk4)
    trimesh.creation.box((6, 4, 4)).export(d / "brick_a.stl")
    trimesh.creation.box((4, 4, 6)).export(d / "brick_b.stl")
    out = d / "out"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "dissect",
            "build",
            d / "brick_a.stl",
            d / "brick_b.stl",
            "--pieces",
            "4",
            "-r",
            "6",
            "--printer",
            d / "mk4-measured.toml",
            "--voxel-size",
            "10",
            "--quiet",
            "-o",
            out,
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    return r, out


def test_build_succeeds_with_summary(built):
    r, out = built
    assert r.returncode == 0, r.stderr
    for needle in ("pieces", "deleted boundary voxels", "plates", "seconds", "assemblies "):
        assert needle in r.stdout


def test_every_output_exists(built):
    r, out = built
    assert r.returncode == 0, r.stderr
    for rel in (
        "puzzle.json",
        "report.json",
        "sim.json",
        "fab/manifest.json",
        "manual/manual.pdf",
        "manual/manual.html",
    ):
        assert (out / rel).exists(), rel
    assert list((out / "fab" / "pieces").glob("piece_*.stl"))
    # the count of each form's assemblies (dissect.solver.count), on the manual's cover too
    count = json.loads((out / "report.json").read_text())["count"]
    assert [f["form"] for f in count["forms"]] == ["brick_a", "brick_b"]
    assert all(f["assemblies"] >= 1 for f in count["forms"])
    html = (out / "manual" / "manual.html").read_text()
    assert "Ways to assemble" in html and count["forms"][0]["verdict"] in html
    assert not [p for p in out.parent.rglob("*") if p.name.startswith(".")]


def test_the_sim_uses_the_printers_fit_and_report_json_says_what_it_measured(built):
    r, out = built
    assert r.returncode == 0, r.stderr
    sim = json.loads((out / "sim.json").read_text())
    assert sim["parameters"]["fit_pressure_kpa"] == 25.0 and sim["checks"] == ["dynamic", "static"]
    st = json.loads((out / "report.json").read_text())["steadiness"]
    assert st["checked"] and st["steady"] == sim["steady"]
    for f, fs in zip(sim["forms"], st["forms"]):
        assert fs["form"] == f["name"] and fs["fit_pressure_kpa"] == 25.0
        assert fs["dynamic"]["steady"] == f["dynamic_steady"]
        assert fs["static"]["steady"] == f["static_steady"]
    head = next(ln for ln in r.stdout.splitlines() if ln.startswith("form "))
    assert "static" in head  # the summary table's static column


def test_ids_agree(built):
    r, out = built
    assert r.returncode == 0, r.stderr
    puzzle_ids = sorted(p["id"] for p in json.loads((out / "puzzle.json").read_text())["pieces"])
    manifest_ids = sorted(
        p["id"] for p in json.loads((out / "fab" / "manifest.json").read_text())["pieces"]
    )
    index = json.loads((out / "manual" / "manual.json").read_text())
    manual_ids = sorted({st["piece"] for sec in index["sections"] for st in sec["steps"]})
    assert puzzle_ids == manifest_ids == manual_ids


@pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer not installed")
def test_gcode_and_times(built):
    r, out = built
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "fab" / "manifest.json").read_text())
    assert all(pl["gcode"] and pl["print_time_s"] for pl in m["plates"])
    assert "print time" in r.stdout


def test_unknown_printer_fails_before_design(cli, tmp_path):
    trimesh.creation.box((6, 4, 4)).export(tmp_path / "a.stl")
    out = tmp_path / "out"
    r = cli(
        "build",
        tmp_path / "a.stl",
        tmp_path / "a.stl",
        "--pieces",
        "4",
        "-r",
        "6",
        "--printer",
        "no-such-printer",
        "-o",
        out,
    )
    assert r.returncode == 2 and "no-such-printer" in r.stderr
    assert not out.exists()


def _bricks(d):
    trimesh.creation.box((6, 4, 4)).export(d / "brick_a.stl")
    trimesh.creation.box((4, 4, 6)).export(d / "brick_b.stl")
    return [d / "brick_a.stl", d / "brick_b.stl", "--pieces", "4", "-r", "6"]


def test_a_failing_stage_is_named_and_earlier_outputs_stay(cli, tmp_path):
    # 200 mm voxels: the pieces cannot fit a Prusa MINI, so fab fails after design and verify
    out = tmp_path / "out"
    r = cli(
        "build",
        *_bricks(tmp_path),
        "--printer",
        "prusa-mini",
        "--voxel-size",
        "200",
        "--quiet",
        "-o",
        out,
    )
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "fab" in lines[0] and "voxel" in lines[0]
    assert (out / "puzzle.json").exists() and (out / "report.json").exists()
    assert not (out / "fab").exists() and not (out / "sim.json").exists()


def test_a_new_design_drops_the_old_builds_later_outputs(cli, tmp_path):
    """A DIR holding a complete earlier build of another puzzle: the new
    design replaces puzzle.json, its fab stage fails, and the old fab/, sim
    and manual/ are gone rather than left beside the new puzzle."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "puzzle.json").write_text('{"old": true}')
    for d in ("fab", "sim", "manual"):
        (out / d).mkdir()
        (out / d / "old.txt").write_text("from the earlier build")
    (out / "sim.json").write_text("{}")
    r = cli(
        "build",
        *_bricks(tmp_path),
        "--printer",
        "prusa-mini",
        "--voxel-size",
        "200",
        "--quiet",
        "-o",
        out,
    )
    assert r.returncode == 2
    assert '"old"' not in (out / "puzzle.json").read_text()
    assert not any((out / name).exists() for name in ("fab", "sim", "sim.json", "manual"))


def test_ctrl_c_leaves_no_half_written_file(tmp_path):
    """The build is staged beside DIR: Ctrl-C in the sim stage leaves the
    earlier build in DIR whole and nothing of this one (issue 18, item 1)."""
    import signal
    import subprocess
    import sys
    import time

    from tests.conftest import ROOT

    out = tmp_path / "out"
    out.mkdir()
    (out / "puzzle.json").write_text('{"earlier": true}')
    (out / "sim.json").write_text("{}")
    # A runner that started us in the background may have SIGINT ignored, and
    # children inherit that: give the build the default disposition (Python
    # then installs its KeyboardInterrupt handler), as in a terminal.
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "dissect",
            "build",
            *_bricks(tmp_path),
            "--printer",
            "prusa-mk4",
            "--voxel-size",
            "10",
            "--quiet",
            "-o",
            out,
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 240
    while (
        not list(tmp_path.glob(".out.*/fab/manifest.json"))
        and p.poll() is None
        and time.time() < deadline
    ):
        time.sleep(0.1)
    assert p.poll() is None, "the build ended before the sim stage"
    time.sleep(1.0)  # well inside the sim stage (it takes 10-30 s)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert sorted(q.name for q in out.iterdir()) == ["puzzle.json", "sim.json"]
    assert (out / "puzzle.json").read_text() == '{"earlier": true}'
    leftovers = [q for q in tmp_path.rglob("*") if q.name.startswith(".")]
    assert leftovers == []
