"""The tests of a planar (2D) puzzle: it lies on a table that is shaken in the plane
and tilted (shared/puzzle-format.md, "Planar (2D) puzzles"; dissect.core.planar).

A planar form is one voxel thick and lies flat on the table (+z up, as designed).
- shake (family "shake"): the table moves along x, then along y, with the protocol's
  sinusoid (sim/scenarios.py's shake-table test, the same code);
- tilt (family "drop": nothing is dropped; a tile on a table is tipped instead):
  the table tilts by TILT_DEG with its downhill side along +x, -x, +y or -y, ramped
  up over TILT_RAMP_S (smoothstep), held TILT_HOLD_S, ramped back, then left to
  settle. A tilted table is a level one with gravity turned: the engine's gravity
  (along -z, not changed) becomes g cos(theta), and every free piece gets the
  force m g sin(theta) downhill (World.apply_force) each step, which is the same
  physics in the table's frame.

Beyond the friction angle (atan(mu), 14 deg at mu = 0.25) the whole form slides
downhill; the verdict is, as in every test, the pieces' motion relative to each
other (sim/verdict.py), so a form that slides as one is steady.

Static counterparts (dissect.core.statics, support "table"): the shake-table loads
along x and y (dissect.core.protocol), and per tilt the load (min(sin t, mu cos t)
downhill, -cos t): when the form slides as a whole the table passes on at most
its friction, as the shake loads assume.
Units: mm, kg, s; mN for forces.
"""

from __future__ import annotations

import numpy as np

from dissect.core.planar import TILT_DEG
from dissect.core.protocol import static_loads
from dissect.core.statics import Load, check

from .loads import protocol
from .model import FormModel
from .scenarios import PRE_S, Outcome, TestSpec, _Run, corners, placement, step_loop
from .world import G_MM_S2, World

TILT_RAMP_S = 0.5
TILT_HOLD_S = 1.0
DOWNHILL = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}


def test_specs(tests) -> list[TestSpec]:
    """The planar tests of the families `tests` ("shake", "drop": the tilts)."""
    specs = []
    if "shake" in tests:
        specs += [TestSpec(f"shake-table-{a}", "shake-table", axis=a) for a in "xy"]
    if "drop" in tests:
        specs += [TestSpec(f"tilt-{d}", "tilt-table", axis=d) for d in DOWNHILL]
    return specs


def tilt_angle(t: float) -> float:
    """The table's tilt (radians) at time t: smoothstep up, hold, smoothstep down."""
    top = np.radians(TILT_DEG)
    if t <= 0:
        return 0.0
    if t < TILT_RAMP_S:
        u = t / TILT_RAMP_S
    elif t < TILT_RAMP_S + TILT_HOLD_S:
        u = 1.0
    elif t < 2 * TILT_RAMP_S + TILT_HOLD_S:
        u = (2 * TILT_RAMP_S + TILT_HOLD_S - t) / TILT_RAMP_S
    else:
        return 0.0
    return float(top * u * u * (3 - 2 * u))


def run_tilt(
    model: FormModel, spec: TestSpec, dt: float | None = None, record: bool = False
) -> Outcome:
    p = model.params
    R = np.eye(3)
    down = np.array([*DOWNHILL[spec.axis], 0.0])
    with World(model, dt) as w:
        size = 4 * float(np.ptp(corners(model)[:, :2], axis=0).max()) * model.voxel_mm
        bid = w.add_table(size, 0.0)
        w.add_pieces(R, placement(model, R, 0.0))
        home, _ = w.body_pose(bid)
        orn = w.quat(bid)
        mass = {b.pid: b.mass.mass_kg for b in model.bodies}
        run = _Run(w, model, record)
        end = PRE_S + 2 * TILT_RAMP_S + TILT_HOLD_S
        n = int(round((end + p.settle_s) / w.dt))

        def extra():  # the table, for pictures
            return w.body_pose(bid)

        def drive(i):
            th = tilt_angle(i * w.dt - PRE_S)
            w.gravity = G_MM_S2 * np.cos(th)
            if th > 0:
                for pid, m in mass.items():
                    w.apply_force(pid, m * G_MM_S2 * np.sin(th) * down)
            w.drive(home, np.zeros(3), orn)

        return step_loop(w, run, n, quiet_from=end, drive=drive, extra=extra)


def planar_loads(labels, voxel_mm: float, pr) -> list[Load]:
    """The static loads of the planar tests (module docstring)."""
    loads = [
        ld
        for ld in static_loads(labels, voxel_mm, pr, ("shake",))
        if ld.support == "table" and ld.name[len("shake-table-")] in "xy"
    ]
    th = np.radians(TILT_DEG)
    s = min(np.sin(th), pr.friction * np.cos(th))
    for d, (dx, dy) in DOWNHILL.items():
        loads.append(Load(f"tilt-{d}", "table", (s * dx, s * dy, -float(np.cos(th)))))
    return loads


def static_report(model: FormModel, tests) -> dict:
    """The static check of a planar form under the loads of its tests."""
    pr = protocol(model.params)
    loads = [
        ld
        for ld in planar_loads(model.labels, model.voxel_mm, pr)
        if ("shake" in tests and ld.name.startswith("shake"))
        or ("drop" in tests and ld.name.startswith("tilt"))
    ]
    rep = check(model.labels, pr.material(model.voxel_mm), loads, held=model.largest())
    for t, ld in zip(rep["tests"], loads):
        t["load_size_g"] = float(round(float(np.linalg.norm(ld.load_g)), 2))
    rep["tilt_deg"] = TILT_DEG
    return rep
