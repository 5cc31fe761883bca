"""The loads of the dynamic tests as static loads, for the static check.

Each dynamic test (sim/scenarios.py) has a static counterpart: the same
support and the largest load the test puts on the pieces, held still
(`dissect.core.statics` decides whether contact forces can balance it). Loads
are inertial accelerations of every piece in g, gravity (0, 0, -1) included:

* `shake-held-{x,y,z}{+,-}`: the largest piece held; gravity plus the
  shake's peak acceleration (2 pi f)^2 A (1.01 g at 5 Hz, 10 mm) along +axis
  or along -axis.
* `shake-table-{x,y,z}{+,-}`: the form on a floor below it; gravity plus the
  table's peak acceleration, horizontally no more than friction lets the
  table pass on (mu g: beyond that the whole form slides on the table), and
  vertically only downwards (when the table drops faster than 1 g the form
  is in free flight and nothing loads its pieces).
* `drop-{x,y,z}{+,-}`: the form landing on the blanket with the side facing
  that direction first: on a floor normal to it, gravity plus the blanket's
  peak deceleration along it (`blanket_peak_g`). The dynamic drops land in
  random orientations; the static check takes the six flat landings.

Units: g (9.80665 m/s^2), mm, kg, s.
"""

from __future__ import annotations

import numpy as np

from dissect.core.statics import Load, Material, check

from .model import FormModel
from .scenarios import footprint_mm2
from .simparams import SimParams

G_MM_S2 = 9806.65
AXES = "xyz"


def shake_peak_g(p: SimParams) -> float:
    """Peak acceleration of the shake (the fade-in and out only lower it), g."""
    return (2 * np.pi * p.shake_hz) ** 2 * p.shake_amplitude_mm / G_MM_S2


def blanket_peak_g(mass_kg: float, footprint_mm2_: float, p: SimParams) -> float:
    """Peak deceleration (g) of a rigid body of `mass_kg` over `footprint_mm2_`
    landing on the blanket from `drop_height_m`: the blanket's spring-damper
    per m^2 of footprint (docs/sim.md, "Floors and the table"), integrated
    until the body stops or the blanket is squeezed through (then the spring's
    force at full squeeze; the hard floor's impact beneath is not a load a
    static check can hold, the dynamic test judges it)."""
    area = footprint_mm2_ * 1e-6
    k = p.blanket_stiffness_pa_per_m * area  # N/m = mN/mm
    c = p.blanket_damping_pa_s_per_m * area  # N s/m = mN s/mm
    v = np.sqrt(2 * G_MM_S2 * p.drop_height_m * 1000.0)  # mm/s, downwards
    x = 0.0
    dt = 1e-5
    peak = 0.0
    while v > 0 and x < p.blanket_thickness_mm:
        f = k * x + c * v  # mN, upwards
        a = f / mass_kg - G_MM_S2
        peak = max(peak, f / mass_kg)
        v -= a * dt
        x += v * dt
    return peak / G_MM_S2


def static_loads(model: FormModel, tests) -> list[Load]:
    """The static counterparts of the test families `tests` ("shake", "drop")."""
    p = model.params
    loads = []
    if "shake" in tests:
        a = shake_peak_g(p)
        for ax, name in enumerate(AXES):
            for sign in (1, -1):
                v = np.array([0.0, 0.0, -1.0])
                v[ax] += sign * a
                loads.append(Load(f"shake-held-{name}{'+' if sign > 0 else '-'}", "hand", tuple(v)))
        h = min(a, p.friction)
        for ax, name in enumerate(AXES):
            for sign in (1, -1):
                v = np.array([0.0, 0.0, -1.0])
                v[ax] += sign * (h if ax < 2 else a)
                if v[2] >= 0:  # free flight: no load on the pieces
                    continue
                loads.append(
                    Load(f"shake-table-{name}{'+' if sign > 0 else '-'}", "table", tuple(v))
                )
    if "drop" in tests:
        peak = blanket_peak_g(model.total_mass, footprint_mm2(model), p) + 1.0
        for d, name in enumerate(("+x", "-x", "+y", "-y", "+z", "-z")):
            v = np.zeros(3)
            v[d // 2] = peak if d % 2 == 0 else -peak
            loads.append(Load(f"drop-{name[1]}{name[0]}", name, tuple(v)))
    return loads


def static_report(model: FormModel, tests) -> dict:
    """The static check of one form under the loads of `tests` (a dict for sim.json)."""
    p = model.params
    mat = Material(p.friction, p.fit_pressure_kpa, p.density_g_cm3, model.voxel_mm)
    loads = static_loads(model, tests)
    rep = check(model.labels, mat, loads, held=model.largest())
    for t, ld in zip(rep["tests"], loads):
        t["load_size_g"] = float(round(float(np.linalg.norm(ld.load_g)), 2))
    if "drop" in tests:
        rep["blanket_peak_g"] = float(
            round(blanket_peak_g(model.total_mass, footprint_mm2(model), p), 2)
        )
    rep["shake_peak_g"] = float(round(shake_peak_g(p), 3))
    return rep
