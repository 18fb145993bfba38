"""Risk metrics: the sampler's times from ground speed, sigma_a / sigma_g / sigma_t, epsilon."""
from __future__ import annotations

import math

import numpy as np
import pytest
from test_planner_fixtures import synthetic_scenario

from aclm_planner.glide.model import GlideModel, Wind
from aclm_planner.paths import FT_PER_S_PER_KT, PathBuilder, sample_uniform_time
from aclm_planner.risk.metrics import TOTAL_RISK_A, RiskEvaluator, compare, trapezoid


@pytest.fixture(scope="module")
def glide():
    return GlideModel("c182_paper", Wind(7.0, 290.0))


def test_sampler_times_come_from_ground_speed(glide):
    segs = PathBuilder(0.0, 0.0, 110.0, 5000.0).straight(10000.0, 4.0, 90.0).build("x").segments
    smp = sample_uniform_time(segs, 0.05, glide.ground_speed_kt)
    vg = float(glide.ground_speed_kt(110.0, 90.0)) * FT_PER_S_PER_KT
    assert smp.duration_s == pytest.approx(10000.0 / vg, rel=1e-9)
    assert np.allclose(np.diff(smp.t_s)[:-1], 0.05)
    assert smp.x_ft[-1] == pytest.approx(10000.0 * math.sin(math.radians(110.0)))


def test_sampler_on_arc_stays_on_circle(glide):
    segs = PathBuilder(0.0, 0.0, 0.0, 5000.0).arc(3000.0, 270.0, 4.5, 90.0).build("x").segments
    smp = sample_uniform_time(segs, 0.05, glide.ground_speed_kt)
    r = np.hypot(smp.x_ft - 3000.0, smp.y_ft)
    assert np.max(np.abs(r - 3000.0)) < 0.01


def test_trapezoid_and_compare_rules():
    assert trapezoid(np.ones(11), np.linspace(0, 1, 11)) == pytest.approx(1.0)
    assert compare(0.0, 0.0).verdict == "comparable"
    assert compare(100.0, 101.9).verdict == "comparable"
    assert compare(100.0, 103.0).verdict == "first_better"
    assert compare(3.0, 1.0).verdict == "second_better"
    assert compare(math.inf, 1.0).verdict == "second_better"


def test_sigma_a_of_constant_cost_is_cost_times_time(glide):
    scn = synthetic_scenario()
    scn.traffic.values[:] = 1.0  # kappa = 1 everywhere below 10 000 ft -> g_a = 0.5 away from Xi
    ev = RiskEvaluator(scn, glide.ground_speed_kt)
    segs = PathBuilder(40000.0, -30000.0, 180.0, 6000.0).straight(8000.0, 4.0, 90.0).build("x").segments
    t = 8000.0 / (float(glide.ground_speed_kt(180.0, 90.0)) * FT_PER_S_PER_KT)
    assert ev.sigma_a(segs) == pytest.approx(0.5 * t, rel=1e-6)


def test_sigma_g_ignored_above_5000_ft_and_sigma_t_mix(glide):
    scn = synthetic_scenario()
    scn.population.values[:] = 1.0
    ev = RiskEvaluator(scn, glide.ground_speed_kt)
    high = PathBuilder(0.0, 0.0, 90.0, 8000.0).straight(5000.0, 4.0, 90.0).build("x").segments
    low = PathBuilder(0.0, 0.0, 90.0, 4000.0).straight(5000.0, 4.0, 90.0).build("x").segments
    assert ev.sigma_g(high) == 0.0
    assert ev.sigma_g(low) > 0.0
    m = ev.metrics(low)
    assert m.sigma_t_s == pytest.approx(TOTAL_RISK_A * m.sigma_a_s + (1 - TOTAL_RISK_A) * m.sigma_g_s)


def test_sigma_a_is_infinite_through_prohibited_airspace(glide):
    scn = synthetic_scenario()
    ev = RiskEvaluator(scn, glide.ground_speed_kt)
    # straight north through the prohibited square (local frame origin at 38.85, -77.04)
    x, _ = scn.frame.to_local(38.90, -77.10)
    segs = PathBuilder(float(x) / 0.3048, 0.0, 0.0, 5000.0).straight(60000.0, 1.0, 90.0).build("x").segments
    assert math.isinf(ev.sigma_a(segs))


def test_compiled_sigmas_match_the_numpy_sampler(glide):
    from aclm_planner.risk.metrics import H_CROSS_FT

    scn = synthetic_scenario()
    ev = RiskEvaluator(scn, glide.ground_speed_kt)
    b = PathBuilder(30000.0, -20000.0, 200.0, 6500.0).straight(9000.0, 4.0, 90.0).arc(3000.0, 250.0, 4.5, 85.0)
    segs = b.straight(7000.0, 5.0, 95.0).arc(3000.0, -60.0, 4.5, 85.0).build("x").segments
    for dt in (0.05, 0.5):
        smp = sample_uniform_time(segs, dt, glide.ground_speed_kt, ev.fine_step_ft)
        lat, lon = ev.geodetic(smp.x_ft, smp.y_ft)
        g_a, xi_n = ev.airspace_cost(lat, lon, smp.h_ft)
        ref_a = math.inf if np.any(xi_n > 0.5) else trapezoid(g_a, smp.t_s)
        eta = np.where(smp.h_ft >= H_CROSS_FT, 0.0, ev.population(lat, lon))
        assert ev.sigma_a(segs, dt) == pytest.approx(ref_a, rel=1e-7, abs=1e-9)
        assert ev.sigma_g(segs, dt) == pytest.approx(trapezoid(eta, smp.t_s), rel=1e-7, abs=1e-9)
    assert ev.sigma_a(()) == 0.0 and ev.sigma_g(()) == 0.0


def test_compiled_wind_triangle_matches_the_glide_model(glide):
    from aclm_planner.kernels.risk_integrals import wind_triangle_speed

    c = np.linspace(0.0, 359.0, 200)
    v = np.full(200, 85.0)
    vg, ok = wind_triangle_speed(c, v, 7.0, 290.0)
    assert ok and np.allclose(vg, glide.ground_speed_kt(c, v), rtol=0, atol=1e-12)
    assert not wind_triangle_speed(c, np.full(200, 5.0), 7.0, 290.0)[1]  # crosswind >= airspeed: numpy raises
