"""Closed loop with the JSBSim C182: an intruder crosses the planned glide, the aircraft replans
around it, keeps the minima in truth and lands.

The loop is planner_node's traffic logic on the simulator's clock, without ROS: each simulated
second the intruder's true track becomes a ``traffic/tracks`` payload (as traffic_node publishes
it), :class:`~aclm_planner.nodes.traffic_watch.TrafficWatch` decides whether it breaks the plan
being flown (what ``planner_node._on_traffic`` asks), a replan from the current state is made
with the picture and handed to the simulator as the bridge's mission would be (after
:data:`PLANNING_LATENCY_S` of flight on the old mission). Why not through ``c182_sim_node``: the
node runs the simulation faster than the wall clock (10x) while plans and traffic predictions
are timed on the wall clock, so an intruder cannot be consistent with both; here one clock
serves all.

The case is the shipped one (near KDCA, 7404 ft, 7 kt from 290). The intruder crosses the plan
made without traffic at its altitude 150 s into the glide (120 kt, from the right) and is first
received 20 s after the engine failure. The planner is single-shot (its plans do not depend on
the machine's load). Without the replan the same flight passes through the intruder (checked
below on the truth, not the prediction).
"""
from __future__ import annotations

import math
import warnings

import pytest

try:
    from aclm_airspace.scenario import DC_MANIFEST

    MISSING = "" if DC_MANIFEST.is_file() else f"embedded 'dc' scenario not built yet ({DC_MANIFEST})"
except ImportError as exc:
    MISSING = f"planner library not importable yet: {exc}"

pytestmark = pytest.mark.skipif(bool(MISSING), reason=MISSING or "ok")

START = (38.84782705, -76.982213, 7404.0, 1.5)  # lat, lon, ft MSL, course
WIND_KT, WIND_FROM_DEG = 7.0, 290.0
MEET_AFTER_S = 150.0  # the intruder meets the no-traffic plan this long after the failure
APPEAR_S = 20.0  # first ADS-B picture with the intruder, s after the failure
PLANNING_LATENCY_S = 3.0  # planner_node's deadline: the old mission is flown meanwhile
_R_EARTH_M = 6371008.8


@pytest.fixture(scope="module")
def planner():
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.planning.planner import SINGLE_SHOT, Planner
    from aclm_planner.sim.fly_case import AIRFRAME
    from aclm_planner.sites.runways import SiteDataWarning

    warnings.simplefilter("ignore", SiteDataWarning)
    return Planner(load_scenario("dc"), airframe=AIRFRAME, anytime=SINGLE_SHOT)


def _intruder_of(plan: dict):
    """The intruder's true track at time t (s after the failure): crossing ``plan`` at MEET_AFTER_S."""
    from aclm_airspace.live.synthetic import intruder_meeting

    wps = plan["waypoints"]
    w = min(wps, key=lambda p: abs(p["time_s"] - wps[0]["time_s"] - MEET_AFTER_S))
    t_meet = w["time_s"] - wps[0]["time_s"]
    return lambda t: intruder_meeting("c0ffee", "crossing", lat_deg=w["lat_deg"], lon_deg=w["lon_deg"],
                                      alt_ft=w["alt_msl_m"] / 0.3048, path_course_deg=w["course_deg"],
                                      t_meet_s=t_meet, t_ref_s=t, speed_kt=120.0, callsign="XING1")


