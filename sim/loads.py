"""The loads of the dynamic tests as static loads, for the static check.

Each dynamic test (sim/scenarios.py) has a static counterpart: the same
support and the largest load the test puts on the pieces, held still
(`dissect.core.statics` decides whether contact forces can balance it). The
loads are declared once, in `dissect.core.protocol` (the designer judges its
candidates by the same); this module feeds it the SimParams of a run.
"""

from __future__ import annotations

import numpy as np

from dissect.core.protocol import (
    Protocol,
    blanket_peak_g,
    footprint_mm2,
    form_mass_kg,
)
from dissect.core.protocol import shake_peak_g as _shake_peak_g
from dissect.core.protocol import static_loads as _static_loads
from dissect.core.statics import check

from .model import FormModel
from .simparams import SimParams


def protocol(p: SimParams) -> Protocol:
    """The protocol a SimParams runs."""
    return Protocol(
        friction=p.friction,
        fit_pressure_kpa=p.fit_pressure_kpa,
        density_g_cm3=p.density_g_cm3,
        shake_hz=p.shake_hz,
        shake_amplitude_mm=p.shake_amplitude_mm,
        drop_height_m=p.drop_height_m,
        blanket_stiffness_pa_per_m=p.blanket_stiffness_pa_per_m,
        blanket_damping_pa_s_per_m=p.blanket_damping_pa_s_per_m,
        blanket_thickness_mm=p.blanket_thickness_mm,
        tolerance_voxels=p.tol_voxels,
    )


def static_report(model: FormModel, tests) -> dict:
    """The static check of one form under the loads of `tests` (a dict for sim.json)."""
    pr = protocol(model.params)
    loads = _static_loads(model.labels, model.voxel_mm, pr, tests)
    rep = check(model.labels, pr.material(model.voxel_mm), loads, held=model.largest())
    for t, ld in zip(rep["tests"], loads):
        t["load_size_g"] = float(round(float(np.linalg.norm(ld.load_g)), 2))
    if "drop" in tests:
        mass = form_mass_kg(model.labels, model.voxel_mm, pr)
        area = footprint_mm2(model.labels, model.voxel_mm)
        rep["blanket_peak_g"] = float(round(blanket_peak_g(mass, area, pr), 2))
        # every flat landing asks the same (static_loads computed it once)
        need = next(np.linalg.norm(ld.load_g) for ld in loads if ld.name.startswith("drop-"))
        rep["drop_required_g"] = float(round(float(need), 2))
    rep["shake_peak_g"] = float(round(_shake_peak_g(pr), 3))
    return rep
