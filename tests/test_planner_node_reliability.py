"""planner_node under races and faults (issue 12): job identity, codes, late-joiner state, poisoning.

The planner is the real one. Where a test needs the search to finish at a chosen moment, the
real ``Planner.plan`` runs to completion and its return is held until the test releases it
(:class:`HeldPlanner`); nothing about the result is faked.
"""
from __future__ import annotations

import random
import threading
import time

import pytest
from lifecycle_msgs.srv import GetState
from rclpy.parameter import Parameter
from ros_domains import fresh_domain_id
from ros_testing import RosHarness
from std_msgs.msg import String

from aclm_msgs_json import PlanErrorCode, encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, NODE_STATE_QOS, RELIABLE_QOS, STATE_QOS

pytestmark = pytest.mark.ros

STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3,
             wind={"speed_mps": 3.6, "from_deg": 290.0})


class HeldPlanner:
    """Delegates to the real planner; when armed, the next plan's result is held until released."""

    def __init__(self, real) -> None:
        self.real = real
        self._armed = False
        self.computed = threading.Event()
        self.release = threading.Event()

    def arm(self) -> None:
        self.computed.clear()
        self.release.clear()
        self._armed = True

    def __getattr__(self, name):  # everything but plan() is the real planner's (glide, runways, ...)
        return getattr(self.real, name)

    def _hold(self) -> None:
        if self._armed:
            self._armed = False
            self.computed.set()
            self.release.wait(20.0)

    def plan(self, *args, **kwargs):
        result = self.real.plan(*args, **kwargs)
        self._hold()
        return result

    def plan_with_margins(self, *args, **kwargs):  # what planner_node calls (the margins, then plan())
        planned = self.real.plan_with_margins(*args, **kwargs)
        self._hold()
        return planned


def _planner_node(h, **params):
    from aclm_planner.nodes.planner_node import PlannerNode

    overrides = {"scenario": "dc", "airframe": "c182_jsbsim", "deadline_s": 0.3, **params}
    return PlannerNode(context=h.context, parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])


@pytest.fixture(scope="module")
def harness():
    h = RosHarness(domain_id=fresh_domain_id())  # beside the module harness: none of its latched emergencies
    h.status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
    h.plans = h.record("plan", LATCHED_QOS, expect="landing_plan")
    h.node = _planner_node(h)
    h.add(h.node)
    assert h.spin_until(lambda: h.node._active, 90), h.status
    h.held = HeldPlanner(h.node.planner)
    h.node.planner = h.held
    h.epub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    h.spub = h.publisher("aircraft/state", STATE_QOS)
    assert h.spin_until(lambda: h.epub.get_subscription_count() > 0, 10)
    yield h
    h.close()


def _emergency(eid, stamp_s=None, **state):
    now = time.time()
    return encode(make("emergency", stamp_s=now if stamp_s is None else stamp_s, emergency_id=eid,
                       kind="engine_out", state=dict(stamp_s=now, **{**STATE, **state})))


def _statuses(h, eid):
    return [s for s in h.status if s.get("emergency_id") == eid]


def _phases(h, eid):
    return [s["phase"] for s in _statuses(h, eid)]


def test_a_late_subscriber_reads_the_planner_state_and_get_state(harness):
    h = harness
    late: list = []
    h.probe.create_subscription(String, "planner/state", late.append, NODE_STATE_QOS)  # joins after "ready"
    assert h.spin_until(lambda: bool(late), 10), "latched planner/state not delivered to a late joiner"
    from aclm_msgs_json import decode

    state = decode(late[-1], expect="node_state")
    assert state["lifecycle"] == "active" and state["ready"] and state["error_name"] == "NONE"
    client = h.probe.create_client(GetState, "planner/get_state")
    assert client.wait_for_service(timeout_sec=10)
    future = client.call_async(GetState.Request())
    assert h.spin_until(future.done, 10)
    assert future.result().current_state.label == "active"


