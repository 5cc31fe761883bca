"""The simulator tells steady from unsteady (pybullet; small puzzles, short tests).

Shaking is shortened to 1 s per axis and drops to a few orientations where
that is enough for the physics; every control is still decided by the engine,
and each assertion would fail if the fit, the friction or the verdict were wrong.
"""

import numpy as np
import pytest

from dissect.core import jsonfmt, samples
from dissect.core.puzzle import from_label_grids
from dissect.core.verify import verify
from dissect.sim import scenarios
from dissect.sim.model import build_form
from dissect.sim.simparams import SimParams
from dissect.sim.simulation import simulate
from dissect.sim.verdict import relative_motion
from dissect.sim.world import World

pytestmark = pytest.mark.slow  # designs, fabricates or simulates whole puzzles

FAST = SimParams(shake_seconds=1.0, settle_s=0.3, drop_settle_s=0.6)


def _passes(rep):
    return {(f["name"], t["test"]): t["pass"] for f in rep["forms"] for t in f["tests"]}


def corner_cups():
    """The nested cups with the outer cup's roof and +y wall given to the
    inner cup: {1, 2} then sits in a corner, free along +x, +y and +z."""
    g = samples.nested_cups_grid().copy()
    top, side = g[1:, :, 5], g[1:, 5, :]
    top[top == 3] = 2
    side[side == 3] = 2
    return samples.make_puzzle(g, samples.greedy_order(g), "corner")


@pytest.fixture(scope="module")
def cups_report():
    return simulate(samples.nested_cups(), params=FAST.but(drops=3), seed=0)


def test_nested_cups_are_steady(cups_report):
    rep = cups_report
    assert rep["steady"], [f["failures"] for f in rep["forms"]]
    for f in rep["forms"]:
        names = [t["test"] for t in f["tests"]]
        assert names[:6] == [f"shake-{h}-{a}" for h in ("held", "table") for a in "xyz"]
        assert sum(n.startswith("drop-soft") for n in names) == 3
        assert sum(n.startswith("drop-hard") for n in names) == 3
        assert f["held_piece"] == 3  # the outer cup, the largest piece
        soft = [t for t in f["tests"] if not t["test"].startswith("drop-hard")]
        assert max(t["max_displacement_voxels"] for t in soft) < 0.2
        assert f["fit"]["clamped_groups"] > 0
        # the weak link the report names: the inner pair slides out along its
        # free direction, held by 80 clamped faces for its 80 voxels (docs/sim.md)
        h = f["hold"]
        assert (h["pieces"], h["clamped_faces"], h["voxels"]) == ([1, 2], 80, 80)
        assert h["g"] == pytest.approx(62, abs=0.5)


def test_a_designed_puzzle_is_steady():
    """A 5-piece cube the solver designed (tests/data, 10 mm voxels, both
    forms generalized interlocking), form cubeA_2: steady in the hand, on
    the table and on the blanket with the default fit. Its piece 1 holds
    ~44 g on its own by the fit at the default 30 kPa, about the blanket's
    peak; in blanket drop 5 it slides 0.26 voxel at 20 kPa (docs/sim.md), so
    this fails when the blanket is too hard or the fit too weak."""
    from pathlib import Path

    from dissect.core.puzzle import load

    puz = load(Path(__file__).parent / "data" / "designed_cube5_10mm.json")
    assert all(f["generalized_interlocking"] for f in verify(puz)["forms"])
    rep = simulate(puz, forms=["cubeA_2"], params=FAST.but(drops=5), seed=0)
    assert rep["steady"], [f["failures"] for f in rep["forms"]]
    f = rep["forms"][0]
    soft = [t for t in f["tests"] if not t["test"].startswith("drop-hard")]
    assert len(soft) == 11 and max(t["max_displacement_voxels"] for t in soft) < 0.25


