"""`dissect fab` and `dissect printers` from the command line: bad inputs exit 2
with nothing written; a real run slices its plates when prusa-slicer is on PATH."""

import json
import shutil
import subprocess

import pytest

from dissect.core import samples
from dissect.core.puzzle import save
from dissect.fab import slicer


@pytest.fixture(scope="module")
def cups_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("in") / "cups.json"
    save(samples.nested_cups(voxel_size_mm=4.0), path)
    return path


def test_printers_lists_profiles(cli):
    r = cli("printers")
    assert r.returncode == 0, r.stderr
    for name in (
        "prusa-mk4",
        "prusa-mini",
        "bambu-x1c",
        "bambu-p1s",
        "creality-ender3-v2",
        "ultimaker-2plus",
        "formlabs-form3",
    ):
        assert name in r.stdout
    assert "223 x 223 x 205" in r.stdout  # the Ultimaker 2+'s build volume
    data = json.loads(cli("printers", "--json").stdout)
    assert {p["key"] for p in data} >= {"prusa-mk4", "formlabs-form3"}


@pytest.mark.parametrize(
    "extra, message",
    [
        (
            ["--printer", "prusa-mk9"],
            "unknown printer 'prusa-mk9'; valid printers: bambu-p1s, bambu-x1c",
        ),
        (["--printer", "prusa-mk4", "--clearance", "-0.1"], "argument --clearance: must be >= 0"),
        (
            ["--printer", "prusa-mk4", "--clearance", "2"],
            "--clearance (2 mm) must be below half a voxel: the puzzle's voxel_size_mm is 4 mm",
        ),
        (["--printer", "prusa-mk4", "--voxel-size", "0"], "argument --voxel-size: must be > 0"),
        (["--printer", "prusa-mk4", "--slicer-config", "/nonexistent.ini"], "no such file"),
        (
            ["--printer", "formlabs-form3", "--voxel-size", "60"],
            "does not fit the build volume of Formlabs Form 3",
        ),
    ],
)
def test_bad_input_exit_2_nothing_written(cli, cups_file, tmp_path, extra, message):
    out = tmp_path / "out"
    r = cli("fab", cups_file, *extra, "-o", out)
    assert r.returncode == 2, r.stderr
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("dissect fab: error: ")]
    assert len(errors) == 1 and message in errors[0]
    assert not out.exists()
    assert not list(tmp_path.glob(".out.*"))  # no staging directory left behind


def test_unreadable_puzzle_keeps_existing_output(cli, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    out = tmp_path / "out"
    out.mkdir()
    (out / "manifest.json").write_text("keep me")
    r = cli("fab", bad, "--printer", "prusa-mk4", "-o", out)
    assert r.returncode == 2 and "is not JSON" in r.stderr
    assert (out / "manifest.json").read_text() == "keep me" and len(list(out.iterdir())) == 1
    r = cli("fab", tmp_path / "missing.json", "--printer", "prusa-mk4", "-o", tmp_path / "o2")
    assert r.returncode == 2 and "no such file" in r.stderr and not (tmp_path / "o2").exists()


def test_footer_parsing():
    text = (
        "G1 X1\n; filament used [mm] = 1856.41\n; filament used [cm3] = 4.47\n"
        "; filament used [g] = 5.54\n; total filament used [g] = 5.54\n"
        "; estimated printing time (normal mode) = 1d 2h 39m 4s\n"
    )
    stats = slicer.parse_footer(text)
    assert stats == {
        "print_time_s": 95944,
        "print_time": "1d 2h 39m 4s",
        "filament_mm": 1856.41,
        "filament_cm3": 4.47,
        "filament_g": 5.54,
    }
    assert slicer.parse_duration("39m 4s") == 2344 and slicer.parse_duration("soon") is None


@pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer is not on PATH")
def test_fab_cli_slices_plates(cli, cups_file, tmp_path):
    out = tmp_path / "job"
    r = cli("fab", cups_file, "--printer", "prusa-mini", "-o", out, "--quiet")
    assert r.returncode == 0, r.stderr
    man = json.loads((out / "manifest.json").read_text())
    assert "plate 1" in r.stdout and man["slicer"]["config"] == "generated"
    for pl in man["plates"]:
        gcode = out / pl["gcode"]
        assert gcode.is_file() and (out / pl["ini"]).is_file()
        assert pl["print_time_s"] > 0 and pl["filament_g"] > 0 and pl["print_time"]
        info = subprocess.run(
            ["prusa-slicer", "--info", str(out / pl["file"])], capture_output=True, text=True
        ).stdout
        assert info.count("manifold = yes") == len(pl["pieces"])
        assert "open_edges" not in info and "facets_reversed" not in info
    assert man["totals"]["print_time_s"] == sum(pl["print_time_s"] for pl in man["plates"])
    # the user's own ini is used as given
    ini = tmp_path / "mine.ini"
    ini.write_text(
        (out / "plate_1.ini").read_text().replace("fill_density = 15%", "fill_density = 60%")
    )
    r = cli(
        "fab",
        cups_file,
        "--printer",
        "prusa-mini",
        "--no-labels",
        "--slicer-config",
        ini,
        "-o",
        tmp_path / "job2",
        "--quiet",
    )
    assert r.returncode == 0, r.stderr
    man2 = json.loads((tmp_path / "job2/manifest.json").read_text())
    assert man2["slicer"]["config"] == str(ini) and man2["plates"][0]["ini"] is None
    assert man2["totals"]["filament_g"] > man["totals"]["filament_g"]  # denser infill


@pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer is not on PATH")
def test_prusaslicer_reads_edge_contacts_as_manifold(tmp_path):
    """A piece whose voxels touch only along edges and at a corner: PrusaSlicer
    (which welds vertices by position) still finds every object manifold."""
    import numpy as np

    from dissect.core.puzzle import from_label_grids
    from dissect.fab import fabricate
    from dissect.fab.fabparams import FabParams

    g = np.zeros((3, 3, 3), int)
    for v in (
        [0, 0, 0],
        [1, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [1, 1, 1],
        [2, 1, 2],
        [1, 1, 2],
        [2, 2, 1],
        [2, 2, 2],
    ):
        g[tuple(v)] = 1
    g[g == 0] = 2  # the rest of the cube, and one corner voxel as piece 3
    g[0, 2, 2] = 3
    from scipy import ndimage

    assert ndimage.label(g == 2)[1] == 1 and ndimage.label(g == 1)[1] == 1
    puzzle = from_label_grids([g], ["knot"], voxel_size_mm=6.0)
    man = fabricate(puzzle, "prusa-mk4", tmp_path / "o", FabParams(labels=False, gcode=False))
    for f in [tmp_path / "o" / man["plates"][0]["file"]] + [
        tmp_path / "o" / p["file"] for p in man["pieces"]
    ]:
        info = slicer.info(shutil.which("prusa-slicer"), f, tmp_path)
        assert info and all(o.get("manifold") == "yes" for o in info), (f, info)
        assert not any("open_edges" in o or "facets_reversed" in o for o in info)
