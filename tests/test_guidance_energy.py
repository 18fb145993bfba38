"""Energy management of the simulator's guidance: flaps above the profile, the final aimed 50 ft
over the threshold (sim/guidance.py). Pure Python, no JSBSim."""
from __future__ import annotations

import pytest

from aclm_planner.sim.guidance import Waypoint, WaypointGuidance

# a straight final of ~5.6 km due north, 1200 ft down to a threshold at 0 ft
FINAL = [Waypoint(38.90, -77.0, 1200.0, airspeed_kt=90.0), Waypoint(38.95, -77.0, 0.0, course_deg=0.0)]


@pytest.mark.parametrize("above_ft, flap", [(-50.0, 0.0), (80.0, 0.0), (180.0, 0.5), (280.0, 1.0), (900.0, 1.0)])
def test_flaps_come_down_linearly_between_from_and_full_height_above_the_profile(above_ft, flap):
    g = WaypointGuidance(FINAL, flap_from_ft=80.0, flap_full_ft=280.0)
    assert g.flap_command(above_ft) == pytest.approx(flap)


def test_flaps_are_off_when_disabled_and_commanded_by_the_height_above_the_profile():
    assert WaypointGuidance(FINAL, flap_full_ft=0.0).flap_command(500.0) == 0.0
    g = WaypointGuidance(FINAL)
    on_profile = g.update(38.925, -77.0, g.planned_alt_ft(0.0), 0.0, 80.0)
    high = g.update(38.925, -77.0, on_profile.alt_planned_ft + 400.0, 0.0, 80.0)
    assert high.flap_norm == 1.0 and g.update(38.925, -77.0, on_profile.alt_planned_ft, 0.0, 80.0).flap_norm == 0.0


def test_final_reference_rises_to_the_aim_height_at_the_threshold():
    aimed, ground = WaypointGuidance(FINAL, final_aim_ft=50.0), WaypointGuidance(FINAL, final_aim_ft=0.0)
    for lat, raise_ft in ((38.90, 0.0), (38.925, 25.0), (38.9499, 50.0)):
        a, b = aimed.update(lat, -77.0, 500.0, 0.0, 80.0), ground.update(lat, -77.0, 500.0, 0.0, 80.0)
        assert a.alt_planned_ft - b.alt_planned_ft == pytest.approx(raise_ft, abs=0.5)


def test_the_reserve_is_bled_with_the_tight_band_on_the_final_and_below_the_bleed_height():
    """Above the bleed height the wide band keeps a reserve above the profile; on the final leg or
    below it, flaps are full 30 ft above the reference."""
    route = [Waypoint(38.80, -77.0, 4000.0, airspeed_kt=90.0), Waypoint(38.90, -77.0, 600.0),
             Waypoint(38.95, -77.0, 0.0, course_deg=0.0)]
    g = WaypointGuidance(route)
    early = g.update(38.82, -77.0, 0.0, 0.0, 80.0)  # first leg, high above the threshold
    high = g.update(38.82, -77.0, early.alt_planned_ft + 60.0, 0.0, 80.0)
    assert high.leg == 0 and high.flap_norm == pytest.approx(0.1)  # wide band: (60 - 40) / 200
    low = g.update(38.89, -77.0, 0.0, 0.0, 80.0)
    assert low.leg == 0 and low.alt_planned_ft < 1000.0 - 15.0
    low = g.update(38.89, -77.0, low.alt_planned_ft + 15.0, 0.0, 80.0)  # below 1000 ft: tight band
    assert low.flap_norm == pytest.approx(0.5)
    final = g.update(38.93, -77.0, 0.0, 0.0, 80.0)
    final = g.update(38.93, -77.0, final.alt_planned_ft + 30.0, 0.0, 80.0)
    assert final.leg == 1 and final.flap_norm == 1.0
    assert WaypointGuidance(route, flap_full_ft=0.0).flap_command(30.0, final=True) == 0.0  # flaps off


# a shallow final: 300 ft over ~5.6 km (0.93 deg), far shallower than any glide of the C182
SHALLOW = [Waypoint(38.90, -77.0, 300.0, airspeed_kt=90.0), Waypoint(38.95, -77.0, 0.0, course_deg=0.0)]