def test_controls_are_not_steady():
    cases = {
        "slabs": samples.make_puzzle(samples.slabs_grid(3), name="slabs"),
        "blocks": samples.make_puzzle(samples.blocks_grid(), name="blocks"),
        "corner": corner_cups(),
    }
    fr = verify(cases["corner"])["forms"][0]
    assert not fr["generalized_interlocking"]
    assert ["+x", "+y"] in [v["directions"] for v in fr["gi_violations"]]
    assert [1, 2] in [s for v in fr["gi_violations"] for s in v["free_subsets"]]
    for name, puz in cases.items():
        rep = simulate(puz, params=FAST.but(drops=1))
        f = rep["forms"][0]
        assert not rep["steady"], name
        held = {t["test"]: t for t in f["tests"]}
        assert not held["shake-held-x"]["pass"], name  # held by one piece, the rest slides off
        assert not held["drop-soft-1"]["pass"], name
        assert held["shake-held-x"]["moved"] and f["failures"]
    # the slabs merely rest on each other: the fit gives them no pressure
    assert (
        simulate(cases["slabs"], tests=("shake",), params=FAST.but(shake_seconds=0.2))["forms"][0][
            "fit"
        ]["clamped_groups"]
        == 0
    )


def test_friction_zero_lets_the_free_pair_slide_out(cups_report):
    rep = simulate(samples.nested_cups(), params=FAST.but(friction=0.0, drops=3))
    assert not rep["steady"]
    a = {t["test"]: t for t in rep["forms"][0]["tests"]}
    # cups_a: {1, 2} is free along +x: shaking along x in the hand throws it out, along y and z not
    assert not a["shake-held-x"]["pass"]
    assert {m["piece"] for m in a["shake-held-x"]["moved"]} == {1, 2}
    assert a["shake-held-y"]["pass"] and a["shake-held-z"]["pass"]
    assert any(not t["pass"] for n, t in a.items() if n.startswith("drop-soft"))
    # with the default friction the same tests pass
    ok = {t["test"]: t for t in cups_report["forms"][0]["tests"]}
    assert ok["shake-held-x"]["pass"]


def _peg_pull(model, force_mn, hold_steps=200, release_steps=100, ramp_steps=20):
    """Hold the tube, pull the peg along +x (ramped up over ramp_steps, held,
    then released): (largest slide while pulled, slide at the end), voxels."""
    with World(model) as w:
        w.add_pieces(np.eye(3), np.zeros(3))
        w.gravity = 0.0
        bid = w.hold(1)
        home, orn = w.body_pose(bid)[0], w.quat(bid)
        x0 = w.piece_poses()[2][1][0]
        peak = 0.0
        for i in range(hold_steps + release_steps):
            w.drive(home, [0, 0, 0], orn)
            f = force_mn * min(1.0, (i + 1) / ramp_steps) if i < hold_steps else 0.0
            w.apply_force(2, [f, 0, 0])
            w.step()
            if i < hold_steps:
                peak = max(peak, (w.piece_poses()[2][1][0] - x0) / 10.0)
        return peak, (w.piece_poses()[2][1][0] - x0) / 10.0


def test_fit_holds_a_peg_up_to_mu_times_pressure_times_area():
    """A 3-voxel peg in a tube closed at -x: clamped between opposite faces
    on 4 sides (12 voxel faces), resting against the back wall (one-sided,
    no pressure). Pulled out (the pull ramped up over 20 ms) it holds at 0.9
    x mu * p * 12 faces, springing back when let go, and slides out at 1.1 x."""
    g = np.ones((4, 3, 3), np.int32)
    g[1:, 1, 1] = 2
    puz = from_label_grids([g], ["peg"], voxel_size_mm=10.0)
    model = build_form(puz, 0, SimParams(fit_pressure_kpa=20.0, friction=0.25))
    fit = model.fit_summary()
    # 4 clamped groups (the tube's walls around the peg, 3 faces each); the back wall is not clamped
    assert (
        fit["clamped_area_faces"] == 12.0 and fit["face_groups"] == 5 and fit["clamped_groups"] == 4
    )
    limit = 0.25 * 20.0 * 12 * 10.0**2  # mu * kPa * mm^2 = mN
    peak, end = _peg_pull(model, 0.9 * limit)
    assert peak < 0.4 and abs(end) < 0.1  # voxels: an elastic stretch, no slip to speak of
    assert _peg_pull(model, 0.5 * limit)[1] < 0.01
    assert _peg_pull(model, 1.1 * limit)[1] > 1.0


