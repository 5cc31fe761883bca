"""The planar puzzle's tests in the simulator (sim/planar.py): on a table, shaken in
the plane and tilted; judged as every test is, by the pieces' relative motion."""

import numpy as np

from dissect.core.puzzle import from_label_grids
from dissect.sim import planar
from dissect.sim.model import build_form
from dissect.sim.simparams import SimParams
from dissect.sim.simulation import _test_record, simulate


def _bars():
    """Two 2 x 4 tiles side by side: nothing holds them together but the table."""
    g = np.zeros((4, 4, 1), np.int32)
    g[:2], g[2:] = 1, 2
    pz = from_label_grids([g, g], ["a", "b"], voxel_size_mm=8.0, disassembly=[[(1, "-x")]] * 2)
    pz.extra["motion"] = "planar"
    return pz


def test_planar_tests_and_loads():
    names = [s.name for s in planar.test_specs(("shake", "drop"))]
    assert names == ["shake-table-x", "shake-table-y", "tilt-+x", "tilt--x", "tilt-+y", "tilt--y"]
    assert planar.tilt_angle(-0.1) == 0 and planar.tilt_angle(100) == 0
    top = planar.tilt_angle(planar.TILT_RAMP_S + planar.TILT_HOLD_S / 2)
    assert np.isclose(np.degrees(top), planar.TILT_DEG)
    g = _bars().forms[0].labels
    from dissect.core.protocol import Protocol

    loads = planar.planar_loads(g, 8.0, Protocol())
    assert all(ld.support == "table" and ld.load_g[2] < 0 for ld in loads)
    assert {ld.name for ld in loads} >= {"tilt-+x", "tilt--y", "shake-table-x+", "shake-table-y-"}


def test_tilted_table_parts_loose_tiles_and_a_level_one_does_not():
    """Tilted beyond the friction angle the two loose tiles slide and spin apart; a
    still, level table (tilt 0) leaves them where they are."""
    pz = _bars()
    params = SimParams()
    model = build_form(pz, 0, params, None)
    spec = planar.test_specs(("drop",))[0]
    rec = _test_record(spec, planar.run_tilt(model, spec), model, params)
    assert not rec["pass"] and rec["max_displacement_voxels"] > 1
    keep = planar.TILT_DEG
    try:
        planar.TILT_DEG = 0.0
        rec = _test_record(spec, planar.run_tilt(model, spec), model, params)
    finally:
        planar.TILT_DEG = keep
    assert rec["pass"] and rec["max_displacement_voxels"] < 0.01


def test_simulate_a_planar_puzzle_reports_planar_tests():
    rep = simulate(_bars(), forms=["a"], tests=("drop",))
    assert rep["motion"] == "planar" and rep["parameters"]["tilt_deg"] == planar.TILT_DEG
    fr = rep["forms"][0]
    assert [t["test"] for t in fr["tests"]] == ["tilt-+x", "tilt--x", "tilt-+y", "tilt--y"]
    assert [t["test"] for t in fr["static"]["tests"]] == [
        "tilt-+x",
        "tilt--x",
        "tilt-+y",
        "tilt--y",
    ]
    assert not fr["steady"]
