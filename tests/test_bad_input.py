"""Bad input and failures (issue 18): one line on stderr, exit 2, no traceback,
nothing written or changed under -o; no silent wrong results.

A few subprocess runs check that no traceback or warning reaches stderr,
then one regression test per item of the issue. The property-based tests
are in test_bad_input_properties.py (they share `run`, `tree` and `work`).
"""

import ast
import contextlib
import copy
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from dissect.cli import main
from dissect.core import io as dio
from dissect.core import samples
from dissect.core.errors import InputError
from dissect.core.puzzle import from_dict, save
from dissect.core.verify import verify

ROOT = Path(__file__).resolve().parents[1]
LBLOCK = ROOT / "examples" / "lblock.stl"
BOX = ROOT / "examples" / "box.stl"


def run(*argv):
    """`dissect ARGV` in-process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def tree(folder: Path) -> dict:
    """Every path under `folder` with its bytes: what must not change."""
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


def assert_refused(code, out, err, before, after, status=2):
    assert code == status, err
    lines = err.splitlines()
    assert len(lines) == 1 and "error" in lines[0], err
    assert "Traceback" not in err
    assert before == after, "the output folder (or its parent) changed"


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return make_work(tmp_path_factory.mktemp("bad"))


def make_work(d: Path) -> dict:
    """A valid puzzle in `d`, and an output folder holding an earlier result."""
    save(samples.nested_cups(), d / "cups.json")
    outs = d / "outs"
    out = outs / "out"
    out.mkdir(parents=True)
    (out / "puzzle.json").write_text('{"earlier": "result"}')
    (out / "report.json").write_text('{"seed": 1}')
    return {
        "dir": d,
        "puzzle": d / "cups.json",
        "out": out,
        "doc": json.loads((d / "cups.json").read_text()),
    }


NO_TRACEBACK = [
    ["voxelize", "{tiny}", "-r", 8, "-o", "{d}/v"],
    ["design", LBLOCK, BOX, "--pieces", 3, "--seed", -1, "-o", "{d}/d"],
    ["interlock", "", "--pieces", 2, "-o", "{d}/i"],
    ["sim", "{bad}", "--quiet"],
    ["fab", "{bad}", "--printer", "prusa-mk4", "-o", "/proc/dissect"],
    ["manual", "{puzzle}", "--sim", "{puzzle}", "-o", "{d}/m"],
    ["voxelize", "{binobj}", "-o", "{d}/b"],
]


@pytest.mark.parametrize("argv", NO_TRACEBACK, ids=lambda a: a[0])
def test_no_traceback_on_stderr_in_a_real_process(tmp_path, argv):
    tiny = trimesh.load(LBLOCK)
    tiny.apply_scale(1e-12)
    tiny.export(tmp_path / "tiny.stl")
    (tmp_path / "bin.obj").write_bytes(bytes(range(256)) * 8)
    save(samples.nested_cups(), tmp_path / "cups.json")
    bad = json.loads((tmp_path / "cups.json").read_text())
    bad["pieces"][0]["placements"][0]["translation"][0] += 40
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    names = {
        "tiny": tmp_path / "tiny.stl",
        "binobj": tmp_path / "bin.obj",
        "bad": tmp_path / "bad.json",
        "puzzle": tmp_path / "cups.json",
        "d": tmp_path,
    }
    args = [str(a).format(**names) for a in argv]
    r = subprocess.run(
        [sys.executable, "-W", "default", "-m", "dissect", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert "Traceback" not in r.stderr and "Warning" not in r.stderr, r.stderr
    if argv[1] != "{tiny}":
        assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    else:
        assert r.returncode == 0 and "8x4x4 grid, 96 voxels" in r.stdout, r.stdout + r.stderr


# ------------------------------------------------------ one test per issue item


def test_1_a_refused_swap_keeps_the_earlier_result_whole(tmp_path, monkeypatch):
    """design ... --seed 1 -o X; chattr +i X/report.json; the same with --seed 2:
    the folder had puzzle.json of seed 2 beside report.json of seed 1 and a
    traceback. Now the whole folder is swapped in or not at all."""
    out = tmp_path / "X"
    assert run("interlock", "cube:3", "--pieces", 2, "--seed", 1, "--quiet", "-o", out)[0] == 0
    before = tree(tmp_path)
    monkeypatch.setattr(dio, "_exchange", lambda a, b: False)
    real = os.rename

    def rename(src, dst):
        if str(dst) == str(out) and str(src).endswith(".new"):
            raise PermissionError(1, "Operation not permitted", str(dst))
        return real(src, dst)

    monkeypatch.setattr(dio.os, "rename", rename)
    code, _, err = run("interlock", "cube:3", "--pieces", 2, "--seed", 2, "--quiet", "-o", out)
    assert_refused(code, "", err, before, tree(tmp_path))
    assert "left as it was" in err
    monkeypatch.undo()
    assert run("interlock", "cube:3", "--pieces", 2, "--seed", 2, "--quiet", "-o", out)[0] == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["X"]


@pytest.mark.parametrize("scale", [1e15, 1e-12, 1e3])
def test_2a_3a_units_do_not_change_the_voxels(tmp_path, scale):
    """voxelize lb_1e15.stl -r 8: 8x8x8 with 475 voxels (now 8x4x4, 96);
    lb_1e-12.stl: TypeError (now the same grid)."""
    from dissect.solver.voxelize import voxelize_one

    m = trimesh.load(LBLOCK)
    m.apply_scale(scale)
    m.export(tmp_path / "lb.stl")
    v = voxelize_one(tmp_path / "lb.stl", 8)
    ref = voxelize_one(LBLOCK, 8)
    assert v.occupancy.shape == (8, 4, 4) and v.voxels == 96
    assert np.array_equal(v.occupancy, ref.occupancy)
    assert v.pitch == pytest.approx(ref.pitch * scale)
    # the transform still takes file coordinates to voxel coordinates
    pts = m.vertices @ v.transform[:3, :3].T + v.transform[:3, 3]
    assert np.allclose(pts.min(0), 0, atol=1e-6) and np.allclose(
        pts.max(0), v.occupancy.shape, atol=1e-6
    )


def test_2b_nan_vertices_are_refused(tmp_path):
    m = trimesh.load(LBLOCK)
    v = m.vertices.copy()
    v[0] = np.nan
    text = "".join(f"v {a} {b} {c}\n" for a, b, c in v) + "".join(
        f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in m.faces
    )
    (tmp_path / "nan.obj").write_text(text)
    code, _, err = run("voxelize", tmp_path / "nan.obj", "-o", tmp_path / "o")
    assert code == 2 and "NaN or infinite" in err and not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", ["design", "build"])
def test_2c_voxel_size_inf_stops_before_the_design(tmp_path, command):
    extra = ["--printer", "prusa-mk4"] if command == "build" else []
    code, _, err = run(
        command, LBLOCK, BOX, "--pieces", 3, *extra, "--voxel-size", "inf", "-o", tmp_path / "o"
    )
    assert code == 2 and "--voxel-size" in err and not (tmp_path / "o").exists()


def test_2d_downstream_commands_refuse_an_invalid_puzzle(work, tmp_path):
    """sim reported 'steady', exit 0, for a puzzle verify calls invalid."""
    bad = copy.deepcopy(work["doc"])
    bad["pieces"][0]["placements"][0]["translation"][0] += 40
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    reason = verify(from_dict(bad))["reasons"][0]
    for argv in (
        ["sim", tmp_path / "bad.json", "--quiet"],
        ["fab", tmp_path / "bad.json", "--printer", "prusa-mk4", "-o", tmp_path / "f"],
        ["manual", tmp_path / "bad.json", "-o", tmp_path / "m"],
    ):
        code, _, err = run(*argv)
        assert code == 2 and reason in err and "--no-verify" in err, err
    assert not (tmp_path / "f").exists() and not (tmp_path / "m").exists()


def test_2e_time_limit_nan(tmp_path):
    for command, inputs in (("design", [LBLOCK, BOX]), ("interlock", ["cube:3"])):
        code, _, err = run(
            command, *inputs, "--pieces", 2, "--time-limit", "nan", "-o", tmp_path / "o"
        )
        assert code == 2 and "--time-limit" in err


@pytest.mark.parametrize("command", ["design", "interlock", "build"])
def test_3b_negative_seed(tmp_path, command):
    inputs = {
        "design": [LBLOCK, BOX],
        "interlock": ["cube:3"],
        "build": [LBLOCK, BOX, "--printer", "prusa-mk4"],
    }[command]
    code, _, err = run(command, *inputs, "--pieces", 2, "--seed=-1", "-o", tmp_path / "o")
    assert code == 2 and "--seed" in err and "ValueError" not in err


COMMAND_OUTPUTS = {
    "voxelize": lambda w, o: ["voxelize", LBLOCK, "-o", o],
    "design": lambda w, o: ["design", LBLOCK, BOX, "--pieces", 3, "-o", o],
    "interlock": lambda w, o: ["interlock", "cube:3", "--pieces", 2, "-o", o],
    "build": lambda w, o: ["build", LBLOCK, BOX, "--pieces", 3, "--printer", "prusa-mk4", "-o", o],
    "fab": lambda w, o: ["fab", w["puzzle"], "--printer", "prusa-mk4", "-o", o],
    "sim": lambda w, o: ["sim", w["puzzle"], "-o", o],
    "manual": lambda w, o: ["manual", w["puzzle"], "-o", o],
}


@pytest.mark.parametrize("command", sorted(COMMAND_OUTPUTS))
@pytest.mark.parametrize("where", ["unwritable", "under_a_file", "proc"])
def test_3c_unusable_output_in_every_command(work, tmp_path, monkeypatch, command, where):
    (tmp_path / "afile").write_text("x")
    target = {
        "unwritable": tmp_path / "locked",
        "under_a_file": tmp_path / "afile" / "sub",
        "proc": Path("/proc/dissect-x"),
    }[where]
    if where == "unwritable":
        target.mkdir()
        (target / "report.json").write_text("{}")
        real = os.access
        monkeypatch.setattr(
            dio.os, "access", lambda p, m: False if Path(p) == target else real(p, m)
        )
    before = tree(tmp_path)
    code, _, err = run(*COMMAND_OUTPUTS[command](work, target))
    assert_refused(code, "", err, before, tree(tmp_path))


def test_3d_a_5000_character_form_name(work, tmp_path):
    from dissect.fab import fabricate
    from dissect.fab.fabparams import FabParams
    from dissect.manual import write_manual

    doc = copy.deepcopy(work["doc"])
    doc["forms"][0]["name"] = "x" * 5000
    puzzle = from_dict(doc)
    man = fabricate(puzzle, "prusa-mk4", tmp_path / "fab", FabParams(labels=False, gcode=False))
    assert man["forms"][0]["name"] == "x" * 5000
    assert all(len(Path(f["file"]).name) < 80 for f in man["forms"])
    res = write_manual(puzzle, tmp_path / "manual", image_width=320)
    assert Path(res["pdf"]).stat().st_size > 0
    assert "x" * 5000 in Path(res["html"]).read_text(encoding="utf-8")


def test_4a_4b_fab_checks_what_applies_and_says_where_values_came_from(work, tmp_path):
    from dissect.fab.fabparams import FabParams
    from dissect.fab.printjob import validate

    where = ("prusa-mk4", tmp_path / "o")
    validate(work["puzzle"], *where, FabParams(1.0, labels=False))  # no label, no label depth
    with pytest.raises(InputError, match="`label_depth_mm` must be"):
        validate(work["puzzle"], *where, FabParams(1.0, labels=True))
    doc = copy.deepcopy(work["doc"])
    doc["voxel_size_mm"] = 2000.0
    with pytest.raises(InputError, match="the puzzle's voxel_size_mm must be") as exc:
        validate(from_dict(doc), *where, FabParams())
    assert "--" not in str(exc.value)
    doc["voxel_size_mm"] = 0.3
    with pytest.raises(
        InputError, match="default clearance of printer prusa-mk4 .*voxel_size_mm is 0.3"
    ):
        validate(from_dict(doc), *where, FabParams())


def test_4c_manual_sim_must_be_a_sim_report(work, tmp_path):
    code, _, err = run("manual", work["puzzle"], "--sim", work["puzzle"], "-o", tmp_path / "m")
    assert code == 2 and "is a puzzle, not a sim report" in err and not (tmp_path / "m").exists()
    (tmp_path / "other.json").write_text('{"steady": true}')
    code, _, err = run(
        "manual", work["puzzle"], "--sim", tmp_path / "other.json", "-o", tmp_path / "m"
    )
    assert code == 2 and "not a sim report" in err


def test_4d_max_reasons_negative(work):
    code, out, err = run("verify", work["puzzle"], "--max-reasons=-1")
    assert code == 2 and "--max-reasons" in err and out == ""


def test_4e_library_errors_name_no_flags():
    """Messages of exceptions raised outside dissect/cli (the only layer that
    knows option names) name `parameters`, not flags; tests/test_architecture.py
    checks the raise statements' text, this their string constants."""
    import re

    flag = re.compile(r"(^|[\s(\"'])--[a-z]")
    found = []
    for top in ("dissect", "solver", "fab", "sim", "manual"):
        for path in sorted((ROOT / top).rglob("*.py")):
            if (ROOT / "dissect" / "cli") in path.parents:
                continue
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Raise) and node.exc is not None:
                    for s in ast.walk(node.exc):
                        if (
                            isinstance(s, ast.Constant)
                            and isinstance(s.value, str)
                            and flag.search(s.value)
                            and "prusa-slicer" not in s.value  # the slicer's own flags
                        ):
                            found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {s.value}")
    assert found == []


