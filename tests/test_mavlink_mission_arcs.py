"""One course change of more than 90 deg between two arc samples terminates (issue 12).

Before the fix ``_arc_chunks`` never advanced on such a piece: 91, 120 and 179 deg looped
forever, appending to a list until the bridge died of MemoryError. Each case runs in a child
process with a time and memory limit, so a regression fails instead of hanging the suite.
"""
from __future__ import annotations

import json
import math
import resource
import subprocess
import sys

import pytest
from test_mavlink_mission import _offset, make_plan

CHILD = """
import json, sys
from aclm_planner.mavlink.mission import fly_by_waypoints, plan_to_mission
plan = json.loads(sys.stdin.read())
wps = [w for w in plan["waypoints"] if w.get("kind") != "threshold"]
out = fly_by_waypoints(wps)
kept = (out[1]["lat_deg"], out[1]["lon_deg"]) == (wps[1]["lat_deg"], wps[1]["lon_deg"])
print(json.dumps({"fly_by": len(out), "items": len(plan_to_mission(plan)), "second_kept": kept}))
"""


def arc_plan(turn_deg: float, radius_m: float = 900.0) -> dict:
    """make_plan() with its first leg replaced by one arc piece turning ``turn_deg`` (right)."""
    plan = make_plan()
    start = plan["waypoints"][0]
    c0 = (plan["waypoints"][1]["course_deg"] - turn_deg) % 360.0
    chord = 2.0 * radius_m * math.sin(math.radians(turn_deg) / 2.0)
    lat, lon = _offset(start["lat_deg"], start["lon_deg"], (c0 + turn_deg / 2.0 + 180.0) % 360.0, chord)
    before = dict(start, lat_deg=lat, lon_deg=lon, alt_msl_m=start["alt_msl_m"] + 30.0, course_deg=c0,
                  kind="start", time_s=0.0)
    first = dict(start, kind="arc")
    plan["waypoints"] = [before, first] + [dict(w, time_s=w["time_s"] + 20.0) for w in plan["waypoints"][1:]]
    return plan


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, 1_500_000_000))


@pytest.mark.parametrize("turn_deg", [45.0, 90.0, 91.0, 120.0, 179.0])
def test_large_single_arc_piece_terminates(turn_deg):
    plan = arc_plan(turn_deg)
    try:
        out = subprocess.run([sys.executable, "-c", CHILD], input=json.dumps(plan), capture_output=True,
                             text=True, timeout=20, preexec_fn=_limits)
    except subprocess.TimeoutExpired:
        pytest.fail(f"plan_to_mission did not return within 20 s for a {turn_deg} deg arc piece (endless loop)")
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout)
    assert 2 <= result["fly_by"] <= len(plan["waypoints"]) and result["items"] >= 3
    if turn_deg > 90.0:
        # the two samples of the big piece stay flown points: no vertex is invented for them
        assert result["second_kept"], result
