"""Hostile JSON on every subscribed topic of the running suite (separate processes) kills no node.

Issue 12: a >4300-digit integer, a lone surrogate or ~1000-deep nesting on ``aircraft/state``,
``emergency``, ``airspace/cost_query`` or ``plan`` used to end a node with a traceback out of
``executor.spin()``, and ``aclm_bringup`` then stopped the rest. Each case publishes one payload
and then checks that all four subscribing nodes still answer, and that no node process exited
(a respawn would hide a death from the probes, so the bring-up log is checked too).
"""
from __future__ import annotations

import socket
import time
import uuid

import pytest
from hostile_payloads import CLASSES, TOPICS, payloads
from msg_samples import sample
from ros_testing import RosHarness, start_bringup, stop_bringup
from std_msgs.msg import String

from aclm_msgs_json import encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, NODE_STATE_QOS, RELIABLE_QOS, STATE_QOS

pytestmark = [pytest.mark.ros]
QOS = {"aircraft/state": STATE_QOS, "emergency": EMERGENCY_PUB_QOS, "airspace/cost_query": RELIABLE_QOS,
       "plan": LATCHED_QOS}
STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def suite():
    ns = f"/aclm_hostile_{uuid.uuid4().hex[:6]}"
    proc, log = start_bringup(ns, "--set", f"mavlink_bridge_node.connection_url=udpout:127.0.0.1:{_free_udp_port()}",
                              "--set", "site_selection_node.throttle_period_s=0.2")
    h = RosHarness()
    try:  # a suite that failed to come up is stopped too: it would load every test after it
        h.ns, h.proc, h.log = ns, proc, log
        h.status = h.record(f"{ns}/plan/status", RELIABLE_QOS, expect="plan_status")
        h.sites = h.record(f"{ns}/sites/ranked", LATCHED_QOS, expect="ranked_sites")
        h.replies = h.record(f"{ns}/airspace/cost_reply", RELIABLE_QOS, expect="airspace_cost_reply")
        h.handoff = h.record(f"{ns}/handoff/status", RELIABLE_QOS, expect="handoff_status")
        h.pubs = {t: h.publisher(f"{ns}/{t}", QOS[t]) for t in TOPICS}
        h.node_states = {t: h.record(f"{ns}/{t}", NODE_STATE_QOS, expect="node_state")
                         for t in ("planner/state", "site_selection/state", "airspace/state", "handoff/state")}
        counts = {"aircraft/state": 2, "emergency": 2, "airspace/cost_query": 1, "plan": 1}
        up = h.spin_until(lambda: all(h.pubs[t].get_subscription_count() >= n for t, n in counts.items()), 90)
        assert up, "suite did not come up:\n" + "".join(log[-50:])
        # every node's latched */state says when it is ready, whenever this probe joins
        ready = h.spin_until(lambda: all(h.node_states[t] and h.node_states[t][-1]["ready"] for t in h.node_states),
                             120)
        assert ready, "suite never became ready:\n" + "".join(log[-50:])
        assert not _alive(h, "warmup", 30), "suite never answered:\n" + "".join(log[-50:])
        yield h
    finally:
        h.close()
        stop_bringup(proc)


def _alive(h, tag: str, timeout_s: float = 30.0) -> list[str]:
    """Names of the nodes that did NOT answer a probe within ``timeout_s`` (empty = all alive)."""
    eid, rid, pid = f"probe-e-{tag}", f"probe-q-{tag}", f"probe-p-{tag}"
    n_sites = len(h.sites)
    # planner: an emergency outside the region is answered at once with a failed status
    h.pubs["emergency"].publish(encode(make("emergency", stamp_s=time.time(), emergency_id=eid, kind="engine_out",
                                            state=dict(stamp_s=time.time(), **{**STATE, "lat_deg": 10.0}))))
    h.pubs["airspace/cost_query"].publish(encode(make("airspace_cost_query", request_id=rid,
                                                      points=[[38.85, -77.04, 300.0]])))
    plan = sample("landing_plan")
    plan.update(plan_id=pid, emergency_id=pid, provisional=False, stamp_s=time.time())  # a new plan, not a latched one
    plan["validity"]["valid"] = False
    h.pubs["plan"].publish(encode(plan))
    answered: dict[str, bool] = {}

    def check() -> bool:
        if n_sites == len(h.sites):  # site selection re-ranks on the state stream
            h.pubs["aircraft/state"].publish(encode(make("aircraft_state", stamp_s=time.time(), **STATE)))
        answered["planner"] = any(s.get("emergency_id") == eid for s in h.status)
        answered["site_selection"] = len(h.sites) > n_sites
        answered["airspace"] = any(r["request_id"] == rid for r in h.replies)
        answered["mavlink_bridge"] = any(s.get("plan_id") == pid for s in h.handoff)
        return all(answered.values())

    h.spin_until(check, timeout_s)
    return [name for name, ok in answered.items() if not ok] if not check() else []


@pytest.mark.parametrize("payload_class", CLASSES)
@pytest.mark.parametrize("topic", sorted(TOPICS))
def test_hostile_payload_kills_no_node(suite, topic, payload_class):
    h = suite
    assert h.proc.poll() is None, "the suite is not running:\n" + "".join(h.log[-40:])
    n_log = len(h.log)
    text = payloads(TOPICS[topic])[payload_class]
    for _ in range(2):  # best-effort state topic: send twice
        h.pubs[topic].publish(String(data=text))
    h.spin_for(0.3)
    silent = _alive(h, f"{topic.replace('/', '_')}-{payload_class}")
    died = [line for line in h.log[n_log:] if "exited with" in line or "Traceback" in line]
    assert not died, "".join(h.log[n_log:])[-4000:]
    assert not silent, f"no answer from {silent} after {payload_class} on {topic}:\n" + "".join(h.log[-40:])
