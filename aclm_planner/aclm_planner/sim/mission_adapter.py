"""MAVLink mission items -> simulator waypoints: what the simulated autopilot flies.

The simulator's AUTO mode flies a mission exactly as it arrived over MAVLink, and
``aclm-fly`` flies a plan through the same conversion (``plan_to_mission`` then
:func:`mission_to_route`), so what is flown is what would have been uploaded.

Items understood (frames: ``MAV_FRAME_GLOBAL`` (0) or ``MAV_FRAME_GLOBAL_INT`` (5), altitude
``z`` in metres MSL; ``x``/``y`` = latitude/longitude * 1e7, WGS84):

- ``NAV_WAYPOINT`` (16): a fly-by waypoint;
- ``NAV_LAND`` (21): the runway threshold, last positional item; ``param4`` = runway
  heading (deg true) makes the final leg the extended centreline (NaN: fix -> threshold);
- ``DO_CHANGE_SPEED`` (178): ``param1`` 0 (airspeed) with ``param2`` m/s > 0 sets the
  commanded airspeed (treated as KCAS, what the pitch loop holds) of the following legs;
  other speed types or ``param2 = -1`` leave it unchanged;
- ``DO_LAND_START`` (189): marks the next ``NAV_WAYPOINT`` as the approach fix.

Either dialect's layout flies (``aclm_planner.mavlink.mission``): ArduPilot's home placeholder
at seq 0 is only the origin of the first leg when the current item is 1; a PX4 mission has no
such item, so when no positional item precedes the current one the first leg starts at
``origin`` (the aircraft's position when AUTO engages), if given. ``DO_LAND_START`` may be in
a global frame (ArduPilot layout) or in ``MAV_FRAME_MISSION`` without a position (PX4).

Other ``DO_*``/condition items are skipped; other ``NAV_*`` commands (loiters, take-off...)
and relative/terrain frames are refused item by item with a ``MAV_MISSION_RESULT``
(:func:`validate_item`), and a whole mission that cannot be flown (no ``NAV_LAND`` at the
end, fewer than two positional items, coincident points) raises :class:`MissionNotFlyable`.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode
from aclm_planner.mavlink.mission import (
    FIRST_FLOWN_SEQ,
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_DO_LAND_START,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_WAYPOINT,
    MissionItem,
    plan_to_mission,
)
from aclm_planner.mavlink.protocol import MAVLINK
from aclm_planner.sim.guidance import Waypoint, WaypointGuidance
from aclm_planner.units import M_TO_FT, MS_TO_KT

__all__ = ["FlownRoute", "MissionNotFlyable", "mission_to_route", "plan_to_route", "validate_item"]

#: MAV_CMD values 16..95 are navigation commands (MAV_CMD_NAV_LAST = 95).
NAV_LAST = 95
_GLOBAL_FRAMES = (MAVLINK.MAV_FRAME_GLOBAL, MAVLINK.MAV_FRAME_GLOBAL_INT)
_POSITIONAL = (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LAND)
#: Highest airspeed (m/s) a DO_CHANGE_SPEED may command (a C182 never exceeds ~90 m/s).
MAX_SPEED_MPS = 100.0


class MissionNotFlyable(AclmError):
    """The accepted mission cannot be flown; ``reason`` says why."""

    error_code = PlanErrorCode.MISSION_NACK

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True)
class FlownRoute:
    """Simulator waypoints of a mission and where they came from.

    ``waypoints[j]`` came from mission item ``seqs[j]``; ``waypoints[0]`` is the origin of the
    first leg (the positional item before the start item, else the ``origin`` given with
    ``seqs[0]`` = -1, else the start item itself).
    ``approach_fix_index`` is the index in ``waypoints`` of the approach fix (the
    ``NAV_WAYPOINT`` after ``DO_LAND_START``; else the one before the threshold), or None.
    """

    waypoints: list[Waypoint]
    seqs: list[int]
    approach_fix_index: int | None

    @property
    def threshold(self) -> Waypoint:
        return self.waypoints[-1]


def validate_item(item: MissionItem) -> int:
    """``MAV_MISSION_RESULT`` for one received item: 0 (accepted) or the reason it is refused."""
    cmd = int(item.command)
    if cmd in _POSITIONAL:
        if int(item.frame) not in _GLOBAL_FRAMES:
            return MAVLINK.MAV_MISSION_UNSUPPORTED_FRAME
        if not -90.0 <= item.x / 1e7 <= 90.0:
            return MAVLINK.MAV_MISSION_INVALID_PARAM5_X
        if not -180.0 <= item.y / 1e7 <= 180.0:
            return MAVLINK.MAV_MISSION_INVALID_PARAM6_Y
        if not (math.isfinite(item.z) and -500.0 <= item.z <= 20000.0):
            return MAVLINK.MAV_MISSION_INVALID_PARAM7
        return MAVLINK.MAV_MISSION_ACCEPTED
    if cmd == MAV_CMD_DO_CHANGE_SPEED:
        v = float(item.param2)
        if not math.isfinite(v) or (v != -1.0 and not 0.0 < v <= MAX_SPEED_MPS):
            return MAVLINK.MAV_MISSION_INVALID_PARAM2
        return MAVLINK.MAV_MISSION_ACCEPTED
    if cmd <= NAV_LAST:  # a navigation command this glider cannot fly (loiter, take-off...)
        return MAVLINK.MAV_MISSION_UNSUPPORTED
    return MAVLINK.MAV_MISSION_ACCEPTED  # DO_* / condition items: accepted, skipped in flight


def _speed_kt(item: MissionItem) -> float | None:
    if int(item.param1) != 0 or not math.isfinite(item.param2) or item.param2 <= 0.0:
        return None
    return float(item.param2) * MS_TO_KT


def mission_to_route(items: Sequence[MissionItem], start_seq: int = 0, *,
                     origin: Waypoint | None = None) -> FlownRoute:
    """Waypoints to fly from item ``start_seq`` (the current item) to the threshold.

    Parameters
    ----------
    items : mission items, ``seq`` 0..n-1 (as accepted by the vehicle).
    start_seq : the current item when AUTO engages (``first_flown_seq(autopilot)`` after a
        hand-off: 1 ArduPilot, 0 PX4).
    origin : where the aircraft is when AUTO engages (ft MSL); the first leg's origin when no
        positional item precedes ``start_seq`` (a PX4 mission). Its ``seqs`` entry is -1.

    Returns
    -------
    FlownRoute; waypoint altitudes in ft MSL, airspeeds in kt (KCAS).

    Raises
    ------
    MissionNotFlyable
        An item :func:`validate_item` refuses, no ``NAV_LAND`` as the last positional item,
        fewer than two positional items from the origin, or coincident waypoints.
    """
    items = sorted(items, key=lambda it: it.seq)
    if not items:
        raise MissionNotFlyable("empty mission")
    for it in items:
        verdict = validate_item(it)
        if verdict != MAVLINK.MAV_MISSION_ACCEPTED:
            raise MissionNotFlyable(f"item {it.seq} (command {it.command}) refused: "
                                    f"{MAVLINK.enums['MAV_MISSION_RESULT'][verdict].name}")
    positional = [it for it in items if it.command in _POSITIONAL]
    if not positional or positional[-1].command != MAV_CMD_NAV_LAND:
        raise MissionNotFlyable("the mission does not end with NAV_LAND at the threshold")
    if sum(it.command == MAV_CMD_NAV_LAND for it in positional) != 1:
        raise MissionNotFlyable("more than one NAV_LAND")
    before = next((it for it in reversed(positional) if it.seq < start_seq), None)
    wps: list[Waypoint] = []
    seqs: list[int] = []
    if origin is not None and not any(it.seq < start_seq for it in positional):
        wps.append(origin)  # no item before the current one (PX4): the leg starts where the aircraft is
        seqs.append(-1)
    fix_index: int | None = None
    speed: float | None = None
    land_start_pending = False
    for it in items:
        if it.command == MAV_CMD_DO_CHANGE_SPEED:
            speed = _speed_kt(it) or speed
            continue
        if it.command == MAV_CMD_DO_LAND_START:
            land_start_pending = it.seq >= start_seq
            continue
        if it.command not in _POSITIONAL or (it.seq < start_seq and it is not before):
            continue
        course = None
        if it.command == MAV_CMD_NAV_LAND and math.isfinite(it.param4):
            course = float(it.param4) % 360.0
        if land_start_pending and it.command == MAV_CMD_NAV_WAYPOINT:
            fix_index, land_start_pending = len(wps), False
        wps.append(Waypoint(it.lat_deg, it.lon_deg, float(it.z) * M_TO_FT, course, speed))
        seqs.append(int(it.seq))
    if len(wps) < 2:
        raise MissionNotFlyable(f"fewer than two positional items from item {start_seq} on")
    if fix_index is None and len(wps) >= 3:
        fix_index = len(wps) - 2
    try:
        WaypointGuidance(wps)
    except ValueError as exc:
        raise MissionNotFlyable(str(exc)) from None
    return FlownRoute(wps, seqs, fix_index)


def plan_to_route(plan: dict, start_seq: int | None = None) -> FlownRoute:
    """A decoded ``landing_plan`` as it would be uploaded and flown (``plan_to_mission`` then
    :func:`mission_to_route` from ``FIRST_FLOWN_SEQ``). Raises ``PlanNotUploadable`` or
    :class:`MissionNotFlyable`."""
    return mission_to_route(plan_to_mission(plan), FIRST_FLOWN_SEQ if start_seq is None else start_seq)
