"""The snug fit as a push (dissect.core.fitcal) and the printer profile's measured
fit pressure (fab.profiles): plain numbers, no fabrication."""

import math

import numpy as np
import pytest

from dissect.core import fitcal
from dissect.core.errors import InputError
from dissect.core.hold import clamped_faces, weakest_sets
from dissect.fab import profiles


@pytest.mark.parametrize("p, area, mu", [(30.0, 400.0, 0.25), (1.5, 12.0, 0.1), (999.0, 2e4, 1.3)])
def test_push_and_fit_pressure_are_inverse(p, area, mu):
    push = fitcal.push_from_fit_pressure(p, area, mu)
    assert push == pytest.approx(mu * p * area / 1000, rel=1e-12)  # kPa mm^2 = mN
    assert fitcal.fit_pressure_from_push(push, area, mu) == pytest.approx(p, rel=1e-12)
    assert fitcal.fit_pressure_from_push(push, area, friction=mu) == pytest.approx(p, rel=1e-12)


def test_known_values():
    # 3 N on 400 mm^2 at mu 0.25: 3 / (0.25 * 400) N/mm^2 = 0.03 MPa = 30 kPa
    assert fitcal.fit_pressure_from_push(3.0, 400.0) == pytest.approx(30.0)
    assert fitcal.push_from_fit_pressure(30.0, 400.0) == pytest.approx(3.0)
    assert fitcal.push_n_from_grams(306.0) == pytest.approx(3.0, abs=0.002)
    assert fitcal.push_n_from_grams(1000) == pytest.approx(9.80665)


@pytest.mark.parametrize("bad", [0, 0.0, -1.0, math.nan, math.inf, -math.inf, True, "3", None])
@pytest.mark.parametrize(
    "call, name",
    [
        (lambda v: fitcal.fit_pressure_from_push(v, 400.0), "push_n"),
        (lambda v: fitcal.fit_pressure_from_push(3.0, v), "clamped_area_mm2"),
        (lambda v: fitcal.fit_pressure_from_push(3.0, 400.0, v), "friction"),
        (lambda v: fitcal.push_from_fit_pressure(v, 400.0), "fit_pressure_kpa"),
        (lambda v: fitcal.push_from_fit_pressure(30.0, v), "clamped_area_mm2"),
        (lambda v: fitcal.push_from_fit_pressure(30.0, 400.0, v), "friction"),
        (lambda v: fitcal.fit_pressure_from_peg_push(v), "push_n"),
        (lambda v: fitcal.push_n_from_grams(v), "grams"),
    ],
)
def test_bad_numbers_name_the_parameter(call, name, bad):
    with pytest.raises(InputError) as exc:
        call(bad)
    msg = str(exc.value)
    assert f"`{name}`" in msg and "\n" not in msg and "--" not in msg


def test_numpy_numbers_are_numbers():
    assert fitcal.fit_pressure_from_push(np.float64(3.0), np.int64(400)) == pytest.approx(30.0)


def test_peg_area_is_the_sims_clamped_area():
    """The calibration peg, counted the way the sim counts a fit (dissect.core.hold,
    which sim.model and dissect.core.statics use): 16 clamped voxel faces of 5 mm."""
    labels = fitcal.calibration_labels()
    assert labels.shape == (6, 6, 7) and set(np.unique(labels)) == {0, 1, 2}
    clamped = clamped_faces(labels)
    assert clamped == {(0, 1, 2): 8, (1, 1, 2): 8}  # the slot's four walls, none across z
    weak = weakest_sets(labels)  # the holder (the largest piece) is held, as in the sim
    assert [(w.direction, w.pieces, w.clamped_faces) for w in weak] == [
        ("+z", (2,), 16),
        ("-z", (2,), 16),
    ]
    area = 16 * fitcal.CAL_VOXEL_MM**2
    assert fitcal.calibration_peg_area_mm2() == area == 400.0
    peg = fitcal.calibration_peg()
    assert peg["section_mm"] == [10.0, 10.0] and peg["slot_length_mm"] == 10.0
    assert peg["clamped_area_mm2"] == 4 * peg["section_mm"][0] * peg["slot_length_mm"]
    assert peg["length_mm"] - peg["slot_length_mm"] < peg["chamber_mm"][2]  # room to slide
    # a few newtons at the sim's default: a kitchen scale reads it
    assert peg["push_n_at_default"] == pytest.approx(3.0)
    assert fitcal.fit_pressure_from_peg_push(3.0) == pytest.approx(30.0)
    assert fitcal.fit_pressure_from_peg_push(3.0, friction=0.5) == pytest.approx(15.0)


def test_defaults_are_the_sims():
    from dissect.sim.simparams import DEFAULT_FRICTION, SimParams

    assert fitcal.FRICTION == DEFAULT_FRICTION
    assert fitcal.FIT_PRESSURE_KPA == SimParams().fit_pressure_kpa


# ------------------------------------------------------ the printer profile's key


def _profile(tmp_path, extra: str):
    p = tmp_path / "mine.toml"
    p.write_text(
        (profiles.PRINTERS_DIR / "prusa-mk4.toml")
        .read_text()
        .replace("default_clearance_mm = 0.2", f"default_clearance_mm = 0.2\n{extra}")
    )
    return str(p)


def test_profile_fit_pressure_absent_is_none(tmp_path):
    assert all(p.fit_pressure_kpa is None for p in profiles.load_all())
    assert profiles.load(_profile(tmp_path, "fit_pressure_kpa = 42.5")).fit_pressure_kpa == 42.5
    assert profiles.load(_profile(tmp_path, "fit_pressure_kpa = 0")).fit_pressure_kpa == 0.0
    assert profiles.load(_profile(tmp_path, "fit_pressure_kpa = 12")).fit_pressure_kpa == 12.0


@pytest.mark.parametrize(
    "value, message",
    [
        ('"30"', "fit_pressure_kpa must be a number"),
        ("true", "fit_pressure_kpa must be a number"),
        ("-1", "fit_pressure_kpa must be >= 0"),
        ("2000", "fit_pressure_kpa must be <= 1000"),
        ("nan", "fit_pressure_kpa must be a finite number"),
        ("inf", "fit_pressure_kpa must be a finite number"),
    ],
)
def test_profile_fit_pressure_is_checked(tmp_path, value, message):
    path = _profile(tmp_path, f"fit_pressure_kpa = {value}")
    with pytest.raises(InputError, match=message) as exc:
        profiles.load(path)
    assert "mine.toml" in str(exc.value)
