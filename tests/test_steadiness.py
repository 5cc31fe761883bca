"""The planned design's steadiness: the static check as a number (design.steadiness),
the improvement steps that climb it, and post-processing that keeps steady forms steady."""

import numpy as np

from dissect.core import samples
from dissect.core.protocol import Protocol, blanket_peak_g, static_loads
from dissect.solver.design import steadiness
from dissect.solver.design.state import State


class _State:
    """Just what steadiness reads of a design state: the label grids."""

    def __init__(self, *grids):
        self.lab = [np.asarray(g) for g in grids]


def test_the_judgement_is_zero_for_steady_forms_and_counts_the_failing_loads():
    p = Protocol()
    cups = samples.nested_cups_grid()
    j = steadiness.judge(_State(cups, cups), 10.0, p)
    assert j.deficit == 0 and j.failing == (0, 0)
    assert abs(j.weakest_g[0] - 61.7) < 0.1  # the inner pair, as in docs/sim.md
    slabs = samples.slabs_grid(3)
    j2 = steadiness.judge(_State(cups, slabs), 10.0, p)
    n = len(static_loads(slabs, 10.0, p))
    assert j2.failing[0] == 0 and 0 < j2.failing[1] <= n and j2.deficit > 0
    assert j2.keeps(j) is False and j.keeps(j2) is True  # cups stay steady; slabs may not
    assert j2.to_dict()["failing_loads"] == list(j2.failing)


def test_weak_pieces_name_the_group_held_worst():
    p = Protocol()
    cups = samples.nested_cups_grid()
    # in the hand the inner pair {1, 2} slides out along +x held by its fit
    assert sorted(steadiness.weak_pieces(cups, 10.0, p)) == [1, 2]
    # three slabs: nothing clamps them, and the top one slides off first
    assert 3 in steadiness.weak_pieces(samples.slabs_grid(3), 10.0, p)


def test_the_protocol_is_the_sims():
    from dissect.sim.loads import protocol
    from dissect.sim.model import SimParams

    assert protocol(SimParams()) == Protocol()
    # a solid 5x5x5 block of 8 mm voxels: 79 g over 1600 mm^2 decelerates at up to ~42 g
    assert 39 < blanket_peak_g(0.0794, 1600.0, Protocol()) < 47


def test_newmark_slide_of_a_step_overload_is_the_closed_form():
    """A block holding c g under a load of L g for T s slides 1/2 (L - c) g T^2
    while overloaded and then, at rest under 1 g, stops over v^2 / (2 (c - 1) g)."""
    from dissect.core.protocol import G_MM_S2, newmark_slide_mm

    dt, T, L, c = 1e-5, 0.004, 50.0, 40.0
    loads = np.full(int(round(T / dt)), L)
    v = (L - c) * G_MM_S2 * T
    want = 0.5 * (L - c) * G_MM_S2 * T**2 + v * v / (2 * (c - 1) * G_MM_S2)
    assert abs(newmark_slide_mm(loads, dt, c) / want - 1) < 0.01
    assert newmark_slide_mm(loads, dt, L) == 0.0  # holding the peak, nothing slides
    assert newmark_slide_mm(loads, dt, 0.5) == float("inf")  # not even its weight


def test_a_drop_asks_for_the_capacity_whose_slide_is_the_tolerance():
    """The flat landings' static load: below the blanket's peak (a few milliseconds
    of overload move a piece less than the tolerance), and a piece holding it
    slides the tolerance within 1 %."""
    from dissect.core.protocol import (
        blanket_history,
        drop_required_g,
        footprint_mm2,
        form_mass_kg,
        newmark_slide_mm,
    )

    p = Protocol()
    block, vox = np.ones((5, 5, 5), int), 8.0
    m, area = form_mass_kg(block, vox, p), footprint_mm2(block, vox)
    need = drop_required_g(m, area, vox, p)
    peak = blanket_peak_g(m, area, p) + 1.0
    assert 0.7 * peak < need < peak
    loads, dt = blanket_history(m, area, p)
    tol = p.tolerance_voxels * vox
    assert newmark_slide_mm(loads, dt, need) <= tol < newmark_slide_mm(loads, dt, need - 0.05)
    loads_g = [ld.load_g for ld in static_loads(block, vox, p, ("drop",))]
    assert sorted(round(float(np.abs(v).max()), 6) for v in loads_g) == [round(need, 6)] * 6


def test_postprocess_keeps_what_keep_refuses():
    """Post-processing adds deleted boundary voxels back only where `keep` agrees."""
    from dissect.core.grid import boundary
    from dissect.solver.design.params import Params
    from dissect.solver.design.planned import Steadiness, design
    from dissect.solver.design.postprocess import postprocess
    from dissect.solver.design.state import DELETED, make_inputs

    a = np.ones((4, 3, 3), bool)
    b = np.ones((3, 4, 3), bool)
    inp = make_inputs(a, b, boundary(a).astype(float), boundary(b).astype(float), 4)
    params = Params.default(pieces=4, seed=0, time_limit_s=60)
    state, report = design(inp, params, voxel_mm=10.0)
    row = report["attempts"][-1]
    assert "first" in row["steadiness"] and "final" in row["steadiness"]
    assert row["steadiness"]["final"]["deficit"] <= row["steadiness"]["first"]["deficit"]
    holes = sum(int((state.lab[k] == DELETED).sum()) for k in (0, 1))
    rng = np.random.default_rng(0)
    size = (params.tree.size_min_m, params.tree.size_max_m)
    none, st = postprocess(state.copy(), inp, params.post, rng, size_m=size, keep=lambda s: False)
    assert st.added_back == 0
    assert sum(int((none.lab[k] == DELETED).sum()) for k in (0, 1)) == holes
    assert Steadiness is not None and isinstance(state, State)


def test_the_bounds_never_fall_below_the_static_check():
    """The weakest fits bound the static check's capacity from above where they
    apply, so a candidate they rule out is one the check would rule out too."""
    from dissect.core.statics import StaticCheck

    p = Protocol()
    rng = np.random.default_rng(1)
    grids = [samples.nested_cups_grid(), samples.compartment_box_grid(1, 1, 1)]
    grids += [rng.integers(1, 5, size=(4, 4, 3)).astype(np.int32) for _ in range(4)]
    for g in grids:
        loads = static_loads(g, 10.0, p)
        sc = StaticCheck(g, p.material(10.0))
        for ld, b in zip(loads, steadiness.upper_bounds(g, 10.0, p, loads)):
            assert sc.holds(ld)[1] <= b * (1 + 1e-6) + 1e-6, (ld.name, b)
