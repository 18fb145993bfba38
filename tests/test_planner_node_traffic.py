"""planner_node with live traffic: plans carry their separation, and a conflict on the plan being flown replans."""
from __future__ import annotations

import time

import pytest
from rclpy.parameter import Parameter
from ros_testing import RosHarness

from aclm_airspace.live.snapshot import tracks_message
from aclm_airspace.live.synthetic import intruder_meeting
from aclm_msgs_json import encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, RELIABLE_QOS, STATE_QOS

pytestmark = pytest.mark.ros

STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3,
             wind={"speed_mps": 3.6, "from_deg": 290.0})


def test_plans_carry_traffic_and_a_new_conflict_replans():
    from aclm_planner.nodes.planner_node import PlannerNode

    h = RosHarness()
    status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
    plans = h.record("plan", LATCHED_QOS, expect="landing_plan")
    node = PlannerNode(context=h.context, parameter_overrides=[
        Parameter("scenario", value="dc"), Parameter("airframe", value="c182_jsbsim"),
        Parameter("deadline_s", value=1.5), Parameter("traffic_replan_interval_s", value=1.0)])
    h.add(node)
    try:
        assert h.spin_until(lambda: any(s["phase"] == "ready" for s in status), 90), status
        traffic = h.publisher("traffic/tracks", RELIABLE_QOS)
        states = h.publisher("aircraft/state", STATE_QOS)
        emerg = h.publisher("emergency", EMERGENCY_PUB_QOS)
        far = intruder_meeting("0badc0", "head_on", lat_deg=39.3, lon_deg=-77.4, alt_ft=9000.0, path_course_deg=0.0,
                               t_meet_s=time.time() + 600.0, t_ref_s=time.time())
        traffic.publish(encode(tracks_message([far], time.time(), 30.0, {})))
        now = time.time()
        states.publish(encode(make("aircraft_state", source="sim", seq=1, **{**STATE, "stamp_s": now})))
        emerg.publish(encode(make("emergency", stamp_s=now, emergency_id="eo-trf", kind="engine_out",
                                  state=dict(stamp_s=now, **STATE))))
        assert h.spin_until(lambda: any(p["emergency_id"] == "eo-trf" and not p["provisional"] for p in plans), 40)
        final = next(p for p in plans if p["emergency_id"] == "eo-trf" and not p["provisional"])
        assert final["traffic"]["n_tracks"] == 1 and final["traffic"]["minima_kept"], final["traffic"]
        assert h.spin_until(lambda: any(s["phase"] == "final" and s["emergency_id"] == "eo-trf" for s in status), 10)
        assert "traffic: minima kept" in next(s for s in status if s["phase"] == "final")["error_msg"]
        # an intruder that meets the plan being flown half-way through, seen while the newest state is
        # stale (older than stale_state_s = 2 s): the conflict waits for the next state, then the node replans
        h.spin_until(lambda: time.time() - now > 2.5, 5)
        t0 = final["waypoints"][0]["time_s"]
        w = final["waypoints"][len(final["waypoints"]) // 2]
        t_now = time.time()
        hit = intruder_meeting("c0ffee", "crossing", lat_deg=w["lat_deg"], lon_deg=w["lon_deg"],
                               alt_ft=w["alt_msl_m"] / 0.3048, path_course_deg=w["course_deg"],
                               t_meet_s=now + w["time_s"] - t0, t_ref_s=t_now)
        traffic.publish(encode(tracks_message([far, hit], t_now, 30.0, {})))
        replanning = lambda: any(s["emergency_id"].startswith("eo-trf.traffic") for s in status)  # noqa: E731
        assert not h.spin_until(replanning, 2.0), "a replan started from a stale state"
        states.publish(encode(make("aircraft_state", source="sim", seq=2, **{**STATE, "stamp_s": time.time()})))
        assert h.spin_until(lambda: any(s["emergency_id"].startswith("eo-trf.traffic") and s["phase"] == "final"
                                        for s in status), 40), [s["error_msg"][:120] for s in status[-5:]]
        why = [s for s in status if s["emergency_id"] == "eo-trf.traffic1" and s["phase"] == "planning"]
        assert why and why[0]["error_msg"].startswith("replanning: traffic now"), why
        again = lambda: [p for p in plans if p["emergency_id"] == "eo-trf.traffic1" and not p["provisional"]]  # noqa: E731
        assert h.spin_until(lambda: bool(again()), 10)
        assert again()[-1]["traffic"]["n_tracks"] == 2 and again()[-1]["validity"]["valid"]
    finally:
        h.close()
