"""The steadiness tests' protocol and the static loads it puts on a form.

One declaration of what the tests do (the paper's protocol, section 7: shaken,
dropped 80 cm onto a blanket) and of the print's physics they assume (friction,
the snug fit, PLA): `dissect sim` runs it (its SimParams take these defaults),
and the designer judges its candidates by the static loads it implies
(`static_loads`, checked by dissect.core.statics). docs/sim.md has where each
value comes from.

The static counterpart of each dynamic test: the same support and its largest
load on every piece, in g (gravity is (0, 0, -1)):

* `shake-held-{x,y,z}{+,-}`: held by the largest piece; gravity plus the
  shake's peak acceleration (2 pi f)^2 A along +axis or -axis;
* `shake-table-{x,y,z}{+,-}`: standing on a table; gravity plus the table's
  peak, horizontally no more than mu g (beyond that the whole form slides on
  the table), vertically only downwards (faster than 1 g up the form flies);
* `drop-{x,y,z}{+,-}`: landing flat on that side onto the blanket; the load
  the blanket's deceleration plus gravity puts on the pieces over the landing
  (`blanket_history`, peaking at `blanket_peak_g` + 1 g), held when a piece
  whose hold is that capacity slides less than the verdict's tolerance
  (`tolerance_voxels`, as the simulation judges a drop) by Newmark's
  sliding-block estimate (`newmark_slide_mm`): the load's size is the
  smallest capacity that does (`drop_required_g`).

Units: g, mm, kg, s; +z up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# Light on purpose: SimParams takes its defaults from Protocol, and the command
# line reads SimParams for its options and help without numpy or scipy (they
# are imported inside the functions that compute loads).

G_MM_S2 = 9806.65
SIDES = ("+x", "-x", "+y", "-y", "+z", "-z")


@dataclass(frozen=True)
class Protocol:
    """The tests and the physics of the print (units in the names)."""

    # PLA-on-PLA static friction of FDM prints: 0.12-0.38 depending on how the
    # filament lines of the two faces cross (Santana, Lino Alves, Sabino Netto,
    # Proc. IMechE Part L, 2020, doi:10.1177/1464420720978997); the middle
    friction: float = 0.25
    fit_pressure_kpa: float = 30.0  # the snug fit on clamped faces (docs/sim.md)
    density_g_cm3: float = 1.24  # PLA
    shake_hz: float = 5.0
    shake_amplitude_mm: float = 10.0
    drop_height_m: float = 0.8
    # a folded blanket on a hard floor, per m^2 of footprint (docs/sim.md)
    blanket_stiffness_pa_per_m: float = 8.0e5
    blanket_damping_pa_s_per_m: float = 5.0e3  # while it is being squeezed
    blanket_thickness_mm: float = 25.0
    # a piece further than this from its place has come apart (the simulation's
    # verdict, and the slide a drop's static counterpart allows)
    tolerance_voxels: float = 0.25

    def material(self, voxel_mm: float):
        """The statics' Material (dissect.core.statics) at voxels of `voxel_mm`."""
        from .statics import Material

        return Material(self.friction, self.fit_pressure_kpa, self.density_g_cm3, voxel_mm)


def shake_peak_g(p: Protocol) -> float:
    """Peak acceleration of the shake (the fade-in and out only lower it), g."""
    return (2 * math.pi * p.shake_hz) ** 2 * p.shake_amplitude_mm / G_MM_S2


def table_sideways_g(p: Protocol) -> float:
    """The sideways load of the table's shake on a standing form, g: the shake's
    peak, but no more than the friction (beyond that the whole form slides on
    the table instead of loading its pieces further)."""
    return min(shake_peak_g(p), p.friction)


def footprint_mm2(labels, voxel_mm: float) -> float:
    """The mean face area of the form's bounding box: the area a blanket meets."""
    import numpy as np

    occ = np.argwhere(np.asarray(labels) > 0)
    ext = (occ.max(0) - occ.min(0) + 1) * voxel_mm
    return float((ext[0] * ext[1] + ext[1] * ext[2] + ext[0] * ext[2]) / 3)


