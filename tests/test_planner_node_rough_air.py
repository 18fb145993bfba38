"""planner_node on a real rclpy graph: a state stream whose energy height jumps about (rough air,
GustMeter) makes a replan start its sink-margin ladder at 0.45, and its final status says why."""
from __future__ import annotations

import re
import time

import numpy as np
import pytest
from ros_testing import SHIPPED_STATE, engine_out_with_final_plan, planner_harness

from aclm_msgs_json import encode, make

pytestmark = pytest.mark.ros

STATE = SHIPPED_STATE


@pytest.fixture(scope="module")
def harness():
    h = planner_harness(replan_enabled=True, replan_min_interval_s=2.5, replan_persist_s=0.5,
                        replan_wait_for_wind_s=0.5, replan_max=1)
    yield h
    h.close()


def test_a_replan_in_rough_air_tries_the_rough_air_ladder_first(harness):
    h = harness
    states = engine_out_with_final_plan(h, "eo-rough")
    assert h.node._gusts is not None and h.node.get_parameter("rough_air_margin_ladder").value is True
    rng = np.random.default_rng(0)
    t_end = time.monotonic() + 20.0
    while time.monotonic() < t_end and not h.node._gusts.reading().rough:
        # on the plan first, the height jumping +-1 m every 0.1 s, until the gust meter holds its rates:
        # a loaded machine loses the first best-effort states, and a replan must find the air rough
        states.publish(encode(make("aircraft_state", stamp_s=time.time(),
                                   **dict(STATE, alt_msl_m=STATE["alt_msl_m"] + float(rng.normal(0.0, 1.0))))))
        h.spin_for(0.1)
    t_end = time.monotonic() + 20.0  # ends at the replan; a loaded machine delivers states late
    while time.monotonic() < t_end and not any(s.get("emergency_id") == "eo-rough.replan.1" for s in h.status):
        # 330 ft below the plan, the height jumping +-1 m from one 0.1 s sample to the next: rough air
        jitter = float(rng.normal(0.0, 1.0))
        states.publish(encode(make("aircraft_state", stamp_s=time.time(),
                                   **dict(STATE, alt_msl_m=STATE["alt_msl_m"] - 100.0 + jitter))))
        h.spin_for(0.1)
    assert h.node._gusts.reading().rough, h.node._gusts.reading()
    finals = lambda: [s for s in h.status if s.get("emergency_id") == "eo-rough.replan.1" and s["phase"] == "final"]  # noqa: E731
    assert h.spin_until(lambda: bool(finals()), 30), [s["error_msg"] for s in h.status][-5:]
    done = finals()[0]
    used = re.search(r"sink margin (0\.\d\d) \(tried \[([^\]]*)\]\)", done["error_msg"])
    assert used, done["error_msg"]
    tried = [float(x) for x in used.group(2).split(",")]
    assert tried[0] == 0.45 and tried == sorted(tried, reverse=True)
    assert re.search(r"rough air \(energy-rate spread \d+\.\d ft/s\)", done["error_msg"]), done["error_msg"]
