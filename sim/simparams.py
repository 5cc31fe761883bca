"""The simulator's parameters: `SimParams`, every physical and numerical
parameter with its unit, default and (for those a user sets) range.

docs/sim.md says where each default comes from. Plain data and the standard
library (the command line reads the declarations for its options and their
help without loading the simulator).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from dissect.core.protocol import Protocol
from dissect.core.specs import FIT_PRESSURE_KPA, check, param

# The tests' protocol and the print's physics are declared once, in
# dissect.core.protocol (friction: the middle of the 0.12-0.38 measured for
# FDM-printed PLA, docs/sim.md); SimParams takes its defaults from there.
_P = Protocol()
DEFAULT_FRICTION = _P.friction
PLA_DENSITY_G_CM3 = _P.density_g_cm3
TEST_FAMILIES = ("shake", "drop")  # what `simulate` tests: shaking, dropping
CHECKS = ("dynamic", "static")  # the engine's tests, the static equilibrium check


@dataclass(frozen=True)
class SimParams:
    """Physical and numerical parameters (units in the names). The ranges of
    those a user sets are declared with them and checked when the parameters
    are made (dissect.core.specs); the command line reads them too."""

    # Coulomb coefficient of every contact pair
    friction: float = param(DEFAULT_FRICTION, lo=0, hi=2)
    density_g_cm3: float = param(PLA_DENSITY_G_CM3, lo=0, hi=25, lo_open=True, unit="g/cm3")
    restitution: float = 0.2  # of a piece landing on the hard floor or the table
    # snug-fit contact pressure on clamped faces (docs/sim.md)
    fit_pressure_kpa: float = param(_P.fit_pressure_kpa, spec=FIT_PRESSURE_KPA)
    # The fit's friction lets go when a group of faces opens along its normal
    # (voxels) or the two pieces turn against each other (degrees): from the
    # first value on it holds less, from the second on not at all.
    fit_release_vox: tuple = (0.05, 0.15)
    fit_release_deg: tuple = (5.0, 10.0)
    time_step_s: float = param(1.0 / 1000.0, lo=0, hi=0.002, lo_open=True, unit="s")
    solver_iterations: int = 60  # sweeps per step at most (warm-started; most steps need few)
    position_iterations: int = 10  # sweeps of the penetration pass
    # shake
    shake_hz: float = param(_P.shake_hz, lo=0, hi=50, lo_open=True, unit="Hz")
    shake_amplitude_mm: float = param(_P.shake_amplitude_mm, lo=0, hi=200, unit="mm")
    shake_seconds: float = param(2.0, lo=0, hi=60, lo_open=True, unit="s")  # per axis
    settle_s: float = 0.4  # at most, after the shaking, before the verdict
    # drop
    drop_height_m: float = param(_P.drop_height_m, lo=0, hi=10, lo_open=True, unit="m")
    drops: int = param(8, lo=1, hi=200)  # orientations, each dropped onto both floors
    drop_settle_s: float = 0.8  # at most, after the impact
    # soft floor: a folded blanket on a hard floor, per m^2 of footprint. A
    # solid puzzle of 52-75 kg/m^2 of footprint from 80 cm: peak 43-34 g,
    # stopped within 19.5-25 mm, no bounce (docs/sim.md, "Floors and the table")
    blanket_stiffness_pa_per_m: float = _P.blanket_stiffness_pa_per_m
    blanket_damping_pa_s_per_m: float = _P.blanket_damping_pa_s_per_m  # while it is squeezed
    blanket_rebound_damping_pa_s_per_m: float = (
        3.0e4  # while it springs back: a blanket hardly bounces
    )
    blanket_thickness_mm: float = _P.blanket_thickness_mm
    blanket_sheet_mass_ratio: float = (
        0.01  # the blanket's top layer that moves with the object, x its mass
    )
    # verdict and early stops
    tol_voxels: float = param(_P.tolerance_voxels, lo=0, lo_open=True, unit="voxels")
    tol_degrees: float = param(5.0, lo=0, lo_open=True, unit="deg")
    rest_speed_mm_s: float = 20.0  # slower than this (and the verdict steady for 0.1 s): at rest
    broken_voxels: float = 2.0  # a piece this far off: the test has failed, stop

    def __post_init__(self):
        check(self)

    def but(self, **kw) -> SimParams:
        """A copy with the fields in `kw` changed (checked again)."""
        return replace(self, **kw)
