"""The flyable study's row 3 in small: planned 7 kt @ 290, flown in 15 kt @ 250 with moderate turbulence.

Three cases (Halton states 5, 35 and 45 of seed 0), flown with replanning on: the wind estimate
converges, the monitor replans from the current state with the sink margin the flight has
measured (a ladder from up to 0.45: the air is rough), and the aircraft crosses the runway
threshold in the air (a touchdown short never
counts). The planner is single-shot (first search plan), which makes its plans independent of
the machine's load. In the 60-case study (docs/benchmarks/flyable, flyable2) all three touch down
short with replanning off and reach the threshold with it.
"""
from __future__ import annotations

import pytest

try:
    from aclm_airspace.scenario import DC_MANIFEST

    MISSING = "" if DC_MANIFEST.is_file() else f"embedded 'dc' scenario not built yet ({DC_MANIFEST})"
except ImportError as exc:
    MISSING = f"planner library not importable yet: {exc}"

pytestmark = pytest.mark.skipif(bool(MISSING), reason=MISSING or "ok")  # ~15 s: not marked slow

CASES = [(5, 38.981587499999996, -77.01425555555555, 4960.0, 7.346938775510203),
         (35, 38.6749546875, -76.9787975308642, 4744.0, 155.33527696793),
         (45, 38.71243203125, -77.17128395061728, 4024.0, 170.0291545189504)]


@pytest.fixture(scope="module")
def row3_flights():
    import warnings

    from aclm_airspace.scenario import load_scenario
    from aclm_planner.planning.planner import SINGLE_SHOT, Planner
    from aclm_planner.sim.fly_case import FlyConfig, init_planner, plan_and_fly, planning_airframe
    from aclm_planner.sites.runways import SiteDataWarning

    warnings.simplefilter("ignore", SiteDataWarning)
    config = FlyConfig(wind_kt=7.0, wind_from_deg=290.0, actual_wind=(15.0, 250.0), turbulence="moderate",
                       replan=True)
    init_planner(config, Planner(load_scenario("dc"), airframe=planning_airframe(config), anytime=SINGLE_SHOT))
    return [plan_and_fly(case) for case in CASES]


@pytest.mark.parametrize("k", range(len(CASES)))
def test_row3_case_replans_in_flight_and_reaches_the_threshold(row3_flights, k):
    flight = row3_flights[k]
    assert not flight.error, flight.error
    done = [r for r in flight.replans if r["ok"]]
    assert done, flight.replans
    assert done[0]["wind_source"] == "estimate" and flight.wind_estimate["converged"]
    # moderate turbulence is rough air (GustMeter): every replan's ladder starts between the smooth
    # ladder's 0.29 and the rough one's 0.45 (margin_ladder_for: by the height above the threshold)
    assert all(r["rough_air"] and r["gust_spread_fps"] > 8.0 for r in flight.replans), flight.replans
    assert all(0.0 <= r["sink_margin"] <= 0.45 for r in done)  # the replan's margin, from the ladder
    assert all(0.29 <= r["margins_tried"][0] <= 0.45 and r["margins_tried"][-1] == r["sink_margin"]
               and r["margins_tried"] == sorted(r["margins_tried"], reverse=True) for r in flight.replans)
    assert flight.sink_excess["model_ft"] > 1000.0  # the sink excess was measured over the glide
    assert flight.metrics["reached_threshold"], (flight.metrics, flight.replans)
    assert 0.0 <= flight.metrics["height_over_threshold_ft"] <= 200.0