def test_best_glide_floor__height_a_shallow_final_needs_is_kept_not_bled():
    """Between the planned profile and the best-glide floor the flaps stay up and the speed goes
    to its lowest command; above the floor the reserve is bled as before."""
    g = WaypointGuidance(SHALLOW, best_glide_deg=5.7)
    mid = g.update(38.925, -77.0, 0.0, 0.0, 80.0, tas_kt=80.0)
    floor_ft = g.best_glide_floor_ft(g.flown[-1] * 0.5, 80.0, 80.0)
    # half the final (~2.8 km) at 5.7 deg is ~920 ft, plus the 50 ft aim
    assert floor_ft == pytest.approx(50.0 + 0.5 * g.flown[-1] / 0.3048 * 0.0998, rel=0.02)
    kept = g.update(38.925, -77.0, mid.alt_planned_ft + 200.0, 0.0, 80.0, tas_kt=80.0)
    assert kept.alt_planned_ft + 200.0 < floor_ft
    assert kept.flap_norm == 0.0 and kept.airspeed_kt == pytest.approx(80.0 + 2.0)
    bled = g.update(38.925, -77.0, floor_ft + 30.0, 0.0, 80.0, tas_kt=80.0)
    assert bled.flap_norm == pytest.approx(1.0)  # 30 ft over the floor, on the final: the tight band is full
    # without the floor the same 200 ft above the profile are bled at once
    plain = WaypointGuidance(SHALLOW).update(38.925, -77.0, mid.alt_planned_ft + 200.0, 0.0, 80.0)
    assert plain.flap_norm == 1.0


def test_best_glide_floor__a_tailwind_lowers_it_by_the_airspeed_to_ground_speed_ratio():
    g = WaypointGuidance(SHALLOW, best_glide_deg=5.7)
    still, tail = g.best_glide_floor_ft(3000.0, 80.0, 80.0), g.best_glide_floor_ft(3000.0, 100.0, 80.0)
    assert (tail - 50.0) == pytest.approx(0.8 * (still - 50.0))
    assert WaypointGuidance(SHALLOW).best_glide_floor_ft(3000.0, 80.0, 80.0) == float("-inf")  # disabled


@pytest.mark.parametrize("above_ft", [-2000.0, -100.0, 0.0, 100.0, 2000.0])
def test_speed_commands_stay_inside_the_envelope_by_their_margins(above_ft):
    g = WaypointGuidance(FINAL, v_bg_kt=80.1, v_fe_kt=100.0)
    ref = g.update(38.925, -77.0, 0.0, 0.0, 80.0).alt_planned_ft
    v = g.update(38.925, -77.0, ref + above_ft, 0.0, 80.0).airspeed_kt
    assert 80.1 + 2.0 - 1e-9 <= v <= 100.0 - 3.0 + 1e-9



def test_a_reserve_raises_the_reference_off_the_final_above_the_bleed_height_only():
    """``reserve_ft`` (aclm-fly --rough-air-reserve-ft): high by less than the reserve above the bleed
    height, the flaps stay up; on the final leg the reserve is bled as without it."""
    route = [Waypoint(38.80, -77.0, 4000.0, airspeed_kt=90.0), Waypoint(38.90, -77.0, 600.0),
             Waypoint(38.95, -77.0, 0.0, course_deg=0.0)]
    kept, plain = WaypointGuidance(route), WaypointGuidance(route)
    kept.reserve_ft = 300.0
    ref = plain.update(38.82, -77.0, 0.0, 0.0, 80.0).alt_planned_ft
    assert plain.update(38.82, -77.0, ref + 200.0, 0.0, 80.0).flap_norm > 0.5
    early = kept.update(38.82, -77.0, ref + 200.0, 0.0, 80.0)
    assert early.leg == 0 and early.flap_norm == 0.0 and early.airspeed_kt == pytest.approx(kept.v_cmd_min)
    final = kept.update(38.93, -77.0, 0.0, 0.0, 80.0)
    assert kept.update(38.93, -77.0, final.alt_planned_ft + 30.0, 0.0, 80.0).flap_norm == 1.0
