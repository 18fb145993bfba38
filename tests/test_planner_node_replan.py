"""planner_node with replan_enabled on a real rclpy graph: a state that leaves the published plan's
profile gives a replan from that state, with its reason on plan/status, and a new valid final plan,
planned with the sink margin of the ladder (replan_measured_sink, default on) the state stream fed."""
from __future__ import annotations

import re
import time

import pytest
from ros_testing import SHIPPED_STATE, engine_out_with_final_plan, planner_harness

from aclm_msgs_json import encode, make

pytestmark = pytest.mark.ros

STATE = SHIPPED_STATE


@pytest.fixture(scope="module")
def harness():
    h = planner_harness(replan_enabled=True, replan_min_interval_s=0.5, replan_persist_s=0.5,
                        replan_wait_for_wind_s=0.5, replan_max=1)
    yield h
    h.close()


def test_a_state_below_the_planned_profile_is_replanned_from_with_its_reason(harness):
    h = harness
    states = engine_out_with_final_plan(h, "eo-replan")
    low = dict(STATE, alt_msl_m=STATE["alt_msl_m"] - 100.0)  # 330 ft below the plan at its start
    t_end = time.monotonic() + 15.0  # ends at the replan; a loaded machine delivers states late
    while time.monotonic() < t_end and not any(s.get("emergency_id") == "eo-replan.replan.1" for s in h.status):
        states.publish(encode(make("aircraft_state", stamp_s=time.time(), **low)))
        h.spin_for(0.1)
    assert h.spin_until(lambda: any(p["emergency_id"] == "eo-replan.replan.1" and not p["provisional"]
                                    for p in h.plans), 30), [s["error_msg"] for s in h.status][-5:]
    replan_status = [s for s in h.status if s.get("emergency_id") == "eo-replan.replan.1"]
    assert replan_status[0]["phase"] == "planning"
    assert "replan 1:" in replan_status[0]["error_msg"] and "deviation" in replan_status[0]["error_msg"]
    final = next(p for p in h.plans if p["emergency_id"] == "eo-replan.replan.1" and not p["provisional"])
    assert final["validity"]["valid"]
    assert h.node.get_parameter("replan_measured_sink").value is True
    assert h.node._sink is not None and h.node._sink.estimate().model_ft > 0.0  # fed by aircraft/state
    # the plan and its "final" status travel on different topics: either may arrive first
    finals = lambda: [s for s in h.status if s.get("emergency_id") == "eo-replan.replan.1" and s["phase"] == "final"]  # noqa: E731
    assert h.spin_until(lambda: bool(finals()), 10), [s["error_msg"] for s in h.status][-5:]
    done = finals()[0]
    used = re.search(r"sink margin (0\.\d\d) \(tried \[([^\]]*)\]\)", done["error_msg"])
    assert used, done["error_msg"]  # the margin the replan was planned with, and the ladder above it
    tried = [float(x) for x in used.group(2).split(",")]
    assert tried[0] == 0.29 and float(used.group(1)) == tried[-1] and tried == sorted(tried, reverse=True)
    assert "sink excess" in done["error_msg"]
    assert final["waypoints"][0]["alt_msl_m"] == pytest.approx(low["alt_msl_m"], abs=1.0)  # from the current state
    far = dict(low, alt_msl_m=low["alt_msl_m"] - 100.0)
    for _ in range(20):  # replan_max = 1: no second replan however far the states stay off
        states.publish(encode(make("aircraft_state", stamp_s=time.time(), **far)))
        h.spin_for(0.1)
    assert not any(s.get("emergency_id") == "eo-replan.replan.2" for s in h.status)


def test_deviations_are_timed_on_the_vehicle_clock_when_states_carry_it():
    """A simulator flying 100x faster than the wall clock: its states' vehicle_time_s advance 10 s per
    0.1-s message. A 20-s persistence (and 5-s interval) on that clock passes within a wall second; on
    the wall-clock stamps it would take 20 s."""
    h = planner_harness(replan_enabled=True, replan_min_interval_s=5.0, replan_persist_s=20.0,
                        replan_wait_for_wind_s=5.0, replan_max=1)
    try:
        states = engine_out_with_final_plan(h, "eo-clock")
        low = dict(STATE, alt_msl_m=STATE["alt_msl_m"] - 100.0)
        t0, vehicle_s = time.monotonic(), 1000.0
        while time.monotonic() - t0 < 8.0 and not any(s.get("emergency_id") == "eo-clock.replan.1"
                                                      for s in h.status):
            states.publish(encode(make("aircraft_state", stamp_s=time.time(), vehicle_time_s=vehicle_s, **low)))
            vehicle_s += 10.0
            h.spin_for(0.1)
        took_s = time.monotonic() - t0
        assert any(s.get("emergency_id") == "eo-clock.replan.1" and s["phase"] == "planning" for s in h.status), \
            [s["error_msg"] for s in h.status][-5:]
        assert took_s < 8.0 and vehicle_s - 1000.0 >= 20.0  # 20 s of vehicle time, far less of the wall clock
    finally:
        h.close()
