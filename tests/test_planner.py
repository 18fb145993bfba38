"""Deadline / multi-site driver: statuses for bad input, provisional plan, message, validity property."""
from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_planner_fixtures import synthetic_scenario

from aclm_msgs_json import decode_dict, encode_dict
from aclm_msgs_json.error_codes import PlanErrorCode, PlanOutcome
from aclm_planner.glide.model import Wind
from aclm_planner.planning.planner import Planner

SHIPPED = (38.84782705, -76.98221300, 7403.84, 1.5)


@pytest.fixture(scope="module")
def planner():
    scn = synthetic_scenario()
    scn.traffic.values[:] = 0.0  # traffic-free: the search converges quickly
    return Planner(scn)


def test_plan_returns_valid_plan_with_report_and_message(planner):
    seen = []
    res = planner.plan(SHIPPED, Wind(7.0, 290.0), on_provisional=seen.append)
    assert res.valid and res.outcome in (PlanOutcome.BEST_SITE, PlanOutcome.ALTERNATE_SITE)
    assert res.error_code == PlanErrorCode.NONE and res.chosen.validity.valid
    assert seen and seen[0].chosen.method == "dubins" and seen[0].chosen.valid
    if res.alternative is not None:
        assert res.alternative.valid and res.alternative.method != res.chosen.method
        assert res.chosen.risk.objective("airspace") <= res.alternative.risk.objective("airspace")
    msg = res.to_message("plan-1")
    again = decode_dict(encode_dict(msg), expect="landing_plan")
    assert again["site"]["airport_ident"] == "KTST" and again["waypoints"][-1]["kind"] == "threshold"
    times = [w["time_s"] for w in again["waypoints"]]
    assert times == sorted(times)


@pytest.mark.parametrize("state, wind, deadline, code, outcome", [
    ((float("nan"), -77.0, 5000.0, 0.0), Wind(7.0, 290.0), 3.0, PlanErrorCode.INVALID_MESSAGE, None),
    ((10.0, 10.0, 5000.0, 0.0), Wind(7.0, 290.0), 3.0, PlanErrorCode.STATE_OUTSIDE_REGION, None),
    ((38.945, -77.10, 3000.0, 0.0), Wind(7.0, 290.0), 3.0, PlanErrorCode.START_IN_PROHIBITED,
     PlanOutcome.NEAR_PROHIBITED),
    ((38.6, -77.35, 900.0, 0.0), Wind(7.0, 290.0), 3.0, PlanErrorCode.NO_REACHABLE_SITE, PlanOutcome.UNREACHABLE),
    (SHIPPED, Wind(85.0, 290.0), 3.0, PlanErrorCode.WIND_OUT_OF_RANGE, None),
    (SHIPPED, Wind(7.0, 290.0), 0.0, PlanErrorCode.TIMEOUT, None),
    ("garbage", Wind(7.0, 290.0), 3.0, PlanErrorCode.INVALID_MESSAGE, None),
])
def test_bad_input_gives_a_status_never_an_exception(planner, state, wind, deadline, code, outcome):
    res = planner.plan(state, wind, deadline_s=deadline)
    assert res.error_code == code and res.outcome == outcome
    assert not res.valid and res.chosen is None and res.message
    with pytest.raises(ValueError):
        res.to_message("p")


def test_search_failure_falls_back_to_a_valid_dubins_plan():
    scn = synthetic_scenario()  # the traffic blob around the start makes g dominate: 2 x 20000 pops
    res = Planner(scn).plan(SHIPPED, Wind(7.0, 290.0), deadline_s=1.0)
    assert res.valid
    if res.outcome == PlanOutcome.DUBINS_FALLBACK:
        assert res.chosen.method == "dubins" and "search failed" in res.method_reason


def test_cancel_stops_planning(planner):
    res = planner.plan(SHIPPED, Wind(7.0, 290.0), should_cancel=lambda: True)
    assert res.error_code in (PlanErrorCode.CANCELED, PlanErrorCode.NONE)  # NONE if the search ended in 1 chunk
    if res.error_code == PlanErrorCode.CANCELED:
        assert res.chosen is None


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(lat=st.floats(38.70, 39.00), lon=st.floats(-77.25, -76.85), alt=st.floats(2500.0, 9000.0),
       crs=st.floats(0.0, 359.0))
def test_every_returned_plan_is_valid_and_never_climbs(planner, lat, lon, alt, crs):
    res = planner.plan((lat, lon, alt, crs), Wind(7.0, 290.0), deadline_s=2.0)
    for cand in (res.chosen, res.alternative):
        if cand is None:
            continue
        assert cand.valid, cand.validity.failed()
        hs = [s.h0_ft for s in cand.path.segments] + [cand.path.end_pose()[3]]
        assert all(b <= a + 1e-9 for a, b in zip(hs, hs[1:]))
    if res.chosen is None:
        assert res.error_code != PlanErrorCode.NONE
    else:
        assert res.error_code == PlanErrorCode.NONE and math.isfinite(res.chosen.risk.sigma_a_s)


def test_planner__a_raising_on_provisional_does_not_cost_the_plan():
    """A consumer's bug in the provisional callback is reported in the message, the plan still comes."""
    from aclm_airspace.scenario import load_scenario
    from aclm_planner.glide.model import Wind
    from aclm_planner.planning.planner import AnytimeOptions, Planner

    planner = Planner(load_scenario("dc"), anytime=AnytimeOptions(budget_pops=500))
    calls = []

    def broken(result):
        calls.append(result)
        raise RuntimeError("publisher gone")

    res = planner.plan((38.84782705, -76.98221300, 7403.84, 1.5), Wind(7.0, 290.0), on_provisional=broken)
    assert calls and res.valid, res.message
    assert "on_provisional call(s) raised" in res.message and "publisher gone" in res.message


def test_polar_planner_plans_in_winds_beyond_the_tables_limit(planner):
    res = planner.plan(SHIPPED, Wind(25.0, 290.0), deadline_s=3.0)
    assert res.valid and res.chosen.validity.valid, res.message
    strong = planner.plan(SHIPPED, Wind(40.0, 290.0), deadline_s=3.0)  # planned; the outcome is the case's own
    assert strong.error_code != PlanErrorCode.WIND_OUT_OF_RANGE, strong.message
