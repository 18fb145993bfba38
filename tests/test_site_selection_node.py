"""site_selection_node: ranks at once on an emergency, throttles on state, survives bad input."""
from __future__ import annotations

import time

import pytest
from rclpy.parameter import Parameter
from ros_testing import RosHarness
from std_msgs.msg import String

from aclm_msgs_json import encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, STATE_QOS

pytestmark = pytest.mark.ros

STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3,
             wind={"speed_mps": 3.6, "from_deg": 290.0})


@pytest.fixture
def harness():
    from aclm_planner.nodes.site_selection_node import SiteSelectionNode

    h = RosHarness()
    node = SiteSelectionNode(context=h.context, parameter_overrides=[
        Parameter("scenario", value="dc"), Parameter("throttle_period_s", value=0.5)])
    h.add(node)
    h.node = node
    h.ranked = h.record("sites/ranked", LATCHED_QOS, expect="ranked_sites")
    yield h
    h.close()


def test_emergency_is_ranked_immediately_best_first(harness):
    h = harness
    pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    pub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id="eo-rank", kind="engine_out",
                            state=dict(stamp_s=time.time(), **STATE))))
    assert h.spin_until(lambda: any(m.get("emergency_id") == "eo-rank" for m in h.ranked), 10)
    msg = next(m for m in h.ranked if m.get("emergency_id") == "eo-rank")
    reachable = [s for s in msg["sites"] if s["reachable"]]
    assert reachable, "a state at 7400 ft near DCA must reach some runway"
    utilities = [s["utility"] for s in reachable]
    assert utilities == sorted(utilities, reverse=True)
    assert [s["rank"] for s in msg["sites"]] == list(range(len(msg["sites"])))
    assert all(s["reason"] for s in msg["sites"] if not s["reachable"])


def test_state_stream_is_throttled(harness):
    h = harness
    pub = h.publisher("aircraft/state", STATE_QOS)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    t_end = time.monotonic() + 1.6
    while time.monotonic() < t_end:
        pub.publish(encode(make("aircraft_state", stamp_s=time.time(), **STATE)))
        h.spin_for(0.05)
    h.spin_for(0.3)
    assert 2 <= h.node.rankings <= 5, h.node.rankings  # ~25 states, 0.5 s throttle


def test_bad_states_are_ignored_and_the_node_keeps_ranking(harness):
    h = harness
    pub = h.publisher("aircraft/state", STATE_QOS)
    epub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    assert h.spin_until(lambda: epub.get_subscription_count() > 0, 10)
    for junk in ["{", '{"schema": "aclm/aircraft_state/v1", "lat_deg": NaN}', "[]", "x" * 10000]:
        pub.publish(String(data=junk))
    far = dict(STATE, lat_deg=10.0, lon_deg=10.0)  # outside the region: logged, not ranked
    epub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id="eo-far", kind="engine_out",
                             state=dict(stamp_s=time.time(), **far))))
    epub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id="eo-ok", kind="engine_out",
                             state=dict(stamp_s=time.time(), **STATE))))
    assert h.spin_until(lambda: any(m.get("emergency_id") == "eo-ok" for m in h.ranked), 10)
    assert not any(m.get("emergency_id") == "eo-far" for m in h.ranked)
