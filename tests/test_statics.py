"""The static check (dissect.core.statics) on cases with answers by hand."""

import numpy as np
import pytest

from dissect.core import samples
from dissect.core.hold import hold_g, weakest_sets
from dissect.core.statics import LOAD_CAP_G, Load, Material, StaticCheck, check

G = 9806.65


def test_a_block_on_a_shelf_is_held_down_not_up():
    g = np.zeros((3, 1, 3), np.int32)
    g[:, 0, 0] = 1  # the shelf (held: the largest piece)
    g[0, 0, 1:] = 1
    g[1, 0, 1] = 2  # a block on the shelf, beside the shelf's upright
    sc = StaticCheck(g, Material(voxel_mm=10.0))
    assert sc.held == 1
    assert sc.capacity("hand", (0, 0, -1)) == LOAD_CAP_G  # the shelf carries it, any load
    assert sc.capacity("hand", (0, 0, 1)) == 0.0  # it lifts off: nothing holds it up
    assert sc.capacity("hand", (-1, 0, 0)) == LOAD_CAP_G  # against the upright
    assert sc.capacity("hand", (1, 0, 0)) == 0.0  # no friction between pieces that merely touch


def test_a_block_under_a_ledge_falls():
    g = np.zeros((2, 1, 3), np.int32)
    g[:, 0, 2] = 1
    g[0, 0, :] = 1
    g[1, 0, 1] = 2  # hangs under the ledge, beside the upright: only a fit could hold it
    sc = StaticCheck(g, Material(voxel_mm=10.0))
    assert sc.capacity("hand", (0, 0, -1)) == 0.0
    assert sc.capacity("hand", (0, 0, 1)) == LOAD_CAP_G


def _peg():
    g = np.ones((4, 3, 3), np.int32)
    g[1:, 1, 1] = 2  # 3 voxels in a tube closed at -x, open at +x: clamped by 12 faces
    return g


def test_the_fit_holds_a_peg_by_mu_p_a_and_nothing_else_does():
    mat = Material(friction=0.25, fit_pressure_kpa=20.0, density_g_cm3=1.24, voxel_mm=10.0)
    sc = StaticCheck(_peg(), mat)
    push_mn = 0.25 * 20.0 * 12 * 10.0**2  # mu p A in kPa mm^2 = mN
    weight_mn = 3 * 10.0**3 * 1.24e-6 * G
    assert sc.capacity("hand", (1, 0, 0)) == pytest.approx(push_mn / weight_mn, rel=1e-6)
    # the same as the weakest fit's translation-only bound, which ignores nothing here
    w = [x for x in weakest_sets(_peg()) if x.direction == "+x"][0]
    assert sc.capacity("hand", (1, 0, 0)) == pytest.approx(
        hold_g(w.faces_per_voxel, 10.0, 0.25, 20.0, 1.24) * 9806.65 / G, rel=1e-6
    )
    assert sc.capacity("hand", (-1, 0, 0)) == LOAD_CAP_G  # against the back wall
    # no fit, no hold: normal forces cannot be invented to buy friction
    assert StaticCheck(_peg(), Material(fit_pressure_kpa=0.0, voxel_mm=10.0)).capacity(
        "hand", (1, 0, 0)
    ) == pytest.approx(0.0, abs=1e-9)
    assert StaticCheck(_peg(), Material(friction=0.0, voxel_mm=10.0)).capacity(
        "hand", (1, 0, 0)
    ) == pytest.approx(0.0, abs=1e-9)


def test_a_column_on_a_floor_slides_or_tips():
    """A 1x1x3 column standing on the floor, pushed sideways by h g under
    gravity: it slides when h > mu and tips over its edge when h > 1/3 (half
    its width over the height of its centre)."""
    g = np.zeros((1, 1, 3), np.int32)
    g[0, 0, :] = 1
    g2 = np.zeros((2, 1, 3), np.int32)  # two pieces: the column on a base piece
    g2[:, 0, 0] = 1
    g2[0, 0, :] = 2
    for mu, first in ((0.25, 0.25), (0.5, 1 / 3)):
        sc = StaticCheck(g, Material(friction=mu, voxel_mm=10.0))
        for h in (first - 0.02, first + 0.02):
            ok, _ = sc.holds(Load("push", "table", (h, 0.0, -1.0)))
            assert ok == (h < first), (mu, h)
    # on the floor the base is not held by any hand: a load pointing away from the floor is not held
    assert StaticCheck(g2, Material(voxel_mm=10.0)).capacity("table", (0, 0, 1)) == 0.0


