"""airspace_node on a real rclpy graph: correlated cost replies, latched markers and summary, bad queries."""
from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.parameter import Parameter
from ros_testing import RosHarness
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from aclm_airspace.scenario import PROVENANCES
from aclm_msgs_json import PlanErrorCode, encode, make
from aclm_msgs_json.ros.qos import LATCHED_QOS, RELIABLE_QOS

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def harness():
    from aclm_airspace.nodes.airspace_node import AirspaceNode

    h = RosHarness()
    node = AirspaceNode(context=h.context, parameter_overrides=[Parameter("scenario", value="dc")])
    h.add(node)
    h.node = node
    h.replies = h.record("airspace/cost_reply", RELIABLE_QOS, expect="airspace_cost_reply")
    yield h
    h.close()


def _reply_for(h, request_id):
    return next((r for r in h.replies if r["request_id"] == request_id), None)


def test_cost_reply_matches_the_library_and_is_correlated(harness):
    h = harness
    points = [[38.85, -77.04, 150.0], [38.89, -77.036, 300.0], [39.3, -76.5, 2500.0], [10.0, 10.0, 100.0]]
    query = make("airspace_cost_query", request_id="q-match", points=points)
    pub = h.publisher("airspace/cost_query", RELIABLE_QOS)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    pub.publish(encode(query))
    assert h.spin_until(lambda: _reply_for(h, "q-match") is not None, 10)
    reply = _reply_for(h, "q-match")
    assert reply["ok"] and reply["error_code"] == 0
    p = np.array(points)
    expected = h.node.scenario.point_cost(p[:, 0], p[:, 1], p[:, 2] / 0.3048)
    np.testing.assert_allclose(reply["g_a"], expected.g_a, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(reply["eta"], expected.eta, rtol=1e-6, atol=1e-9)
    assert reply["in_nofly"] == [bool(v) for v in expected.in_nofly]
    assert reply["in_region"][3] is False  # far outside the region: documented outside value


def test_markers_and_summary_are_latched_for_late_joiners(harness):
    h = harness
    markers = []
    h.probe.create_subscription(MarkerArray, "airspace/markers", markers.append, LATCHED_QOS)
    summary = h.record("airspace/summary", LATCHED_QOS, expect="airspace_summary")
    assert h.spin_until(lambda: markers and summary, 10)
    namespaces = {m.ns for m in markers[0].markers}
    assert {"nofly", "corridors"} <= namespaces
    assert len([m for m in markers[0].markers if m.ns == "nofly"]) == len(h.node.scenario.nofly)
    provenances = {layer["provenance"] for layer in summary[0]["layers"]}
    assert provenances <= set(PROVENANCES) and provenances


def test_malformed_query_with_request_id_gets_an_error_reply(harness):
    h = harness
    pub = h.publisher("airspace/cost_query", RELIABLE_QOS)
    bad = {"schema": "aclm/airspace_cost_query/v1", "request_id": "q-bad", "points": [[95.0, 0.0, 0.0]]}
    pub.publish(String(data=json.dumps(bad)))
    too_many = {"schema": "aclm/airspace_cost_query/v1", "request_id": "q-big", "points": [[38.8, -77.0, 0.0]] * 10001}
    pub.publish(String(data=json.dumps(too_many)))
    assert h.spin_until(lambda: _reply_for(h, "q-bad") and _reply_for(h, "q-big"), 10)
    assert _reply_for(h, "q-bad")["ok"] is False
    assert "$.points[0][0]" in _reply_for(h, "q-bad")["error_msg"]
    assert _reply_for(h, "q-big")["error_code"] == PlanErrorCode.QUERY_TOO_LARGE


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(junk=st.one_of(
    st.text(max_size=100),
    st.dictionaries(st.sampled_from(["schema", "request_id", "points", "x"]),
                    st.one_of(st.none(), st.integers(), st.floats(allow_nan=True), st.text(max_size=8),
                              st.lists(st.lists(st.floats(allow_nan=True), max_size=4), max_size=4)),
                    max_size=4).map(json.dumps),
))
def test_fuzzed_queries_never_stop_the_node(harness, junk):
    h = harness
    pub = h.publisher("airspace/cost_query", RELIABLE_QOS)
    pub.publish(String(data=junk))
    rid = f"alive-{abs(hash(junk)) % 10**9}"
    pub.publish(encode(make("airspace_cost_query", request_id=rid, points=[[38.85, -77.04, 100.0]])))
    assert h.spin_until(lambda: _reply_for(h, rid) is not None, 5)