def test_5a_a_binary_file_named_obj(tmp_path):
    (tmp_path / "x.obj").write_bytes(bytes(range(256)) * 20)
    code, _, err = run("voxelize", tmp_path / "x.obj", "-o", tmp_path / "o")
    assert (
        code == 2 and "not a readable OBJ mesh" in err and "Error" not in err.split("error:", 1)[1]
    )


def test_5c_messages_name_the_flag_given():
    code, _, err = run(
        "design", LBLOCK, BOX, "--pieces", 3, "--up-a", "w", "-o", "/tmp/unused-dissect"
    )
    assert code == 2 and "--up-a" in err and "'w'" in err
    code, _, err = run("interlock", "", "--pieces", 2, "-o", "/tmp/unused-dissect")
    assert code == 2 and "shape is empty" in err
    code, out, _ = run("voxelize", "--help")
    assert "%%" not in out and "5%" in out


def test_5d_outputs_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        assert run("voxelize", LBLOCK, "-r", 6, "-o", tmp_path / "o")[0] == 0
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in (tmp_path / "o").iterdir()}
    assert set(modes.values()) == {0o644}, modes
    assert (tmp_path / "o").stat().st_mode & 0o777 == 0o755


def test_5e_glyphs_the_pdf_font_lacks_are_named():
    from dissect.manual.document import Document, Page, Para
    from dissect.manual.pdf import missing_glyphs

    doc = Document("t", [Page("a", "чашка αβγ Ünïcödé", blocks=[Para("杯子 ok")])])
    assert missing_glyphs(doc) == ["子", "杯"]
    assert missing_glyphs(Document("t", [Page("a", "чашка αβγ")])) == []


def test_every_help_prints():
    """`dissect --help` and each command's --help: exit 0, every option listed
    (the help texts are built from the parameters' declarations)."""
    from dissect.cli import COMMANDS

    code, out, _ = run("--help")
    names = [c.rsplit("_", 1)[1] for c in COMMANDS]
    assert code == 0 and all(n in out for n in names), out
    for name in names:
        code, out, err = run(name, "--help")
        assert code == 0 and out.startswith(f"usage: dissect {name}") and err == "", err
