"""planner_node with a route's coverage table: the nearest sample's site is tried first, the prior is reported.

The table is written here with one reachable sample at the emergency's position whose site is
the live ranking's *second* site, so the prior disagrees with the live ranking: the final
status must say so (site_prior.agreed false, reachable true), and the final plan is still a
validated live plan. A table that cannot be read fails the configure transition with a clear
status instead of planning without the prior the operator asked for.
"""
from __future__ import annotations

import time

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from rclpy.parameter import Parameter
from ros_testing import RosHarness

from aclm_msgs_json import PlanErrorCode, encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, RELIABLE_QOS

pytestmark = pytest.mark.ros

STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3,
             wind={"speed_mps": 3.6, "from_deg": 290.0})


def _live_ranking():
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.aircraft import load_airframe
    from aclm_planner.glide.model import GlideModel, Wind
    from aclm_planner.planning.planner import _default_runways
    from aclm_planner.sites.selection import rank_sites

    scn = load_scenario("dc")
    glide = GlideModel(load_airframe("c182_jsbsim"), Wind(3.6 * 3600 / 1852, 290.0))
    return rank_sites(STATE["lat_deg"], STATE["lon_deg"], STATE["alt_msl_m"] / 0.3048, glide,
                      _default_runways(scn), course_deg=STATE["course_deg"], region=scn.region).ranked


def _node(h, table: str):
    from aclm_planner.nodes.planner_node import PlannerNode

    node = PlannerNode(context=h.context, parameter_overrides=[
        Parameter("scenario", value="dc"), Parameter("airframe", value="c182_jsbsim"),
        Parameter("deadline_s", value=2.0), Parameter("coverage_table", value=table)])
    h.add(node)
    return node


def test_coverage_prior_is_tried_first_and_its_disagreement_reported(tmp_path):
    ranked = _live_ranking()
    assert len(ranked) >= 2
    prior_site = ranked[1].label
    table = tmp_path / "route.parquet"
    pq.write_table(pa.table({"sample": [0, 1], "lat_deg": [STATE["lat_deg"], 38.5],
                             "lon_deg": [STATE["lon_deg"], -77.5], "alt_ft": [7400.0, 4500.0],
                             "reachable": [True, True], "site_label": [prior_site, ranked[0].label]}), table)
    h = RosHarness()
    try:
        h.status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
        h.plans = h.record("plan", LATCHED_QOS, expect="landing_plan")
        _node(h, str(table))
        assert h.spin_until(lambda: any(s["phase"] == "ready" for s in h.status), 60), h.status
        pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
        pub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id="eo-prior", kind="engine_out",
                                state=dict(stamp_s=time.time(), **STATE))))
        assert h.spin_until(lambda: any(s.get("emergency_id") == "eo-prior" and s["phase"] == "final"
                                        for s in h.status), 30), h.status
        final = next(s for s in h.status if s.get("emergency_id") == "eo-prior" and s["phase"] == "final")
        prior = final["site_prior"]
        assert prior["site"] == prior_site and prior["sample"] == 0 and prior["distance_nm"] < 0.01
        assert prior["reachable"] is True and prior["agreed"] is False and prior["live_best"] == ranked[0].label
        plan = next(p for p in h.plans if p["emergency_id"] == "eo-prior" and not p["provisional"])
        assert plan["validity"]["valid"]
        assert prior["chosen"] == f"{plan['site']['airport_ident']} {plan['site']['runway']}"
    finally:
        h.close()


def test_unreadable_coverage_table_fails_configure_with_a_clear_status(tmp_path):
    h = RosHarness()
    try:
        h.status = h.record("plan/status", RELIABLE_QOS, expect="plan_status")
        _node(h, str(tmp_path / "missing.parquet"))
        # the configure failure's own status (a stray latched message of an earlier test in this
        # ROS domain may add other "failed" statuses: a malformed or future-stamped emergency)
        def configure_failed(s):
            return s["phase"] == "failed" and s["error_msg"].startswith("configure failed")

        assert h.spin_until(lambda: any(configure_failed(s) for s in h.status), 60), h.status
        failed = next(s for s in h.status if configure_failed(s))
        assert failed["error_code"] == PlanErrorCode.SCENARIO_NOT_LOADED
        assert "coverage table" in failed["error_msg"] and "missing.parquet" in failed["error_msg"]
    finally:
        h.close()


def test_prior_status_is_schema_valid_when_the_planner_stopped_early_or_no_sample_is_near():
    from types import SimpleNamespace

    from aclm_planner.coverage.prior import SitePrior
    from aclm_planner.nodes.planner_node import _prior_status

    early = SimpleNamespace(prior=None, message="no reachable site: nearest KHEF 34R needs 300 ft more")
    for prior in (None, SitePrior("KHEF 34R", 3, 0.4)):
        status = _prior_status(prior, early, 5.0)
        assert status["reachable"] is False and status["agreed"] is False and status["detail"]
        make("plan_status", stamp_s=time.time(), emergency_id="e", phase="failed", error_code=307,
             error_name="NO_REACHABLE_SITE", error_msg="x", site_prior=status)  # raises if the schema refuses it
