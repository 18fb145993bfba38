"""planner_node's ``first_plan_sink_margin``: with 'ladder' an emergency's first final plan is made
with the largest sink margin of the ladder with which a site is reachable, and its final status says
which margins were tried; the provisional Dubins plan still comes first. A value outside the two
choices is refused when the node is made. In rough air (the state stream before the emergency) the
ladder starts at 0.45."""
from __future__ import annotations

import re
import time

import pytest
from ros_testing import SHIPPED_STATE, planner_harness

from aclm_msgs_json import encode, make
from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, STATE_QOS

pytestmark = pytest.mark.ros


def test_ladder__first_final_plan_names_the_margin_it_was_planned_with():
    h = planner_harness(first_plan_sink_margin="ladder")
    try:
        pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
        pub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id="eo-ladder", kind="engine_out",
                                state=dict(stamp_s=time.time(), **SHIPPED_STATE))))
        assert h.wait_final_plan("eo-ladder", 30)
        plans = [p for p in h.plans if p["emergency_id"] == "eo-ladder"]
        assert plans[0]["provisional"] and plans[0]["method"] == "dubins"
        assert plans[-1]["validity"]["valid"]
        finals = lambda: [s for s in h.status if s.get("emergency_id") == "eo-ladder" and s["phase"] == "final"]  # noqa: E731
        assert h.spin_until(lambda: bool(finals()), 10)  # the plan and its status: different topics
        final = finals()[0]
        used = re.search(r"sink margin (0\.\d\d) \(tried \[([^\]]*)\]\)", final["error_msg"])
        assert used, final["error_msg"]
        tried = [float(x) for x in used.group(2).split(",")]
        # 7404 ft near KDCA (the shipped case): the largest margin of the ladder already reaches a site
        assert tried == [0.29] and float(used.group(1)) == 0.29
    finally:
        h.close()


def test_ladder__in_rough_air_the_first_plan_starts_from_the_rough_air_ladder():
    import numpy as np

    h = planner_harness(first_plan_sink_margin="ladder")
    try:
        pub = h.publisher("emergency", EMERGENCY_PUB_QOS)
        states = h.publisher("aircraft/state", STATE_QOS)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0 and states.get_subscription_count() > 0, 10)
        rng = np.random.default_rng(1)
        t_end = time.monotonic() + 30.0
        # cruise before the failure, the height jumping +-1 m every 0.1 s, until the node has 30 rates: best-effort
        # states published before its reader matched the writer are lost (a loaded CI run saw 3 of 40 arrive)
        while time.monotonic() < t_end and h.node._gusts.reading().samples < 30:
            states.publish(encode(make("aircraft_state", stamp_s=time.time(), **dict(
                SHIPPED_STATE, alt_msl_m=SHIPPED_STATE["alt_msl_m"] + float(rng.normal(0.0, 1.0))))))
            h.spin_for(0.1)
        assert h.node._gusts.reading().rough, h.node._gusts.reading()
        pub.publish(encode(make("emergency", stamp_s=time.time(), emergency_id="eo-rough-first", kind="engine_out",
                                state=dict(stamp_s=time.time(), **SHIPPED_STATE))))
        assert h.wait_final_plan("eo-rough-first", 30)
        finals = lambda: [s for s in h.status if s.get("emergency_id") == "eo-rough-first" and s["phase"] == "final"]  # noqa: E731
        assert h.spin_until(lambda: bool(finals()), 10)
        final = finals()[0]
        used = re.search(r"sink margin (0\.\d\d) \(tried \[([^\]]*)\]\)", final["error_msg"])
        assert used, final["error_msg"]
        tried = [float(x) for x in used.group(2).split(",")]
        # 7404 ft, more than 6000 ft above every runway of dc: the full rough-air ladder
        assert tried[0] == 0.45 and tried == sorted(tried, reverse=True), tried
        assert "rough air (energy-rate spread" in final["error_msg"], final["error_msg"]
    finally:
        h.close()


def test_unknown_first_plan_margin_is_refused_with_the_choices(context):
    from rclpy.parameter import Parameter

    from aclm_planner.nodes.planner_node import PlannerNode

    with pytest.raises(ValueError, match=r"first_plan_sink_margin must be one of \('airframe', 'ladder'\)"):
        PlannerNode(context=context, parameter_overrides=[Parameter("first_plan_sink_margin", value="high")])
