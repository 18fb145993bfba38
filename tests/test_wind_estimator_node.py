"""wind_estimator_node on a real rclpy graph: states with heading give a converged wind/estimate near the true
wind; states without heading give none (and one warning), never a crash."""
from __future__ import annotations

import math
import time

import pytest
from rclpy.parameter import Parameter
from ros_testing import RosHarness

from aclm_msgs_json import encode, make
from aclm_msgs_json.convert import kt_to_mps, mps_to_kt
from aclm_msgs_json.ros.qos import LATCHED_QOS, STATE_QOS

pytestmark = pytest.mark.ros


def _state(heading_deg: float, with_heading: bool = True) -> dict:
    """90 kt TAS on ``heading_deg`` in 15 kt from 250 deg: the ground velocity that gives."""
    to = math.radians(250.0 + 180.0)
    ve = 90.0 * math.sin(math.radians(heading_deg)) + 15.0 * math.sin(to)
    vn = 90.0 * math.cos(math.radians(heading_deg)) + 15.0 * math.cos(to)
    fields = dict(stamp_s=time.time(), lat_deg=38.85, lon_deg=-76.98, alt_msl_m=2000.0,
                  course_deg=math.degrees(math.atan2(ve, vn)) % 360.0, airspeed_mps=kt_to_mps(90.0),
                  ground_speed_mps=kt_to_mps(math.hypot(ve, vn)))
    if with_heading:
        fields["heading_deg"] = heading_deg % 360.0
    return make("aircraft_state", **fields)


@pytest.fixture
def harness():
    from aclm_planner.nodes.wind_estimator_node import WindEstimatorNode

    h = RosHarness()
    h.node = WindEstimatorNode(context=h.context, parameter_overrides=[
        Parameter("publish_period_s", value=0.05), Parameter("min_samples", value=10)])
    h.add(h.node)
    h.estimates = h.record("wind/estimate", LATCHED_QOS, expect="wind_estimate")
    yield h
    h.close()


def test_states_with_heading_give_a_converged_estimate_of_the_true_wind(harness):
    h = harness
    pub = h.publisher("aircraft/state", STATE_QOS)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    # ~36 samples bring the 1-sigma below 2.5 kt; the stream is best effort (depth 5), so under CPU load
    # some states are dropped before the node reads them: keep streaming (a slow turn) until it converges
    for k in range(600):
        pub.publish(encode(_state(2.0 * k)))
        h.spin_for(0.02)
        if h.estimates and h.estimates[-1]["converged"]:
            break
    assert h.spin_until(lambda: h.estimates and h.estimates[-1]["converged"], 10), \
        (h.node.estimator.samples, h.estimates[-1:] if h.estimates else "no estimate")
    last = h.estimates[-1]
    assert mps_to_kt(last["wind"]["speed_mps"]) == pytest.approx(15.0, abs=1.0)
    assert last["wind"]["from_deg"] == pytest.approx(250.0, abs=4.0)
    assert not h.estimates[0]["converged"]


def test_states_without_heading_give_no_estimate(harness):
    h = harness
    pub = h.publisher("aircraft/state", STATE_QOS)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    for _ in range(10):
        pub.publish(encode(_state(0.0, with_heading=False)))
        h.spin_for(0.02)
    h.spin_for(0.3)
    # this node published nothing (the recorder may still hold a latched estimate of the previous test's node)
    assert h.node.published == 0 and h.node.estimator.samples == 0
