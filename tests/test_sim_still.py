"""Still means still: a form that nothing pushes keeps its shape in the simulator.

Held still by its largest piece, or standing on a still table, for 2 s: when
the static check (dissect.core.statics) finds contact forces that balance
gravity, no piece moves more than 0.05 voxel, and the pieces' kinetic plus
potential energy never rises (an energy audit: the engine puts in nothing).
When the static check finds none, the piece the fit cannot hold comes away.
On the 16-piece sofa-chair case of shared/research/sim-at-scale.md (which the
old patch network threw apart in 0.1 s) and on procedural assemblies of 25-27
pieces (dissect.core.samples).
"""

from pathlib import Path

import numpy as np
import pytest

from dissect.core import samples
from dissect.core.puzzle import load
from dissect.core.statics import Material, StaticCheck
from dissect.sim import scenarios
from dissect.sim.model import build_form
from dissect.sim.simparams import SimParams
from dissect.sim.verdict import relative_motion
from dissect.sim.world import World

pytestmark = pytest.mark.slow  # simulates whole forms

STILL = SimParams(shake_amplitude_mm=0.0, shake_seconds=2.0, settle_s=0.0)
STILL_VOXELS = 0.05
# energy may rise by no more than the form's weight lifted by this much (mm):
# the position pass pushes pieces out of each other by micrometres
ENERGY_MM = 1e-3


def _still(model, kind):
    """(largest displacement in voxels, largest energy rise in uJ) of a 2 s still test."""
    rise = [0.0]
    first = []
    step = World.step

    def audited(w):
        step(w)
        e = w.energy_uj()
        if not first:
            first.append(e)
        first[0] = min(first[0], e)
        rise[0] = max(rise[0], e - first[0])

    World.step = audited
    try:
        out = scenarios.run(model, scenarios.TestSpec(f"{kind}-x", kind, axis="x"))
    finally:
        World.step = step
    assert out.stopped_s >= 2.0 or out.reason == "broken"
    vox = {b.pid: b.voxels for b in model.bodies}
    mot = relative_motion(vox, out.poses, model.voxel_mm)
    return max(m["displacement_voxels"] for m in mot.values()), rise[0]


def _cases():
    sofa = load(Path(__file__).parent / "data" / "sofa_chair_16_seed0.json")
    out = [(sofa, 0), (sofa, 1)]
    for name, fn in samples.LARGE_ASSEMBLIES.items():
        out.append((samples.make_puzzle(fn(), name=name, voxel_size_mm=8.0), 0))
    return out


@pytest.mark.parametrize("case", range(7))
def test_a_form_in_equilibrium_keeps_still(case):
    puz, k = _cases()[case]
    form = puz.forms[k]
    model = build_form(puz, k, STILL)
    sc = StaticCheck(form.labels, Material(voxel_mm=model.voxel_mm))
    weight_uj_per_mm = model.total_mass * 9806.65
    for kind, support in (("shake-held", "hand"), ("shake-table", "table")):
        holds = sc.capacity(support, (0, 0, -1)) >= 1.0
        moved, rise = _still(model, kind)
        if holds:
            assert moved <= STILL_VOXELS, (form.name, kind, moved)
            assert rise <= ENERGY_MM * weight_uj_per_mm, (form.name, kind, rise)
        else:  # nothing holds some piece against gravity: it comes away (fails the verdict)
            assert moved > STILL.tol_voxels, (form.name, kind, moved)


def test_the_cases_cover_both_outcomes():
    """The shared case's sofa stands and hangs still; its chair falls apart
    on the table and in the hand (pieces that can drop along -z with no
    clamped face parallel to z: the static check gives 0 g on the table and
    0.67 g in the hand); the bar stack, the wall and the column cube stand
    but cannot hang from one piece; the caged blocks and the compartment box
    do both."""
    held, table = {}, {}
    for puz, k in _cases():
        f = puz.forms[k]
        sc = StaticCheck(f.labels, Material(voxel_mm=puz.voxel_size_mm))
        held[f.name] = sc.capacity("hand", (0, 0, -1)) >= 1
        table[f.name] = sc.capacity("table", (0, 0, -1)) >= 1
    assert held == {
        "sofa": True,
        "chair": False,
        "compartments": True,
        "bar-stack": False,
        "brick-wall": False,
        "caged-blocks": True,
        "column-cube": False,
    }
    assert table == {n: n != "chair" for n in held}


def test_the_procedural_assemblies_have_the_promised_sizes():
    sizes = {
        n: len(set(np.unique(fn()).tolist()) - {0}) for n, fn in samples.LARGE_ASSEMBLIES.items()
    }
    assert all(20 <= s <= 30 for s in sizes.values()), sizes
