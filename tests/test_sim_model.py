"""sim geometry, mass properties, face groups and the verdict: plain numpy (and one engine helper)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dissect.core import samples
from dissect.core.faces import face_groups
from dissect.sim.engine import _overlap
from dissect.sim.geometry import mass_properties, merge_boxes
from dissect.sim.model import build_form
from dissect.sim.scenarios import shake_offset
from dissect.sim.simparams import SimParams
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


def _shared(g):
    return sum(
        int(((h[:-1] > 0) & (h[1:] > 0) & (h[:-1] != h[1:])).sum())
        for h in (g, g.transpose(1, 0, 2), g.transpose(2, 1, 0))
    )


def test_face_groups_cover_every_shared_face_once():
    for g in (
        samples.nested_cups_grid(),
        samples.blocks_grid(),
        samples.compartment_box_grid(1, 1, 1),
    ):
        ids = sorted(set(np.unique(g).tolist()) - {0})
        fg = face_groups(g, ids)
        assert fg.faces.sum() == _shared(g) == len(fg.face_uv)
        for k in range(len(fg)):
            ax, pl = fg.axis[k], fg.plane[k]
            pts = fg.point[fg.point_start[k] : fg.point_start[k + 1]]
            assert (pts[:, ax] == pl).all() and 3 <= len(pts)  # hull corners on the plane
            uv = fg.face_uv[fg.face_start[k] : fg.face_start[k + 1]]
            t1, t2 = (ax + 1) % 3, (ax + 2) % 3
            cell = np.zeros((len(uv), 3), int)
            cell[:, ax], cell[:, t1], cell[:, t2] = pl - 1, uv[:, 0], uv[:, 1]
            hi = cell.copy()
            hi[:, ax] += 1
            # lo is on the -axis side of every face, hi on the +axis side
            assert (g[tuple(cell.T)] == ids[fg.lo[k]]).all()
            assert (g[tuple(hi.T)] == ids[fg.hi[k]]).all()


def test_clamped_groups_are_the_ones_the_geometry_clamps():
    """cups: {1, 2} is free along +x, so only the inner cup's face on the outer
    cup's back wall (normal x) can go slack; every other shared face is
    clamped between opposite faces. Slabs and blocks merely rest on each other."""
    g = samples.nested_cups_grid()
    fg = face_groups(g, [1, 2, 3])
    slack = ~fg.clamped
    assert slack.sum() == 1 and fg.axis[slack][0] == 0 and fg.faces[slack][0] == 16
    assert {fg.lo[slack][0], fg.hi[slack][0]} == {1, 2}  # body indices of pieces 2 and 3
    for grid in (samples.slabs_grid(3), samples.blocks_grid()):
        ids = sorted(set(np.unique(grid).tolist()) - {0})
        assert not face_groups(grid, ids).clamped.any()
    # a peg in a tube closed at -x: the 4 side walls clamp it, the back wall does not
    peg = np.ones((4, 3, 3), np.int32)
    peg[1:, 1, 1] = 2
    fp = face_groups(peg, [1, 2])
    assert fp.faces[fp.clamped].sum() == 12 and list(fp.axis[~fp.clamped]) == [0]


def test_fit_limits_are_mu_times_pressure_times_clamped_area():
    p = SimParams(fit_pressure_kpa=20.0)
    m = build_form(samples.nested_cups(), 0, p)
    area = m.fit_summary()["clamped_area_faces"]
    assert area == 116.0 and m.fit_summary()["clamped_groups"] == int(m.groups.clamped.sum())
    assert m.fit_limits_mn().sum() == pytest.approx(0.25 * 20e3 * 116 * 1e-4 * 1e3)  # 58 N in mN
    assert (m.fit_limits_mn()[~m.groups.clamped] == 0).all()
    m2 = build_form(samples.nested_cups(), 0, p.but(fit_pressure_kpa=80.0))
    assert np.allclose(m2.fit_limits_mn(), 4 * m.fit_limits_mn())
    assert not build_form(samples.nested_cups(), 0, p.but(fit_pressure_kpa=0)).fit_limits_mn().any()


def test_overlap_follows_a_slide():
    """A 3-voxel peg (x = 1..3) in a tube closed at -x: the fraction of a wall
    group's faces still facing the peg as it slides out along +x."""
    g = np.ones((4, 3, 3), np.int32)
    g[1:, 1, 1] = 2
    fg = face_groups(g, [1, 2])
    args = (fg.face_start, fg.face_uv, fg.win_origin, fg.win_shape, fg.win_start, fg.win)
    for k in np.flatnonzero(fg.clamped):
        ax = fg.axis[k]
        # the slide of hi against lo along x, in the group's tangential axes
        t = [(ax + 1) % 3, (ax + 2) % 3].index(0)
        sign = (
            1.0 if fg.hi[k] == 1 else -1.0
        )  # x slide of the peg relative to the tube, seen from lo
        s = np.zeros(2)
        assert _overlap(k, 0.0, 0.0, *args) == pytest.approx(1.0)
        s[t] = 0.5 * sign
        assert _overlap(k, s[0], s[1], *args) == pytest.approx(5 / 6)  # half a face of 3 gone
        s[t] = 5.0 * sign
        assert _overlap(k, s[0], s[1], *args) == pytest.approx(0.0)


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
