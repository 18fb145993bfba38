"""Short simulated engine-out flights of a hand-made glide path to DCA runway 33.

Path: three legs descending at the c182_jsbsim ground glide angle (speeds 90 /
90 / 80 KCAS), a 50 deg and a 77 deg fly-by turn, the last onto the runway
heading 323 deg through the approach fix 1 NM out, down to the threshold
(38.8498, -77.0322, 10 ft). Tolerances (justified by the fly-by geometry and the
small airspeed authority of the glide, 5.4..6.0 deg between v_bg and v_FE):
horizontal distance to the planned path (legs + R arcs) <= 60 m, within 30 m of
the centreline at the threshold, altitude at the approach fix within 150 ft,
threshold crossed 0..200 ft high, airspeed inside [v_bg, v_FE] +- 3 kt.
"""
from __future__ import annotations

import math

import pytest
from pyproj import Geod

from aclm_planner.glide.aircraft import load_airframe
from aclm_planner.sim.guidance import Waypoint
from aclm_planner.sim.simulator import InitState, Simulator, SimWind

THR = (38.8498, -77.0322, 10.0)
RWY_HDG = 323.0
GEOD = Geod(ellps="WGS84")
AF = load_airframe("c182_jsbsim")


def _ground_tan_gamma(course_deg: float, cas_kt: float, wind: SimWind) -> float:
    """tan of the ground glide angle, wind triangle with crab (TAS ~ 1.03 CAS at ~2000 ft)."""
    v = 1.03 * cas_kt
    g = math.radians(AF.gamma_air_deg(cas_kt))
    beta = math.radians(wind.from_deg - course_deg)
    wc, wh = wind.speed_kt * math.sin(beta), wind.speed_kt * math.cos(beta)
    vg = math.sqrt((v * math.cos(g)) ** 2 - wc ** 2) - wh
    return v * math.sin(g) / vg


def glide_path(wind: SimWind) -> list[Waypoint]:
    """Waypoints back from the threshold: final 1 NM, leg on 040 (5 km), leg on 090 (4 km)."""
    lon_f, lat_f, _ = GEOD.fwd(THR[1], THR[0], RWY_HDG + 180.0, 1852.0)
    h_f = THR[2] + 1852.0 / 0.3048 * _ground_tan_gamma(RWY_HDG, 80.0, wind)
    lon_b, lat_b, _ = GEOD.fwd(lon_f, lat_f, 220.0, 5000.0)
    h_b = h_f + 5000.0 / 0.3048 * _ground_tan_gamma(40.0, 90.0, wind)
    lon_a, lat_a, _ = GEOD.fwd(lon_b, lat_b, 270.0, 4000.0)
    h_a = h_b + 4000.0 / 0.3048 * _ground_tan_gamma(90.0, 90.0, wind)
    # a waypoint's airspeed is flown on the leg that ends there (MAVLink DO_CHANGE_SPEED semantics)
    return [Waypoint(lat_a, lon_a, h_a, 90.0, 90.0), Waypoint(lat_b, lon_b, h_b, 40.0, 90.0),
            Waypoint(lat_f, lon_f, h_f, RWY_HDG, 90.0), Waypoint(THR[0], THR[1], THR[2], RWY_HDG, 80.0)]


def fly(wind: SimWind):
    wps = glide_path(wind)
    sim = Simulator(wind, InitState(wps[0].lat_deg, wps[0].lon_deg, wps[0].alt_ft, 90.0, 90.0),
                    engine_fail_at_s=0.0, terrain_ft=THR[2], turn_radius_ft=AF.turn_radius_ft,
                    bank_limit_deg=AF.bank_limit_deg, v_bg_kt=AF.v_bg_kt, v_fe_kt=AF.v_fe_kt)
    log = sim.fly_mission(wps, max_time_s=600.0)
    return log, log.metrics(AF.v_bg_kt, AF.v_fe_kt)


@pytest.mark.parametrize("wind", [SimWind(0.0, 0.0), SimWind(7.0, 290.0), SimWind(15.0, 290.0)],
                         ids=["calm", "7kt@290", "15kt@290"])
def test_glide_path_to_dca33__tracked_within_tolerances(wind):
    log, m = fly(wind)
    assert m.reached_threshold, m
    assert m.max_path_error_m <= 60.0, m
    assert abs(m.cross_track_at_threshold_m) <= 30.0, m
    assert abs(m.alt_error_at_fix_ft) <= 150.0, m
    assert 0.0 <= m.height_over_threshold_ft <= 200.0, m
    assert AF.v_bg_kt - 3.0 <= m.airspeed_min_kt and m.airspeed_max_kt <= AF.v_fe_kt + 3.0, m
    assert m.inside_envelope_fraction >= 0.9, m


def test_wind_from_direction__headwind_slows_ground_speed():
    # heading into a 15 kt wind from 290: ground speed = TAS - 15 kt, course stays 290
    sim = Simulator(SimWind(15.0, 290.0), InitState(38.9, -77.1, 5000.0, 290.0, 100.0),
                    engine_fail_at_s=None)
    st = sim.step(30.0)
    assert st.ground_speed_kt == pytest.approx(st.tas_kt - 15.0, abs=1.0)
    assert st.course_deg == pytest.approx(290.0, abs=2.0)
    assert st.engine_running


def test_engine_fails_at_configured_time():
    sim = Simulator(SimWind(), InitState(38.9, -77.1, 5000.0, 0.0, 100.0), engine_fail_at_s=3.0)
    sim.step(2.0)
    assert sim.failure_time_s is None
    sim.step(2.0)
    assert sim.failure_time_s == pytest.approx(3.0, abs=0.05)
