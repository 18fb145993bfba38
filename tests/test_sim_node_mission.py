"""The simulated autopilot's reading of a MAVLink mission (no ROS, no sockets, no JSBSim)."""
from __future__ import annotations

import math

import pytest
from test_mavlink_mission import HEADING_DEG, make_plan

from aclm_planner.mavlink.mission import (
    FIRST_FLOWN_SEQ,
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_WAYPOINT,
    MissionItem,
    plan_to_mission,
    renumber,
)
from aclm_planner.mavlink.protocol import MAVLINK as M
from aclm_planner.sim.mission_adapter import MissionNotFlyable, mission_to_route, plan_to_route, validate_item


def test_plan_to_route__flies_the_uploaded_items_with_their_speeds_and_fix():
    plan = make_plan()
    items = plan_to_mission(plan)
    route = plan_to_route(plan)
    nav = [it for it in items if it.command in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LAND)]
    assert route.seqs == [it.seq for it in nav]  # item 0 is the origin of the first leg
    assert [(w.lat_deg, w.lon_deg) for w in route.waypoints] == [(it.lat_deg, it.lon_deg) for it in nav]
    assert route.waypoints[1].alt_ft == pytest.approx(items[2].z / 0.3048)
    assert route.threshold.course_deg == pytest.approx(HEADING_DEG)
    assert plan["waypoints"][route.approach_fix_index]["kind"] == "approach_fix"
    # the plan flies 36 m/s from the start and 38 m/s from its waypoint 2 on: DO_CHANGE_SPEED(36)
    # follows item 0, DO_CHANGE_SPEED(38) follows waypoint 2, so the leg 2 -> 3 is the first at 38
    assert route.waypoints[1].airspeed_kt == pytest.approx(36.0 * 3600 / 1852)
    assert route.waypoints[2].airspeed_kt == pytest.approx(36.0 * 3600 / 1852)
    assert route.waypoints[3].airspeed_kt == pytest.approx(38.0 * 3600 / 1852)
    assert route.waypoints[-1].airspeed_kt == pytest.approx(38.0 * 3600 / 1852)


def test_mission_to_route__starts_from_the_current_item():
    items = plan_to_mission(make_plan())
    nav = [it.seq for it in items if it.command in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LAND)]
    route = mission_to_route(items, nav[3])
    assert route.seqs[:2] == nav[2:4]  # origin = the positional item before the current one
    assert mission_to_route(items, FIRST_FLOWN_SEQ).seqs[0] == 0


@pytest.mark.parametrize("item, result", [
    (MissionItem(0, 18, x=388000000, y=-770000000, z=100.0), "MAV_MISSION_UNSUPPORTED"),  # NAV_LOITER_TURNS
    (MissionItem(0, MAV_CMD_NAV_WAYPOINT, frame=6, x=388000000, y=-770000000), "MAV_MISSION_UNSUPPORTED_FRAME"),
    (MissionItem(0, MAV_CMD_NAV_WAYPOINT, x=950000000, y=0), "MAV_MISSION_INVALID_PARAM5_X"),
    (MissionItem(0, MAV_CMD_NAV_WAYPOINT, x=0, y=1900000000), "MAV_MISSION_INVALID_PARAM6_Y"),
    (MissionItem(0, MAV_CMD_NAV_WAYPOINT, x=0, y=0, z=math.nan), "MAV_MISSION_INVALID_PARAM7"),
    (MissionItem(0, MAV_CMD_DO_CHANGE_SPEED, frame=2, param2=500.0), "MAV_MISSION_INVALID_PARAM2"),
    (MissionItem(0, MAV_CMD_DO_CHANGE_SPEED, frame=2, param2=-1.0), "MAV_MISSION_ACCEPTED"),
    (MissionItem(0, 206, frame=2), "MAV_MISSION_ACCEPTED"),  # a DO_ item: accepted, skipped in flight
], ids=["loiter", "relative-frame", "lat", "lon", "nan-alt", "speed", "speed-unchanged", "do-item"])
def test_validate_item__names_the_refusal(item, result):
    assert M.enums["MAV_MISSION_RESULT"][validate_item(item)].name == result


def test_mission_to_route__refuses_missions_it_cannot_fly():
    items = plan_to_mission(make_plan())
    with pytest.raises(MissionNotFlyable, match="NAV_LAND"):
        mission_to_route(items[:-1])
    with pytest.raises(MissionNotFlyable, match="coincide"):
        dup = list(items)
        dup.insert(3, MissionItem(0, MAV_CMD_NAV_WAYPOINT, x=items[2].x, y=items[2].y, z=items[2].z))
        mission_to_route(renumber(dup))
    with pytest.raises(MissionNotFlyable, match="fewer than two"):
        mission_to_route(items[-1:])
    with pytest.raises(MissionNotFlyable, match="empty"):
        mission_to_route([])
