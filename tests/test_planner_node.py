"""planner_node (lifecycle) on a real rclpy graph: warm-up, provisional then final plan, errors, supersede, fuzz."""
from __future__ import annotations

import json
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.parameter import Parameter
from ros_testing import RosHarness
from std_msgs.msg import String

from aclm_msgs_json import PlanErrorCode, encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, RELIABLE_QOS, STATE_QOS

pytestmark = pytest.mark.ros

STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3,
             wind={"speed_mps": 3.6, "from_deg": 290.0})


@pytest.fixture(scope="module")
def harness():
    from aclm_planner.nodes.planner_node import PlannerNode

    h = RosHarness()
    h.status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
    h.plans = h.record("plan", LATCHED_QOS, expect="landing_plan")
    node = PlannerNode(context=h.context, parameter_overrides=[
        Parameter("scenario", value="dc"), Parameter("airframe", value="c182_jsbsim"),
        Parameter("deadline_s", value=2.0)])
    h.add(node)
    h.node = node
    assert h.spin_until(lambda: any(s["phase"] == "ready" for s in h.status), 60), h.status
    yield h
    h.close()


def _emergency(eid, **state):
    return encode(make("emergency", stamp_s=time.time(), emergency_id=eid, kind="engine_out",
                       state=dict(stamp_s=time.time(), **{**STATE, **state})))


def _statuses(h, eid):
    return [s for s in h.status if s.get("emergency_id") == eid]


def test_emergency_gives_a_provisional_then_a_valid_final_plan(harness):
    h = harness
    pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    pub.publish(_emergency("eo-main"))
    assert h.spin_until(lambda: any(p["emergency_id"] == "eo-main" and not p["provisional"] for p in h.plans), 30)
    assert h.spin_until(lambda: any(s["phase"] == "final" for s in _statuses(h, "eo-main")), 10)
    plans = [p for p in h.plans if p["emergency_id"] == "eo-main"]
    assert plans[0]["provisional"] and plans[0]["method"] == "dubins"
    final = plans[-1]
    assert final["validity"]["valid"] and final["site"]["airport_ident"]
    alts = [w["alt_msl_m"] for w in final["waypoints"]]
    assert all(b <= a + 1e-6 for a, b in zip(alts, alts[1:])), "a published plan never climbs"
    phases = [s["phase"] for s in _statuses(h, "eo-main")]
    assert phases[0] == "planning" and "provisional" in phases and phases[-1] == "final"


def test_state_outside_region_is_a_precise_error_status(harness):
    h = harness
    pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    pub.publish(_emergency("eo-far", lat_deg=45.0, lon_deg=-60.0))
    assert h.spin_until(lambda: any(s["phase"] == "failed" for s in _statuses(h, "eo-far")), 10)
    failed = next(s for s in _statuses(h, "eo-far") if s["phase"] == "failed")
    assert failed["error_code"] == PlanErrorCode.STATE_OUTSIDE_REGION and "outside" in failed["error_msg"]


def test_stale_state_is_refused_with_its_age(harness):
    h = harness
    pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    old = encode(make("emergency", stamp_s=time.time(), emergency_id="eo-stale", kind="engine_out",
                      state=dict(stamp_s=time.time() - 30.0, **STATE)))
    pub.publish(old)
    assert h.spin_until(lambda: any(s["phase"] == "failed" for s in _statuses(h, "eo-stale")), 10)
    failed = next(s for s in _statuses(h, "eo-stale") if s["phase"] == "failed")
    assert failed["error_code"] == PlanErrorCode.STALE_STATE and "s old" in failed["error_msg"]


def test_second_emergency_supersedes_the_first(harness):
    h = harness
    pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    pub.publish(_emergency("eo-first", alt_msl_m=2800.0))
    pub.publish(_emergency("eo-second", alt_msl_m=2700.0))
    assert h.spin_until(lambda: any(p["emergency_id"] == "eo-second" and not p["provisional"] for p in h.plans), 30)
    first = [s["phase"] for s in _statuses(h, "eo-first")]
    assert "superseded" in first and "final" not in first


def test_malformed_emergency_is_reported_and_the_node_keeps_planning(harness):
    h = harness
    pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    n_before = len(h.status)
    pub.publish(String(data='{"schema": "aclm/emergency/v1", "emergency_id": "eo-bad"}'))
    assert h.spin_until(lambda: any(s["error_code"] == PlanErrorCode.INVALID_MESSAGE for s in h.status[n_before:]), 10)
    spub = h.publisher("aircraft/state", STATE_QOS)
    for junk in ["", "{", json.dumps({"schema": "aclm/aircraft_state/v1", "lat_deg": 1e308 * 10})]:
        spub.publish(String(data=junk))
    pub.publish(_emergency("eo-after-bad"))
    assert h.spin_until(lambda: any(p["emergency_id"] == "eo-after-bad" and not p["provisional"] for p in h.plans), 30)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(junk=st.one_of(st.text(max_size=60), st.dictionaries(
    st.sampled_from(["schema", "emergency_id", "kind", "state", "stamp_s"]),
    st.one_of(st.none(), st.integers(), st.floats(allow_nan=True), st.text(max_size=6),
              st.just("aclm/emergency/v1")), max_size=5).map(json.dumps)))
def test_fuzzed_emergency_and_state_topics_never_stop_the_node(harness, junk):
    h = harness
    h.publisher("emergency", EMERGENCY_PUB_QOS).publish(String(data=junk))
    h.publisher("aircraft/state", STATE_QOS).publish(String(data=junk))
    h.spin_for(0.05)
    assert h.node.planner is not None and h.node._active