def blanket_history(mass_kg: float, footprint: float, p: Protocol):
    """The load (g) on a rigid body of `mass_kg` over `footprint` mm^2 landing
    flat on the blanket from `drop_height_m`, every 10 us from the touch until
    the body stops or the blanket is squeezed through: the blanket's force
    over the body's weight (its deceleration plus gravity), from its
    spring-damper per m^2 of footprint. Returns (loads, step s). (Squeezed
    through, the hard floor's impact beneath is not a load a static check can
    hold; the dynamic test judges it.)"""
    import numpy as np

    area = footprint * 1e-6
    k = p.blanket_stiffness_pa_per_m * area  # N/m = mN/mm
    c = p.blanket_damping_pa_s_per_m * area  # N s/m = mN s/mm
    v = math.sqrt(2 * G_MM_S2 * p.drop_height_m * 1000.0)  # mm/s, downwards
    x, dt, out = 0.0, 1e-5, []
    while v > 0 and x < p.blanket_thickness_mm:
        f = k * x + c * v  # mN, upwards
        out.append(f / mass_kg / G_MM_S2)
        v -= (f / mass_kg - G_MM_S2) * dt
        x += v * dt
    return np.array(out), dt


def blanket_peak_g(mass_kg: float, footprint: float, p: Protocol) -> float:
    """Peak deceleration (g) of that landing (`blanket_history`; the load on
    the pieces peaks at this plus 1 g of gravity)."""
    loads, _ = blanket_history(mass_kg, footprint, p)
    return float(loads.max()) - 1.0 if len(loads) else 0.0


def newmark_slide_mm(loads, dt: float, capacity_g: float) -> float:
    """How far (mm) a block that holds `capacity_g` slides relative to the body
    under the load history `loads` (g, every `dt` s), by Newmark's rigid-plastic
    sliding block (Newmark 1965, Geotechnique 15(2)): while the load exceeds
    the capacity, or the block still moves, the excess accelerates it; after
    the history (the body at rest, 1 g) it stops at (capacity - 1) g."""
    v = d = 0.0
    for L in loads:
        a = (L - capacity_g) * G_MM_S2
        if v > 0 or a > 0:
            v = max(0.0, v + a * dt)
            d += v * dt
    if v > 0:
        d = d + v * v / (2 * (capacity_g - 1) * G_MM_S2) if capacity_g > 1 else math.inf
    return d


def drop_required_g(mass_kg: float, footprint: float, voxel_mm: float, p: Protocol) -> float:
    """The smallest capacity (g) along a flat landing's load with which a piece
    slides less than `tolerance_voxels` in that landing (bisection to 0.01 g;
    at most the load's peak, where nothing slides)."""
    loads, dt = blanket_history(mass_kg, footprint, p)
    if not len(loads):
        return 1.0
    tol = p.tolerance_voxels * voxel_mm
    lo, hi = 1.0, float(loads.max())
    if newmark_slide_mm(loads, dt, lo) <= tol:
        return lo
    while hi - lo > 0.01:
        mid = 0.5 * (lo + hi)
        if newmark_slide_mm(loads, dt, mid) <= tol:
            hi = mid
        else:
            lo = mid
    return hi


def form_mass_kg(labels, voxel_mm: float, p: Protocol) -> float:
    import numpy as np

    return float((np.asarray(labels) > 0).sum() * p.density_g_cm3 * voxel_mm**3 * 1e-6)


def static_loads(labels, voxel_mm: float, p: Protocol, tests=("shake", "drop")) -> list:
    """The static counterparts (dissect.core.statics.Load) of the test families
    `tests` (module docstring)."""
    import numpy as np

    from .statics import Load

    loads = []
    if "shake" in tests:
        a = shake_peak_g(p)
        for ax, name in enumerate("xyz"):
            for sign in (1, -1):
                v = np.array([0.0, 0.0, -1.0])
                v[ax] += sign * a
                loads.append(Load(f"shake-held-{name}{'+' if sign > 0 else '-'}", "hand", tuple(v)))
        h = table_sideways_g(p)
        for ax, name in enumerate("xyz"):
            for sign in (1, -1):
                v = np.array([0.0, 0.0, -1.0])
                v[ax] += sign * (h if ax < 2 else a)
                if v[2] >= 0:  # free flight: no load on the pieces
                    continue
                loads.append(
                    Load(f"shake-table-{name}{'+' if sign > 0 else '-'}", "table", tuple(v))
                )
    if "drop" in tests:
        need = drop_required_g(
            form_mass_kg(labels, voxel_mm, p), footprint_mm2(labels, voxel_mm), voxel_mm, p
        )
        for d, name in enumerate(SIDES):
            v = np.zeros(3)
            v[d // 2] = need if d % 2 == 0 else -need
            loads.append(Load(f"drop-{name[1]}{name[0]}", name, tuple(v)))
    return loads