def _fly(planner, plan: dict, path, intruder, replan: bool) -> dict:
    """Fly ``plan`` from START with the engine out at t = 0; with ``replan``, traffic replans as planner_node's."""
    from aclm_airspace.live.snapshot import tracks_message
    from aclm_planner.glide.aircraft import load_airframe
    from aclm_planner.glide.model import Wind
    from aclm_planner.nodes.traffic_watch import FlownPlan, TrafficWatch
    from aclm_planner.sim.fly_case import AIRFRAME
    from aclm_planner.sim.mission_adapter import plan_to_route
    from aclm_planner.sim.simulator import InitState, Simulator, SimWind

    af, wind = load_airframe(AIRFRAME), Wind(WIND_KT, WIND_FROM_DEG)
    route = plan_to_route(plan)
    speed = next((w.airspeed_kt for w in route.waypoints if w.airspeed_kt is not None), af.v_ref_kt)
    sim = Simulator(SimWind(WIND_KT, WIND_FROM_DEG), InitState(*START[:3], START[3] % 360.0, speed),
                    engine_fail_at_s=0.0, terrain_ft=route.threshold.alt_ft, turn_radius_ft=af.turn_radius_ft,
                    bank_limit_deg=af.bank_limit_deg, v_bg_kt=af.v_bg_kt, v_fe_kt=af.v_fe_kt)
    sim.load_mission(route.waypoints)
    watch = TrafficWatch(max_age_s=10.0, replan_interval_s=10.0)  # planner_node's defaults
    flown = FlownPlan(path, 0.0, planner.glide(wind).ground_speed_kt, True, "eo-loop")
    out: dict = {"samples": [], "replans": []}
    while sim.t_s < 1800.0 and not sim.passed_threshold and not sim.on_ground:
        st = sim.step(1.0)
        out["samples"].append((st.t_s, st.lat_deg, st.lon_deg, st.alt_ft))
        if not replan or st.t_s < APPEAR_S:
            continue
        watch.update(tracks_message([intruder(st.t_s)], st.t_s, 30.0, {}))
        reason = watch.conflict(planner, flown, st.t_s)
        if reason is None:
            continue
        picture, _ = watch.picture(planner, st.t_s)
        res = planner.plan((st.lat_deg, st.lon_deg, st.alt_ft, st.course_deg), wind, deadline_s=PLANNING_LATENCY_S,
                           traffic=picture)
        watch.last_replan_s = st.t_s
        out["replans"].append({"t_s": st.t_s, "reason": reason, "result": res})
        if res.valid:
            sim.step(PLANNING_LATENCY_S)
            new = res.to_message(f"eo-loop.traffic{len(out['replans'])}")
            sim.load_mission(plan_to_route(new).waypoints)
            flown = FlownPlan(res.chosen.path, st.t_s, planner.glide(wind).ground_speed_kt,
                              res.traffic.minima_kept, "eo-loop")
    out["passed_threshold"] = sim.passed_threshold
    m = sim.finish_log().metrics(af.v_bg_kt, af.v_fe_kt, settle_s=20.0)
    out["height_over_threshold_ft"] = m.to_dict()["height_over_threshold_ft"]
    return out


def _closest_true(samples, intruder, h_nm: float, v_ft: float) -> tuple[float, float, float, float]:
    """min over the flight of max(horizontal / h_nm, vertical / v_ft) against the intruder's truth
    (< 1: inside that minimum), with its time (s), horizontal (NM) and vertical (ft) distances."""
    best = (math.inf, 0.0, 0.0, 0.0)
    for t, lat, lon, alt in samples:
        tr = intruder(t)
        dn = math.radians(tr.lat_deg - lat) * _R_EARTH_M
        de = math.radians(tr.lon_deg - lon) * _R_EARTH_M * math.cos(math.radians(lat))
        h, v = math.hypot(dn, de) / 1852.0, abs(tr.alt_ft - alt)
        best = min(best, (max(h / h_nm, v / v_ft), t, h, v))
    return best


def test_intruder_across_the_glide_replans_keeps_the_minima_in_flight_and_lands(planner):
    from aclm_planner.glide.model import Wind

    clear = planner.plan(START, Wind(WIND_KT, WIND_FROM_DEG), deadline_s=PLANNING_LATENCY_S)
    assert clear.valid
    plan = clear.to_message("eo-loop.final")
    intruder = _intruder_of(plan)

    # without the replan, the flown glide passes inside the hard minimum (1 NM / 300 ft) of the intruder
    blind = _fly(planner, plan, clear.chosen.path, intruder, replan=False)
    assert _closest_true(blind["samples"], intruder, 1.0, 300.0)[0] < 1.0

    flight = _fly(planner, plan, clear.chosen.path, intruder, replan=True)
    assert len(flight["replans"]) == 1, [r["reason"] for r in flight["replans"]]
    first = flight["replans"][0]
    assert APPEAR_S <= first["t_s"] <= APPEAR_S + 2.0
    assert first["reason"].startswith("traffic now breaks the hard minimum of the plan being flown"), first["reason"]
    res = first["result"]
    assert res.valid and res.chosen.validity.valid
    assert "traffic_separation" in [c.name for c in res.chosen.validity.checks if c.passed]
    # the plan keeps the hard minimum by prediction; the 3 NM / 500 ft minima are judged in truth below:
    # the prediction's uncertainty edge is conservative (with the flap guidance of issue 13 the replan
    # predicts 2.64 NM / 446 ft at the edge while the flown track keeps the minima)
    assert res.traffic.separation.hard_kept, res.traffic.reason
    # in truth, along the flown track: both the hard minimum and 3 NM / 500 ft
    score, t, h_nm, v_ft = _closest_true(flight["samples"], intruder, 3.0, 500.0)
    assert score >= 1.0, f"flown within 3 NM / 500 ft of the intruder at t = {t:.0f} s: {h_nm:.2f} NM, {v_ft:.0f} ft"
    assert _closest_true(flight["samples"], intruder, 1.0, 300.0)[0] >= 1.0
    assert flight["passed_threshold"] and 0.0 <= flight["height_over_threshold_ft"] <= 150.0