def test_same_seed_same_report_other_seed_other_orientations():
    puz = samples.nested_cups()
    kw = dict(forms=["cups_a"], tests=("drop",), params=FAST.but(drops=2))
    a = jsonfmt.dumps(simulate(puz, seed=5, **kw))
    assert a == jsonfmt.dumps(simulate(puz, seed=5, **kw))
    other = simulate(puz, seed=6, **kw)["forms"][0]["tests"][0]["orientation"]
    assert other != simulate(puz, seed=5, **kw)["forms"][0]["tests"][0]["orientation"]


def test_verdicts_do_not_change_when_the_time_step_is_halved():
    cases = [samples.nested_cups(forms=1), samples.make_puzzle(samples.slabs_grid(3), name="slabs")]
    for puz in cases:
        full = simulate(puz, params=FAST.but(drops=2))
        half = simulate(puz, params=FAST.but(drops=2, time_step_s=FAST.time_step_s / 2))
        assert _passes(full) == _passes(half), puz.forms[0].name


def test_a_resting_assembly_does_not_creep():
    """Two seconds standing on a still table and held still in the hand: no
    piece drifts (sleeping is off; iterations and time step keep the soft
    clamps from creeping)."""
    p = SimParams(shake_amplitude_mm=0.0, shake_seconds=2.0, settle_s=0.0)
    model = build_form(samples.nested_cups(forms=1), 0, p)
    vox = {b.pid: b.voxels for b in model.bodies}
    for kind in ("shake-table", "shake-held"):
        out = scenarios.run(model, scenarios.TestSpec(f"{kind}-x", kind, axis="x"))
        assert out.stopped_s >= 2.0
        mot = relative_motion(vox, out.poses, model.voxel_mm)
        assert max(m["displacement_voxels"] for m in mot.values()) < 0.03, kind


def _blanket_landing(dt: float, sheet_ratio: float) -> float:
    """Peak deceleration plus gravity (g) of a 5x5x5 block of two slabs (10 mm
    voxels, 155 g) landing flat on the blanket from 80 cm, from the change of
    its centre of mass's velocity per step over the first 0.1 s."""
    g = np.ones((5, 5, 5), int)
    g[:, :, 3:] = 2
    model = build_form(
        samples.make_puzzle(g, name="block"),
        0,
        SimParams(time_step_s=dt, blanket_sheet_mass_ratio=sheet_ratio),
    )
    R = np.eye(3)
    with World(model, dt) as w:
        w.add_soft_floor(scenarios.footprint_mm2(model))
        w.add_pieces(R, scenarios.placement(model, R, scenarios.DROP_START_MM))
        w.set_velocity([0.0, 0.0, -np.sqrt(2 * 9806.65 * (800 - scenarios.DROP_START_MM))])
        m = 1.0 / w.inv_m
        v_prev, peak = (m @ w.v[:, 2]) / m.sum(), 0.0
        for _ in range(int(round(0.1 / dt))):
            w.step()
            v = (m @ w.v[:, 2]) / m.sum()
            peak = max(peak, (v - v_prev) / dt / 9806.65 + 1.0)
            v_prev = v
    return peak


def test_the_blanket_stops_a_block_as_its_spring_damper_does_even_with_a_very_light_sheet():
    """The blanket's spring and damper act on its sheet implicitly: with a
    sheet of 0.1 % of the block's mass (the damper's c dt / m = 80 at 1 ms),
    the landing still peaks within 5 % of the one-degree-of-freedom model at
    1 ms and at 0.25 ms. (Integrated explicitly it peaked at 45.1 g at 1 ms,
    17 % over the model's 38.6 g.)"""
    from dissect.core.protocol import Protocol, blanket_peak_g

    ref = blanket_peak_g(0.155, 2500.0, Protocol()) + 1.0  # deceleration plus gravity
    for dt in (0.001, 0.00025):
        assert abs(_blanket_landing(dt, 0.001) / ref - 1.0) < 0.05, dt
