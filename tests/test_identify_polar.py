"""The identified c182_jsbsim polar reproduces the JSBSim c182's own engine-out glides.

Tolerances: the parabola is fitted over 75..105 KCAS to a drag model that JSBSim
tabulates against alpha, so it is not exact; inside that range the fit leaves
about 2.5 % of sink rate, so a straight glide must agree within 3.5 % and a
30 deg banked glide within 4 %. The measured glide_points must agree within 1 %
(they are the same measurement, re-flown).
"""
from __future__ import annotations

import math

import pytest

from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.sim.fdm import C182Fdm
from aclm_planner.sim.identify import glide_point, polar_sink_fpm

W_LB, S_FT2 = 2280.0, 174.0


@pytest.fixture(scope="module")
def airframe():
    return load_airframe("c182_jsbsim")


def test_airframe_file__matches_model_mass_and_area(airframe):
    fdm = C182Fdm(38.9, -77.0, 5000.0, 0.0, 90.0)
    assert airframe.mass_kg == pytest.approx(fdm["inertia/weight-lbs"] * 0.45359237, rel=1e-4)
    assert airframe.wing_area_m2 == pytest.approx(fdm["metrics/Sw-sqft"] * 0.09290304, rel=1e-4)
    assert 9.5 < airframe.max_lift_to_drag < 11.0


@pytest.mark.parametrize("cas_kt", [80.0, 90.0, 100.0])
def test_polar_reproduces_straight_glide_sink(airframe, cas_kt):
    p = glide_point(cas_kt, 0.0, alt_ft=8000.0, settle_s=50.0, measure_s=20.0)
    pred, _ = polar_sink_fpm(airframe.cd0, airframe.k_induced, W_LB, S_FT2, p.tas_kt, p.alt_ft)
    assert p.sink_fpm == pytest.approx(pred, rel=0.035)
    # air-path angle depends on EAS only: the file's measured angle holds at 8000 ft too
    assert p.gamma_deg == pytest.approx(airframe.gamma_air_deg(p.cas_kt, include_margin=False), rel=0.01)


def test_polar_reproduces_banked_glide_sink(airframe):
    p = glide_point(90.0, 30.0, alt_ft=8000.0, settle_s=50.0, measure_s=20.0)
    pred, _ = polar_sink_fpm(airframe.cd0, airframe.k_induced, W_LB, S_FT2, p.tas_kt,
                             p.alt_ft, 30.0)
    assert p.sink_fpm == pytest.approx(pred, rel=0.04)
    n = 1.0 / math.cos(math.radians(30.0))
    assert p.gamma_deg == pytest.approx(airframe.gamma_air_deg(p.cas_kt, n, include_margin=False), rel=0.04)


def test_engine_failure__propeller_stops_and_gives_no_thrust():
    fdm = C182Fdm(38.9, -77.0, 6000.0, 0.0, 90.0)
    fdm.fail_engine()
    for _ in range(int(20.0 / fdm.dt_s)):
        fdm.run()
    assert fdm["propulsion/engine/engine-rpm"] < 1.0
    assert abs(fdm["propulsion/engine/thrust-lbs"]) < 1.0