def test_superseded_job_never_publishes_its_plan_race(harness):
    """A new emergency races a search that is just finishing; 40 times, with jittered timing.

    An iteration whose job ends "failed" instead (seen twice in ~6 loaded full-suite runs, with the
    0.3 s deadline; the statuses say why) does not exercise the race: it is counted, its statuses are
    kept for the message, and at most 4 of 40 may go that way. Every other iteration must keep the
    invariant.
    """
    h = harness
    rng = random.Random(12)
    outcomes = {"superseded": 0, "finished_first": 0}
    not_raced: list = []
    for i in range(40):
        a, b = f"race-a-{i}", f"race-b-{i}"
        h.held.arm()
        h.epub.publish(_emergency(a))
        if not h.spin_until(lambda a=a: h.held.computed.is_set() or "failed" in _phases(h, a), 20):
            raise AssertionError(f"iteration {i}: {a} neither planned nor failed: {_statuses(h, a)}")
        if not h.held.computed.is_set():
            not_raced.append(_statuses(h, a))
            continue
        h.epub.publish(_emergency(b))
        time.sleep(rng.uniform(0.0, 0.004))
        h.held.release.set()
        ended = h.spin_until(lambda b=b: {"final", "failed"} & set(_phases(h, b)), 20)
        assert ended, f"iteration {i}: {b} never ended: {_statuses(h, b)}"
        h.spin_for(0.05)
        a_plans = h.final_plans(a)
        phases = _phases(h, a)
        if "superseded" in phases:
            outcomes["superseded"] += 1
            assert not a_plans, f"iteration {i}: superseded job {a} published its final plan; statuses {phases}"
            assert "final" not in phases
        else:
            outcomes["finished_first"] += 1
            assert "final" in phases
            assert h.wait_final_plan(a, 5), _statuses(h, a)
        if "final" not in _phases(h, b):
            not_raced.append(_statuses(h, b))
            continue
        assert h.spin_until(lambda b=b: any(p["emergency_id"] == b for p in h.plans), 5), _statuses(h, b)
        own = [p for p in h.plans if p["emergency_id"].startswith("race-")]
        assert own[-1]["emergency_id"] == b, "the latched plan must be the newest emergency's"
    assert len(not_raced) <= 4, not_raced
    assert outcomes["superseded"] > 0, outcomes  # the race was actually run both ways


def test_deactivate_cancels_the_job_with_canceled(harness):
    h = harness
    h.held.arm()
    h.epub.publish(_emergency("eo-deact"))
    assert h.spin_until(h.held.computed.is_set, 20)
    h.node.trigger_deactivate()
    h.held.release.set()
    assert h.spin_until(lambda: "canceled" in _phases(h, "eo-deact"), 10), _phases(h, "eo-deact")
    canceled = next(s for s in _statuses(h, "eo-deact") if s["phase"] == "canceled")
    assert canceled["error_code"] == PlanErrorCode.CANCELED
    h.spin_for(0.3)
    assert "final" not in _phases(h, "eo-deact")
    assert not h.final_plans("eo-deact")
    assert h.node.state.current["lifecycle"] == "inactive" and not h.node.state.current["ready"]
    h.node.trigger_activate()
    assert h.node.state.current["ready"]


def test_future_stamped_state_does_not_poison_the_stream(harness):
    h = harness
    now = time.time()
    for stamp in (1e308, now + 1e6):
        h.spub.publish(encode(make("aircraft_state", **{**STATE, "stamp_s": stamp})))
    h.spin_for(0.2)
    real = encode(make("aircraft_state", **{**STATE, "stamp_s": time.time(), "alt_msl_m": 2000.0}))
    h.spub.publish(real)
    assert h.spin_until(lambda: (h.node._states.latest()[0] or {}).get("alt_msl_m") == 2000.0, 5), \
        h.node._states.latest()
    assert h.node._states.latest()[0]["stamp_s"] < now + 10


@pytest.mark.parametrize("stamp", [1e12, 1e308])
@pytest.mark.parametrize("where", ["emergency", "state"])
def test_future_stamped_emergency_is_refused(harness, stamp, where):
    h = harness
    eid = f"eo-future-{where}-{int(stamp > 1e100)}"
    if where == "emergency":
        h.epub.publish(_emergency(eid, stamp_s=stamp))
    else:
        h.epub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id=eid, kind="engine_out",
                                   state=dict(STATE, stamp_s=stamp))))
    assert h.spin_until(lambda: "failed" in _phases(h, eid), 10), _phases(h, eid)
    failed = next(s for s in _statuses(h, eid) if s["phase"] == "failed")
    assert failed["error_code"] == PlanErrorCode.INVALID_MESSAGE and "future" in failed["error_msg"]
    assert "planning" not in _phases(h, eid)


def test_duplicate_emergency_is_planned_once(harness):
    h = harness
    msg = _emergency("eo-dup")
    h.epub.publish(msg)
    h.epub.publish(msg)
    assert h.spin_until(lambda: "final" in _phases(h, "eo-dup"), 20)
    h.spin_for(0.5)
    assert _phases(h, "eo-dup").count("planning") == 1 and "superseded" not in _phases(h, "eo-dup")


