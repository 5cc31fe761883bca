"""sim geometry, mass properties, fit pads and the verdict: plain numpy, no engine."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dissect.core import samples
from dissect.core.puzzle import from_label_grids
from dissect.sim.fit import overlap_fraction, pad_force_mn
from dissect.sim.geometry import confined, fit_pads, mass_properties, merge_boxes
from dissect.sim.model import SimParams, build_form
from dissect.sim.scenarios import shake_offset
from dissect.sim.verdict import judge, relative_motion


def _cover(boxes, shape):
    occ = np.zeros(shape, int)
    for lo, hi in boxes:
        occ[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] += 1
    return occ


def test_merge_boxes_covers_exactly_once_with_few_boxes():
    g = samples.nested_cups_grid()
    for pid in (1, 2, 3):
        vox = np.argwhere(g == pid)
        boxes = merge_boxes(vox)
        occ = _cover(boxes, g.shape)
        assert occ.max() == 1 and (occ > 0).sum() == len(vox)
        assert (occ[tuple(vox.T)] == 1).all()
        assert len(boxes) <= 6  # a block, a cup, a cup: a handful of boxes, not voxels
    L = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [0, 2, 0]])
    assert len(merge_boxes(L)) == 2


def test_mass_properties_of_a_cube():
    vox = np.argwhere(np.ones((2, 2, 2), bool))
    mp = mass_properties(vox, voxel_mm=10.0, density_g_cm3=1.24)
    assert mp.mass_kg == pytest.approx(8 * 1.24e-3)
    assert np.allclose(mp.centroid, [1, 1, 1])
    a = 20.0  # mm, the cube's edge: I = m a^2 / 6 about any axis through the centre
    assert np.allclose(mp.inertia_kg_mm2, np.eye(3) * mp.mass_kg * a * a / 6)


def test_pads_cover_every_shared_face_once():
    g = samples.nested_cups_grid()
    pads = fit_pads(g, max_side=2)
    shared = sum(
        ((g[:-1] > 0) & (g[1:] > 0) & (g[:-1] != g[1:])).sum()
        for g in (g, g.transpose(1, 0, 2), g.transpose(2, 1, 0))
    )
    assert sum(p.area for p in pads) == shared
    assert all(p.owner < p.other for p in pads)
    assert all((p.hi - p.lo).max() <= 2 and p.lo[p.axis] == p.hi[p.axis] for p in pads)


def test_confined_pads_are_the_ones_the_geometry_clamps():
    """cups: {1, 2} is free along +x, so only the inner cup's face on the outer
    cup's back wall (normal x) can go slack; every other shared face is
    clamped between opposite faces. Slabs and blocks merely rest on each other."""
    g = samples.nested_cups_grid()
    pads = fit_pads(g, max_side=2)
    conf = confined(g, pads)
    slack = [p for p, c in zip(pads, conf) if not c]
    assert slack and all(p.axis == 0 and {p.owner, p.other} == {2, 3} for p in slack)
    assert sum(p.area for p in slack) == 16  # the 4 x 4 back of the inner cup
    for grid in (samples.slabs_grid(3), samples.blocks_grid()):
        assert not confined(grid, fit_pads(grid)).any()
    # a peg in a tube closed at -x: the 4 side walls clamp it, the back wall does not
    peg = np.ones((4, 3, 3), np.int32)
    peg[1:, 1, 1] = 2
    pp = fit_pads(peg)
    cp = confined(peg, pp)
    assert sum(p.area for p, c in zip(pp, cp) if c) == 12
    assert [p.axis for p, c in zip(pp, cp) if not c] == [0]


def test_fit_patches_hold_mu_times_pressure_times_area():
    p = SimParams(fit_pressure_kpa=20.0)
    m = build_form(samples.nested_cups(), 0, p)
    area = m.fit_summary()["confined_area_faces"]
    assert area == 116.0 and len(m.fit) == m.fit_summary()["confined_pads"]
    assert m.fit.limit_mn.sum() == pytest.approx(p.friction * pad_force_mn(area, 10.0, 20.0))
    assert m.fit.limit_mn.sum() == pytest.approx(
        0.25 * 20e3 * 116 * 1e-4 * 1e3
    )  # mu p A = 58 N, in mN
    # a tighter fit changes only the limits
    m2 = build_form(samples.nested_cups(), 0, p.but(fit_pressure_kpa=80.0))
    assert np.allclose(m2.fit.limit_mn, 4 * m.fit.limit_mn)
    assert np.array_equal(m2.fit.jacobian, m.fit.jacobian)
    # the deadbeat solve G = W A (A W A)^+ weights pads by their limits: a uniform scale leaves it unchanged
    for held in (None, 2):
        U, V = m.fit.factors(held)
        U2, V2 = m2.fit.factors(held)
        G, G2 = U @ V.T, U2 @ V2.T
        assert np.allclose(G2, G, atol=1e-9 * abs(G).max())
        assert abs(G).max() > 0
    # no fit without pressure or without friction
    assert build_form(samples.nested_cups(), 0, p.but(fit_pressure_kpa=0)).fit is None
    assert build_form(samples.nested_cups(), 0, p.but(friction=0)).fit is None


def test_overlap_fraction_follows_a_slide():
    """A 3-voxel peg (x = 1..3) in a tube open at +x: the tube's patches are 2
    faces (x 1..2) and 1 face (x = 3) long. When the peg slides out by half a
    voxel, the tube's face at x = 1 is half uncovered; sliding back in keeps
    the far patch covered and uncovers the near one instead."""
    g = np.ones((4, 3, 3), np.int32)
    g[1:, 1, 1] = 2
    m = build_form(from_label_grids([g], ["peg"], voxel_size_mm=10.0), 0, SimParams())
    f = m.fit
    assert (f.tangent[:, 0] == 0).all()  # x is every patch's first tangent axis
    long = f.side_vox[:, 0] == 2
    shift = np.zeros((len(f), 2))
    assert np.allclose(overlap_fraction(f, shift), 1.0)
    shift[:, 0] = -0.5  # the owner (the tube) moves -x relative to the peg: the peg slides out
    out = overlap_fraction(f, shift)
    assert np.allclose(out[long], 0.75) and np.allclose(out[~long], 1.0)
    shift[:, 0] = 0.5
    back = overlap_fraction(f, shift)
    assert np.allclose(back[long], 1.0) and np.allclose(back[~long], 0.5)
    shift[:, 0] = -5.0  # beyond the tracked window: nothing touches
    assert np.allclose(overlap_fraction(f, shift), 0.0)


def test_shake_offset_starts_and_stops_at_rest():
    hz, amp, T = 5.0, 10.0, 2.0
    assert shake_offset(0.0, hz, amp, T) == (0.0, 0.0) and shake_offset(T, hz, amp, T) == (0.0, 0.0)
    ts = np.linspace(0, T, 4001)
    s = np.array([shake_offset(t, hz, amp, T)[0] for t in ts])
    v = np.array([shake_offset(t, hz, amp, T)[1] for t in ts])
    assert abs(s).max() == pytest.approx(amp, rel=1e-3)
    assert abs(v[1]) < 1.0 and abs(v[-2]) < 1.0  # no jolt at either end
    assert np.allclose(np.gradient(s, ts)[5:-5], v[5:-5], atol=2.0)  # velocity is the derivative


def _poses(ids, R=None, t=None):
    R = np.eye(3) if R is None else R
    t = np.zeros(3) if t is None else t
    return {pid: (R.copy(), t.copy()) for pid in ids}


def test_verdict_names_the_group_that_moved():
    g = samples.nested_cups_grid()
    vox = {pid: np.argwhere(g == pid) for pid in (1, 2, 3)}
    R0 = Rotation.from_euler("xyz", [20, -35, 70], degrees=True).as_matrix()
    t0 = np.array([100.0, -40.0, 7.0])
    poses = _poses(vox, R0, t0)
    mot = relative_motion(vox, poses, 10.0)
    assert max(m["displacement_voxels"] for m in mot.values()) < 1e-9  # a rigid motion is no motion
    j = judge(mot, 0.25, 5.0)
    assert j["pass"] and j["moved"] == []
    # {1, 2} slides 0.7 voxel out of the cup along the form's +x
    for pid in (1, 2):
        poses[pid] = (R0, t0 + R0 @ np.array([7.0, 0, 0]))
    mot = relative_motion(vox, poses, 10.0)
    j = judge(mot, 0.25, 5.0)
    assert not j["pass"]
    assert [m["piece"] for m in j["moved"]] == [1, 2]  # the cup (136 voxels) is the rest
    assert j["moved"][0]["displacement_voxels"] == pytest.approx(0.7)
    assert mot[3]["displacement_voxels"] < 1e-9
    # a piece turned by 10 degrees about its centre fails on rotation
    poses = _poses(vox, R0, t0)
    Rz = Rotation.from_euler("z", 10, degrees=True).as_matrix()
    c = (vox[1].mean(0) + 0.5) * 10.0
    poses[1] = (R0 @ Rz, t0 + R0 @ (c - Rz @ c))
    j = judge(relative_motion(vox, poses, 10.0), 0.25, 5.0)
    assert [m["piece"] for m in j["moved"]] == [1]
    assert j["moved"][0]["rotation_deg"] == pytest.approx(10.0, abs=1e-6)
