"""Glide model: physics sanity, wind triangle, bad input, and agreement with the reference tables."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aclm_planner.glide.model import GlideModel, GlideModelError, Wind, WindOutOfRange
from aclm_planner.glide.reference import (
    STRAIGHT_TABLE_FILES,
    TURN_TABLE_FILE,
    ReferenceGlideTables,
    read_straight_table,
    read_turn_table,
)
from aclm_planner.units import KT_TO_MS

BENCH_WIND = Wind(7.0, 290.0)


@pytest.fixture(scope="module")
def glide() -> GlideModel:
    return GlideModel("c182_paper", BENCH_WIND)


def test_glide__zero_wind_best_glide_is_polar_optimum():
    calm = GlideModel("c182_paper", Wind(0.0, 0.0))
    # (L/D)max = 13.96 -> 4.096 deg; 80 kt at sea level sits 2.7 kt above the optimum speed.
    assert calm.gamma_bg_deg(123.0) == pytest.approx(4.10, abs=0.01)
    assert np.ptp(calm.gamma_bg_deg(np.arange(0, 360, 7.0))) < 1e-9
    assert calm.gamma_bg_deg(0) < calm.gamma_ref_deg(0) < calm.gamma_fe_deg(0)


def test_glide__headwind_steepens_tailwind_flattens(glide):
    head, tail, cross = glide.gamma_bg_deg([290.0, 110.0, 20.0])
    calm = GlideModel("c182_paper", Wind(0.0, 0.0)).gamma_bg_deg(0.0)
    assert head > calm > tail
    assert cross > calm  # crabbing into a crosswind lowers the ground speed


def test_glide__vectorised_matches_scalar(glide):
    courses = np.array([0.0, 45.5, 359.9, -10.0, 725.0])
    vec = glide.gamma_ref_deg(courses)
    assert vec.shape == courses.shape
    assert all(math.isclose(v, glide.gamma_ref_deg(float(c))) for v, c in zip(vec, courses))
    assert isinstance(glide.gamma_ref_deg(10.0), float)


def test_glide__table_interpolation_matches_direct_formula(glide):
    # A course between grid nodes: compare with the closed-form wind triangle.
    course, v = 123.4, glide.v_bg_kt
    ga = math.radians(glide.gamma_air_bg_deg)
    v_g = glide.ground_speed_kt(course, v * math.cos(ga))
    assert glide.gamma_bg_deg(course) == pytest.approx(math.degrees(math.atan(v * math.sin(ga) / v_g)), abs=1e-4)


def test_ground_speed_kt__wind_triangle(glide):
    assert glide.ground_speed_kt(290.0, 90.0) == pytest.approx(83.0)
    assert glide.ground_speed_kt(110.0, 90.0) == pytest.approx(97.0)
    assert glide.ground_speed_kt(20.0, 90.0) == pytest.approx(math.sqrt(90 ** 2 - 7 ** 2))
    assert glide.crab_angle_deg(20.0, 90.0) == pytest.approx(-math.degrees(math.asin(7 / 90)))
    assert glide.ground_speed_kt([290.0, 110.0], 90.0).shape == (2,)


def test_gamma_turn_deg__zero_length_and_full_circle(glide):
    assert glide.gamma_turn_deg(30.0, 0.0) == pytest.approx(glide.gamma_turn_deg(30.0, 1e-4), abs=1e-4)
    full_right, full_left = glide.gamma_turn_deg(30.0, 360.0), glide.gamma_turn_deg(200.0, -360.0)
    assert full_right == pytest.approx(full_left, abs=1e-9)  # same circle, any start, either way
    assert glide.gamma_turn_deg([0.0, 90.0], [30.0, -45.0]).shape == (2,)
    calm = GlideModel("c182_paper", Wind(0.0, 0.0))
    assert calm.gamma_turn_deg(0.0, 90.0) > calm.gamma_ref_deg(0.0)  # banking costs altitude
    assert calm.gamma_turn_deg(0.0, 90.0) == pytest.approx(4.378, abs=0.005)  # table zero-wind +-15 value


@pytest.mark.parametrize("airframe, wind_kt", [("c182_paper", 40.0), ("c182_paper", 70.0), ("c182_jsbsim", 40.0)])
def test_glide__polar_plans_beyond_the_tables_15_55_kt(airframe, wind_kt):
    glide = GlideModel(airframe, Wind(wind_kt, 270.0))
    into, downwind = glide.ground_speed_kt(270.0, glide.v_bg_kt), glide.ground_speed_kt(90.0, glide.v_bg_kt)
    assert 0.0 < into < downwind and glide.gamma_bg_deg(270.0) > glide.gamma_bg_deg(90.0) > 0.0


@pytest.mark.parametrize("airframe, binding", [("c182_paper", "ground speed"), ("c182_jsbsim", "bank limit")])
def test_glide__wind_at_the_polar_limit_raises_and_names_it(airframe, binding):
    from aclm_planner.glide.aircraft import load_airframe
    from aclm_planner.glide.model import polar_wind_limit_kt

    limit, why = polar_wind_limit_kt(load_airframe(airframe))
    assert binding in why and 40.0 < limit < 80.0
    GlideModel(airframe, Wind(limit - 0.5, 0.0))
    with pytest.raises(WindOutOfRange, match="polar model's limit"):
        GlideModel(airframe, Wind(limit, 0.0))


def test_glide__airframe_stated_wind_limit_is_a_hard_stop():
    from dataclasses import replace

    from aclm_planner.glide.aircraft import load_airframe

    af = replace(load_airframe("c182_paper"), max_wind_kt=20.0)
    GlideModel(af, Wind(20.0, 0.0))
    with pytest.raises(WindOutOfRange, match="stated limit"):
        GlideModel(af, Wind(20.5, 0.0))


@pytest.mark.parametrize("speed, direction", [(-1.0, 0.0), (float("nan"), 0.0), (5.0, float("inf"))])
def test_wind__invalid_values_raise(speed, direction):
    with pytest.raises(WindOutOfRange):
        Wind(speed, direction)


def test_wind__parse():
    assert Wind.parse("7@290") == Wind(7.0, 290.0)
    with pytest.raises(WindOutOfRange, match="KT@DEG"):
        Wind.parse("7kt")


def test_gamma_turn_deg__nan_course_raises(glide):
    with pytest.raises(GlideModelError):
        glide.gamma_turn_deg(float("nan"), 30.0)


# --- reference tables -------------------------------------------------------------------------

# Regression values of docs/ALGORITHM.md 2.2, 2.3 and Appendix A (7 kt from 290 deg).
STRAIGHT_REGRESSION = [(0, 4.1885, 4.7985, 4.3758), (90, 3.7802, 4.4127, 4.0025), (180, 3.9788, 4.5879, 4.1672),
                       (290, 4.4820, 5.0304, 4.6345), (323, 4.3738, 4.9619, 4.5475),
                       (272.9553, 4.426124, 4.995051, 4.589540)]
TURN_REGRESSION = [(0, BENCH_WIND, (4.6410, 4.5726, 4.4549, 4.4415)),
                   (1.5, BENCH_WIND, (4.6347, 4.5656, 4.4467, 4.4323)),
                   (110, BENCH_WIND, (4.1338, 4.0886, 4.0887, 4.1342)),
                   (290, BENCH_WIND, (4.7337, 4.7199, 4.7204, 4.7337)),
                   (0, Wind(0.0, 290.0), (4.4333, 4.3783, 4.3780, 4.4091))]


@pytest.mark.reference
def test_reference_tables__straight_regression(reference_dir):
    ref = ReferenceGlideTables(reference_dir, BENCH_WIND)
    assert isinstance(ref, ReferenceGlideTables)
    for course, bg, fe, opt in STRAIGHT_REGRESSION:
        tol = 1e-6 if course == 272.9553 else 1e-4
        assert ref.gamma_bg_deg(course) == pytest.approx(bg, abs=tol)
        assert ref.gamma_fe_deg(course) == pytest.approx(fe, abs=tol)
        assert ref.gamma_ref_deg(course) == pytest.approx(opt, abs=tol)


@pytest.mark.reference
@pytest.mark.parametrize("start, wind, expected", TURN_REGRESSION)
def test_reference_tables__turn_regression(reference_dir, start, wind, expected):
    ref = ReferenceGlideTables(reference_dir, wind)
    got = ref.gamma_turn_deg(start, np.array([-30.0, -15.0, 15.0, 30.0]))
    np.testing.assert_allclose(got, expected, atol=1e-4)


@pytest.mark.reference
def test_reference_tables__edge_cases(reference_dir):
    top = ReferenceGlideTables(reference_dir, Wind(8.0 / KT_TO_MS, 0.0))  # exactly 8 m/s: the code gives NaN
    assert np.isfinite(top.gamma_turn_deg(0.0, 30.0))
    assert top.gamma_bg_deg(0.0) == pytest.approx(5.065682, abs=1e-5)
    ref = ReferenceGlideTables(reference_dir, BENCH_WIND)
    assert ref.gamma_turn_deg(10.0, 3.0) == ref.gamma_turn_deg(10.0, 15.0)  # code: |dchi| < 7.5 -> +15 case
    long = ref.gamma_turn_deg(10.0, 200.0)  # 90 + 90 + 20, angle-weighted
    chunks = (90 * ref.gamma_turn_deg(10.0, 90.0) + 90 * ref.gamma_turn_deg(100.0, 90.0)
              + 20 * ref.gamma_turn_deg(190.0, 20.0)) / 200
    assert long == pytest.approx(chunks)
    with pytest.raises(WindOutOfRange, match="8 m/s"):
        ReferenceGlideTables(reference_dir, Wind(15.7, 0.0))


# Agreement bounds of GlideModel (c182_paper) against the authors' tables, degrees.
# Straight tables: the model differs from an optimisation output by (a) the sea-level density
# of the polar (zero-wind 4.107/4.292/4.660 deg vs 4.100/4.275/4.700), (b) the crab term (the
# tables' 90-deg column barely moves with wind, i.e. the optimiser did not lose ground speed
# to crab), (c) the tables are piecewise linear in wind between coarse nodes. Each is below
# 0.1 deg, so max <= 0.12 and mean <= 0.05. Turn table: it disagrees with its own mirror image
# (left turn with wind from the right vs right turn with wind from the left) by up to 0.28 deg
# and has isolated spikes of ~0.4 deg between neighbouring nodes; a smooth physical model
# cannot follow these, so max <= 0.45 but mean <= 0.06 (the trend is matched).
BOUNDS = {"gamma_straight.dat": (0.12, 0.05), "gamma_straight_100kts.dat": (0.12, 0.05),
          "gammaOpt.dat": (0.12, 0.05), TURN_TABLE_FILE: (0.45, 0.06)}


@pytest.mark.reference
def test_glide_model__agreement_with_reference_tables(reference_dir, record_property, capsys):
    models = [GlideModel("c182_paper", Wind(w / KT_TO_MS, 0.0)) for w in range(9)]
    beta = np.arange(0.0, 361.0, 45.0)
    report = {}
    for key, name in STRAIGHT_TABLE_FILES.items():
        table = read_straight_table(reference_dir / name)
        ours = np.array([getattr(m, f"gamma_{key}_deg")(-beta) for m in models])  # from 0 -> course = -beta
        report[name] = np.abs(ours - table)
    turn = read_turn_table(reference_dir / TURN_TABLE_FILE)
    ours = np.array([[models[i].gamma_turn_deg(-turn.beta_deg, d) for i in range(9)] for d in turn.dchi_deg])
    report[TURN_TABLE_FILE] = np.abs(ours - turn.gamma_deg)
    mirror = turn.gamma_deg[::-1][:, :, [int(((180.0 - b) % 360) // 15) for b in turn.beta_deg]]
    lines = [f"turn-table self-asymmetry (mirror) max {np.abs(turn.gamma_deg - mirror).max():.3f} deg"]
    for name, err in report.items():
        lines.append(f"{name:28s} max {err.max():.3f} deg  mean {err.mean():.3f} deg  ({err.size} nodes)")
        record_property(f"{name}_max_abs_err_deg", round(float(err.max()), 4))
        record_property(f"{name}_mean_abs_err_deg", round(float(err.mean()), 4))
    with capsys.disabled():
        print("\nGlideModel(c182_paper) vs reference tables:\n  " + "\n  ".join(lines))
    for name, err in report.items():
        max_bound, mean_bound = BOUNDS[name]
        assert err.max() <= max_bound and err.mean() <= mean_bound, (name, err.max(), err.mean())