def test_stale_stream_warning_clears_when_the_stream_recovers(harness):
    h = harness
    h.spub.publish(encode(make("aircraft_state", **{**STATE, "stamp_s": time.time()})))
    assert h.spin_until(lambda: "stale" in h.node.diag.message or "deadline" in h.node.diag.message,
                        h.node.stale_state_s + 5), h.node.diag.message
    assert h.node.diag.level == "warn"
    h.spub.publish(encode(make("aircraft_state", **{**STATE, "stamp_s": time.time()})))
    assert h.spin_until(lambda: "stale" not in h.node.diag.message and "deadline" not in h.node.diag.message, 5)
    assert h.node.diag.level == "ok", h.node.diag.message
    assert "missed_deadlines" not in h.node.diag.values


def test_shutdown_cancels_the_job_with_canceled():
    h = RosHarness(domain_id=fresh_domain_id())  # beside the module harness: none of its latched emergencies
    try:
        h.status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
        node = _planner_node(h)
        h.add(node)
        assert h.spin_until(lambda: node._active, 90)
        held = HeldPlanner(node.planner)
        node.planner = held
        pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
        held.arm()
        pub.publish(_emergency("eo-shutdown"))
        assert h.spin_until(held.computed.is_set, 20)
        node.trigger_shutdown()
        held.release.set()
        assert h.spin_until(lambda: "canceled" in _phases(h, "eo-shutdown"), 10), _phases(h, "eo-shutdown")
        assert next(s for s in _statuses(h, "eo-shutdown") if s["phase"] == "canceled")["error_code"] == \
            PlanErrorCode.CANCELED
        assert node.state.current["lifecycle"] == "finalized"
    finally:
        h.close()


def test_failed_configure_reports_scenario_not_loaded(tmp_path):
    h = RosHarness(domain_id=fresh_domain_id())  # beside the module harness: none of its latched emergencies
    try:
        h.status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
        node = _planner_node(h, scenario=str(tmp_path / "no_such_scenario.yaml"))
        h.add(node)
        # the configure failure's own status (a stray latched message of an earlier test in this
        # ROS domain may add other "failed" statuses: a malformed or future-stamped emergency)
        def configure_failed(s):
            return s["phase"] == "failed" and s["error_msg"].startswith("configure failed")

        assert h.spin_until(lambda: any(configure_failed(s) for s in h.status), 60), h.status
        failed = next(s for s in h.status if configure_failed(s))
        assert failed["error_code"] == PlanErrorCode.SCENARIO_NOT_LOADED, failed
        assert node.state.current["lifecycle"] == "unconfigured"
        assert node.state.current["error_name"] == "SCENARIO_NOT_LOADED"
    finally:
        h.close()


def test_emergency_declared_long_ago_is_not_planned(harness):
    """A latched emergency re-delivered long after (a planner started much later) is not planned."""
    h = harness
    old = time.time() - h.node.emergency_max_age_s - 60.0
    h.epub.publish(_emergency("eo-ancient", stamp_s=old))
    assert h.spin_until(lambda: "failed" in _phases(h, "eo-ancient"), 10)
    failed = next(s for s in _statuses(h, "eo-ancient") if s["phase"] == "failed")
    assert failed["error_code"] == PlanErrorCode.STALE_STATE and "declared" in failed["error_msg"]


def test_emergency_received_before_activation_is_planned_once_active():
    """A restarted planner gets the latched emergency while it is still warming up: it must plan
    it when it becomes active, not drop it with NOT_READY."""
    h = RosHarness(domain_id=fresh_domain_id())  # beside the module harness: none of its latched emergencies
    try:
        h.status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
        h.plans = h.record("plan", LATCHED_QOS, expect="landing_plan")
        node = _planner_node(h, autostart=False)
        h.add(node)
        pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
        spub = h.publisher("aircraft/state", STATE_QOS)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
        pub.publish(_emergency("eo-early"))
        assert h.spin_until(lambda: "warming_up" in _phases(h, "eo-early"), 10), _phases(h, "eo-early")
        spub.publish(encode(make("aircraft_state", **{**STATE, "stamp_s": time.time()})))
        h.spin_for(0.2)
        node.trigger_configure()
        spub.publish(encode(make("aircraft_state", **{**STATE, "stamp_s": time.time()})))
        h.spin_for(0.2)
        node.trigger_activate()
        assert h.spin_until(lambda: "final" in _phases(h, "eo-early"), 30), _phases(h, "eo-early")
        assert h.wait_final_plan("eo-early", 10), _statuses(h, "eo-early")
    finally:
        h.close()
