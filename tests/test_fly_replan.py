"""The flyable study's row 3 in small: planned 7 kt @ 290, flown in 15 kt @ 250 with moderate turbulence.

One case, flown with replanning on: the wind estimate converges, the monitor replans from the current
state, and the aircraft crosses the runway threshold in the air (a touchdown short never counts).
The planner is single-shot (first search plan), which makes its plans independent of the machine's
load; the case (Halton state 5 of seed 0, to KCGS 15) touches down short with replanning off
(checked when the test was written, single-shot planner) and reaches the threshold with it.
"""
from __future__ import annotations

import pytest

try:
    from aclm_airspace.scenario import DC_MANIFEST

    MISSING = "" if DC_MANIFEST.is_file() else f"embedded 'dc' scenario not built yet ({DC_MANIFEST})"
except ImportError as exc:
    MISSING = f"planner library not importable yet: {exc}"

pytestmark = [pytest.mark.slow, pytest.mark.skipif(bool(MISSING), reason=MISSING or "ok")]

CASE = (5, 38.981587499999996, -77.01425555555555, 4960.0, 7.346938775510203)


def test_row3_case_replans_in_flight_and_reaches_the_threshold():
    import warnings

    from aclm_airspace.scenario import load_scenario
    from aclm_planner.planning.planner import SINGLE_SHOT, Planner
    from aclm_planner.sim.fly_case import FlyConfig, init_planner, plan_and_fly, planning_airframe
    from aclm_planner.sites.runways import SiteDataWarning

    warnings.simplefilter("ignore", SiteDataWarning)
    config = FlyConfig(wind_kt=7.0, wind_from_deg=290.0, actual_wind=(15.0, 250.0), turbulence="moderate",
                       replan=True)
    init_planner(config, Planner(load_scenario("dc"), airframe=planning_airframe(config), anytime=SINGLE_SHOT))
    flight = plan_and_fly(CASE)
    assert not flight.error, flight.error
    done = [r for r in flight.replans if r["ok"]]
    assert done, flight.replans
    assert done[0]["wind_source"] == "estimate" and flight.wind_estimate["converged"]
    assert flight.metrics["reached_threshold"], (flight.metrics, flight.replans)
    assert 0.0 <= flight.metrics["height_over_threshold_ft"] <= 150.0
