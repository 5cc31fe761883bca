"""`dissect sim`: exit statuses, --json, -o DIR, clear one-line errors."""

import json

import pytest

from dissect.core import samples
from dissect.core.puzzle import save

QUICK = ["--shake-seconds", "0.5", "--drops", "1", "--quiet"]


def test_steady_puzzle_exits_0_and_prints_json(cli, tmp_path):
    path = tmp_path / "cups.json"
    save(samples.nested_cups(forms=1), path)
    r = cli("sim", path, "--tests", "shake", "--json", *QUICK)
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["steady"] is True and rep["forms"][0]["name"] == "cups"
    t = rep["forms"][0]["tests"][0]
    assert {"test", "pass", "max_displacement_voxels", "worst_piece"} <= set(t)
    assert rep["parameters"]["friction"] == 0.25 and rep["parameters"]["seed"] == 0


def test_unsteady_puzzle_exits_1_and_names_the_pieces(cli, tmp_path):
    path = tmp_path / "blocks.json"
    save(samples.make_puzzle(samples.blocks_grid(), name="blocks"), path)
    out = tmp_path / "out"
    r = cli(
        "sim", path, "--tests", "shake,drop", "-o", out, "--no-verify", *QUICK
    )  # not interlocking
    assert r.returncode == 1, r.stderr
    assert "NOT steady" in r.stdout and "moved" in r.stdout
    rep = json.loads((out / "sim.json").read_text())
    assert rep["steady"] is False
    worst = rep["pictures"]
    assert (out / worst["gif"]).stat().st_size > 1000 and (out / worst["final_png"]).exists()
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []


def test_bad_input_exits_2_with_one_line(cli, tmp_path):
    path = tmp_path / "cups.json"
    save(samples.nested_cups(), path)
    cases = [
        (["sim", tmp_path / "missing.json"], "no such file"),
        (["sim", path, "--tests", "wobble"], "--tests"),
        (["sim", path, "--friction", "-1"], "friction"),
        (["sim", path, "--form", "nope"], "form 'nope'"),
        (["sim", path, "--drops", "0"], "drops"),
        (["sim", path, "--voxel-size", "0"], "--voxel-size"),
    ]
    for args, words in cases:
        r = cli(*args, "--quiet")
        assert r.returncode == 2, (args, r.stderr)
        assert words in r.stderr and r.stderr.count("\n") == 1, r.stderr
        assert r.stdout == ""


def test_output_dir_that_is_a_file_is_refused_and_kept(cli, tmp_path):
    path = tmp_path / "cups.json"
    save(samples.nested_cups(), path)
    target = tmp_path / "taken"
    target.write_text("keep me")
    r = cli("sim", path, "-o", target, "--quiet")
    assert r.returncode == 2 and target.read_text() == "keep me"


def test_options_take_defaults_and_ranges_from_simparams():
    """Each option that sets a SimParams field states (or has) the field's
    default and accepts exactly its range: the declaration is read, not copied."""
    import argparse
    import dataclasses

    from dissect.cli import build_parser
    from dissect.cli.cmd_sim import PARAM_HELP
    from dissect.core.specs import default_of, spec_of
    from dissect.sim.simparams import SimParams

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    fields = {f.name for f in dataclasses.fields(SimParams)}
    actions = [a for a in sub.choices["sim"]._actions if a.dest in fields]
    assert sorted(a.dest for a in actions) == sorted(PARAM_HELP)
    for a in actions:
        want, spec = default_of(SimParams, a.dest), spec_of(SimParams, a.dest)
        assert a.default == want if a.default is not None else f"default {want:g}" in a.help
        assert a.type(str(want)) == want
        for outside in [
            spec.hi and spec.hi * 1.01 + 1,
            spec.lo - 1 if spec.lo is not None else None,
        ]:
            if outside:
                with pytest.raises(argparse.ArgumentTypeError):
                    a.type(str(outside))


def test_engine_static_is_fast_and_names_the_failed_loads(cli, tmp_path):
    path = tmp_path / "blocks.json"
    save(samples.make_puzzle(samples.blocks_grid(), name="blocks"), path)
    r = cli("sim", path, "--engine", "static", "--json", "--no-verify", "--quiet")
    assert r.returncode == 1, r.stderr
    rep = json.loads(r.stdout)
    f = rep["forms"][0]
    assert rep["checks"] == ["static"] and f["tests"] == [] and f["dynamic_steady"] is None
    assert f["static_steady"] is False and f["static"]["hand_g"]["-z"] == 0.0
    assert any(line.startswith("static shake-held-z-") for line in f["failures"])
    r = cli("sim", path, "--engine", "static", "--no-verify", "--quiet")
    assert "static: NOT steady" in r.stdout and "simulated:" not in r.stdout
    path = tmp_path / "cups.json"
    save(samples.nested_cups(forms=1), path)
    r = cli("sim", path, "--engine", "dynamic", "--json", "--tests", "shake", *QUICK)
    rep = json.loads(r.stdout)
    assert r.returncode == 0 and rep["checks"] == ["dynamic"] and "static" not in rep["forms"][0]
    r = cli("sim", path, "--engine", "stat")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_fit_from_push_sets_the_pressure_of_the_calibration_peg(cli, tmp_path):
    """3.0 N on the calibration peg (400 mm^2 clamped, mu 0.25) is 30 kPa; 1.5 N is 15."""
    path = tmp_path / "cups.json"
    save(samples.nested_cups(forms=1), path)
    for push, kpa in (("3.0", 30.0), ("1.5", 15.0)):
        r = cli("sim", path, "--engine", "static", "--json", "--fit-from-push", push, "--quiet")
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["parameters"]["fit_pressure_kpa"] == pytest.approx(kpa)
    for bad in (["--fit-from-push", "0"], ["--fit-from-push", "2", "--fit-pressure", "20"]):
        r = cli("sim", path, "--engine", "static", *bad)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "--fit-from-push" in cli("sim", path, "--fit-from-push", "0").stderr