def test_floor_friction_resists_a_twist():
    """A block whose centre of mass is not above the centre of its floor
    faces: pushed sideways on a table, the push and the floor's friction make
    a couple about z, which friction spread over the floor faces (at their
    corners, as in the simulator) resists. It slides at mu, as any block on a
    floor. (With one friction force at the faces' centre it held no sideways
    load at all.)"""
    g = np.zeros((3, 2, 2), np.int32)
    g[:, 0, 0] = 1  # the floor faces: one row along x
    g[:, :, 1] = 1  # the top overhangs it along +y: centre of mass at y = 0.83 voxel
    sc = StaticCheck(g, Material(friction=0.25, voxel_mm=10.0))
    for h in (0.1, 0.24):
        for d in ((h, 0, -1), (-h, 0, -1)):
            assert sc.holds(Load("push", "table", d))[0], d
    assert not sc.holds(Load("push", "table", (0.26, 0, -1)))[0]
    # along y no twist, but the overhang tips over the +y edge of the floor faces
    # (centre of mass 0.17 voxel inside it, 1.17 voxels up: at 0.14 g)
    assert sc.holds(Load("push", "table", (0, -0.2, -1)))[0]
    assert sc.holds(Load("push", "table", (0, 0.13, -1)))[0]
    assert not sc.holds(Load("push", "table", (0, 0.15, -1)))[0]


def test_controls():
    mat = Material(voxel_mm=10.0)
    cups = samples.nested_cups_grid()
    loads = [Load("gravity", "hand", (0, 0, -1)), Load("shake", "hand", (1.0, 0, -1))]
    assert check(cups, mat, loads)["steady"]
    assert not check(cups, Material(friction=0.0, voxel_mm=10.0), loads)["steady"]
    for grid in (samples.slabs_grid(3), samples.blocks_grid()):
        assert not check(grid, mat, loads)["steady"]
    # the hold never exceeds the weakest fit's translation-only bound
    for grid in (cups, samples.compartment_box_grid(1, 1, 1)):
        sc = StaticCheck(grid, mat)
        for w in weakest_sets(grid):
            d = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0)}
            d |= {"+z": (0, 0, 1), "-z": (0, 0, -1)}
            bound = hold_g(w.faces_per_voxel, 10.0, 0.25, 30.0, 1.24) * 9806.65 / G
            assert sc.capacity("hand", d[w.direction]) <= bound * (1 + 1e-6)


def test_the_report_is_plain_data_and_the_same_each_time():
    from dissect.core import jsonfmt

    g = samples.caged_blocks_grid(1, 2, 2)
    mat = Material(voxel_mm=8.0)
    loads = [Load("drop-+x", "+x", (35.0, 0, 0)), Load("gravity", "hand", (0, 0, -1))]
    a = check(g, mat, loads)
    assert a["steady"] and a["held_piece"] == 1
    assert set(a["hand_g"]) == set(a["landing_g"]) == {"+x", "-x", "+y", "-y", "+z", "-z"}
    assert jsonfmt.dumps(a) == jsonfmt.dumps(check(g, mat, loads))


def test_carries_answers_what_holds_does_around_the_capacity():
    from dissect.core.protocol import Protocol, static_loads

    p = Protocol()
    for grid in (
        samples.nested_cups_grid(),
        samples.caged_blocks_grid(1, 2, 2),
        samples.slabs_grid(3),
    ):
        sc = StaticCheck(grid, p.material(8.0))
        loads = static_loads(grid, 8.0, p)
        fresh = StaticCheck(grid, p.material(8.0))  # no capacities cached: the programme itself
        for ld in loads:
            ok, cap = sc.holds(ld)
            assert fresh.carries(ld) == ok
            v = np.asarray(ld.load_g, float) / np.linalg.norm(ld.load_g)
            if 0 < cap < LOAD_CAP_G:  # just below and above the capacity
                for f, want in ((0.99, True), (1.01, False)):
                    probe = StaticCheck(grid, p.material(8.0))
                    assert probe.carries(Load("probe", ld.support, tuple(v * cap * f))) == want
