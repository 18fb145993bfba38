"""planner_node (lifecycle) on a real rclpy graph: warm-up, provisional then final plan, errors, supersede, fuzz."""
from __future__ import annotations

import json
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ros_testing import SHIPPED_STATE, planner_harness
from std_msgs.msg import String

from aclm_msgs_json import PlanErrorCode, encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, RELIABLE_QOS, STATE_QOS

pytestmark = pytest.mark.ros

STATE = SHIPPED_STATE


@pytest.fixture(scope="module")
def harness():
    h = planner_harness()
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
    assert h.wait_final_plan("eo-main", 30)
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
    assert h.wait_final_plan("eo-second", 30)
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
    assert h.wait_final_plan("eo-after-bad", 30), [(s.get("emergency_id"), s["phase"], s["error_msg"][:160])
                                                   for s in h.status[n_before:]]


def _site_choice(choice_id, airport, runway, eid="eo-choice"):
    return encode(make("plan_choice", stamp_s=time.time(), choice_id=choice_id, emergency_id=eid,
                       plan_id=f"{eid}.final", option="site", site={"airport_ident": airport, "runway": runway},
                       chooser="test"))


def test_a_site_choice_is_planned_to_that_site_only_and_bad_ones_are_refused(harness):
    h = harness
    pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
    choices = h.publisher("plan/choice", RELIABLE_QOS)
    states = h.publisher("aircraft/state", STATE_QOS)
    assert h.spin_until(lambda: choices.get_subscription_count() > 0, 10)
    pub.publish(_emergency("eo-choice"))
    assert h.spin_until(lambda: any(p["plan_id"] == "eo-choice.final" for p in h.plans), 30)
    final = next(p for p in h.plans if p["plan_id"] == "eo-choice.final")
    other = ("KDCA", "33") if final["site"]["runway"] != "33" else ("KDCA", "22")
    states.publish(encode(make("aircraft_state", stamp_s=time.time(), **STATE)))
    h.spin_until(lambda: False, 0.5)  # the state reaches the planner
    n_plans = len(h.plans)
    choices.publish(_site_choice("c1", *other))
    assert h.spin_until(lambda: any(p["plan_id"] == "eo-choice.site.c1" for p in h.plans), 30), \
        _statuses(h, "eo-choice")
    site_plan = next(p for p in h.plans if p["plan_id"] == "eo-choice.site.c1")
    assert (site_plan["site"]["airport_ident"], site_plan["site"]["runway"]) == other
    assert not site_plan["provisional"] and site_plan["validity"]["valid"]
    assert all(not p["provisional"] for p in h.plans[n_plans:]), "a site choice publishes no provisional plans"
    for cid, airport, runway, eid, code in (("c2", "KXXX", "01", "eo-choice", PlanErrorCode.CHOICE_SITE_NOT_REACHABLE),
                                            ("c3", "KDCA", "33", "eo-other", PlanErrorCode.CHOICE_UNKNOWN_PLAN)):
        choices.publish(_site_choice(cid, airport, runway, eid))
        assert h.spin_until(lambda c=cid, e=eid: any(s["phase"] == "failed" and s.get("plan_id") == f"{e}.site.{c}"
                                                     for s in h.status), 10)
        failed = next(s for s in h.status if s.get("plan_id") == f"{eid}.site.{cid}")
        assert failed["error_code"] == code, failed
    assert not any(".site.c2" in p["plan_id"] or ".site.c3" in p["plan_id"] for p in h.plans)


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
