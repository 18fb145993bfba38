"""Landing plan -> MAVLink mission (``MISSION_ITEM_INT`` fields).

Frame and altitude reference
----------------------------
Every positional item uses ``MAV_FRAME_GLOBAL_INT`` (5): ``x`` = latitude * 1e7 and
``y`` = longitude * 1e7 (WGS84 degrees scaled to int32), ``z`` = altitude above mean sea
level in **metres** (the plan's ``alt_msl_m``, unchanged). No terrain or home-relative
altitude is used, so the mission does not depend on where the vehicle armed.

Mission layout (``seq`` in brackets)
------------------------------------
[0]   ``NAV_WAYPOINT`` (16) home placeholder at the plan's first waypoint. ArduPilot
      overwrites item 0 with home and never flies it; PX4 and MAVSDK treat it as a normal
      waypoint, which is harmless because the aircraft is already there.
[1]   ``DO_CHANGE_SPEED`` (178) airspeed (param1 = 0 airspeed, param2 = m/s,
      param3 = -1 throttle unchanged) when the plan carries ``airspeed_mps``. It cannot
      command zero throttle on ArduPlane; the engine-out is handled outside the autopilot.
[..]  ``NAV_WAYPOINT`` for each path waypoint after the start, with its altitude; a new
      ``DO_CHANGE_SPEED`` precedes a waypoint whose airspeed differs by at least
      :data:`SPEED_CHANGE_MIN_MPS` from the last one commanded.
[k]   ``DO_LAND_START`` (189) at the approach fix, just before the approach-fix waypoint
      (the first waypoint of kind ``approach_fix``; else the last waypoint before the
      threshold). ``MAV_CMD_DO_LAND_START`` / set-current can jump here.
[..]  the remaining final-approach waypoints (``NAV_WAYPOINT``).
[n-1] ``NAV_LAND`` (21) at the runway threshold (``site.threshold``), param4 = runway
      heading, degrees true (yaw; ignored by ArduPlane). A path point of kind ``threshold``
      is replaced by this item rather than duplicated.

The item to make current after upload is :data:`FIRST_FLOWN_SEQ` (1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from aclm_msgs_json.error_codes import PlanErrorCode

MAV_FRAME_GLOBAL_INT = 5
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LAND = 21
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_LAND_START = 189
MAV_MISSION_TYPE_MISSION = 0

#: The first item the vehicle should fly (item 0 is the ArduPilot home placeholder).
FIRST_FLOWN_SEQ = 1
#: Airspeed change (m/s) that earns a new DO_CHANGE_SPEED item.
SPEED_CHANGE_MIN_MPS = 0.5
#: Waypoints closer than this (m) to the previous emitted one are skipped (duplicates).
MIN_SPACING_M = 1.0

__all__ = [
    "FIRST_FLOWN_SEQ",
    "MissionItem",
    "PlanNotUploadable",
    "plan_to_mission",
]


class PlanNotUploadable(ValueError):
    """The plan must not reach the vehicle (invalid, provisional where forbidden, malformed).

    ``error_code`` is :attr:`PlanErrorCode.PLAN_INVALID_NOT_UPLOADED`; ``reasons`` lists the
    failed validity checks (or the structural problem) as text.
    """

    error_code = PlanErrorCode.PLAN_INVALID_NOT_UPLOADED

    def __init__(self, plan_id: str, reasons: list[str]):
        self.plan_id = plan_id
        self.reasons = reasons
        super().__init__(f"plan {plan_id!r} not uploadable: " + "; ".join(reasons))


@dataclass(frozen=True)
class MissionItem:
    """One ``MISSION_ITEM_INT`` without addressing (target system/component).

    ``x``, ``y``: latitude/longitude in degrees * 1e7 (int32), ``z``: metres MSL for
    :data:`MAV_FRAME_GLOBAL_INT`. ``param1..4`` follow the command's MAV_CMD definition.
    """

    seq: int
    command: int
    frame: int = MAV_FRAME_GLOBAL_INT
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = MAV_MISSION_TYPE_MISSION

    @property
    def lat_deg(self) -> float:
        return self.x / 1e7

    @property
    def lon_deg(self) -> float:
        return self.y / 1e7

    def to_message(self, mavlink: Any, target_system: int, target_component: int) -> Any:
        """Build a pymavlink ``MISSION_ITEM_INT`` with module ``mavlink`` (MAVLink 2 dialect)."""
        return mavlink.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4,
            self.x, self.y, self.z, self.mission_type,
        )

    @classmethod
    def from_message(cls, msg: Any) -> MissionItem:
        """Read the fields of a received ``MISSION_ITEM_INT`` (or any object with them)."""
        return cls(
            seq=int(msg.seq), command=int(msg.command), frame=int(msg.frame),
            current=int(msg.current), autocontinue=int(msg.autocontinue),
            param1=float(msg.param1), param2=float(msg.param2), param3=float(msg.param3),
            param4=float(msg.param4), x=int(msg.x), y=int(msg.y), z=float(msg.z),
            mission_type=int(getattr(msg, "mission_type", 0)),
        )


def _deg_e7(value_deg: float) -> int:
    return int(round(value_deg * 1e7))


def _dist_m(a: dict, b: dict) -> float:
    lat = math.radians(0.5 * (a["lat_deg"] + b["lat_deg"]))
    dn = math.radians(b["lat_deg"] - a["lat_deg"]) * 6371008.8
    de = math.radians(b["lon_deg"] - a["lon_deg"]) * 6371008.8 * math.cos(lat)
    return math.hypot(dn, de)


def _check_uploadable(plan: dict) -> None:
    plan_id = str(plan.get("plan_id", "?"))
    validity = plan.get("validity")
    if not isinstance(validity, dict) or validity.get("valid") is not True:
        failed = []
        if isinstance(validity, dict):
            failed = [f"{c.get('name')}: {c.get('detail')}" for c in validity.get("checks", [])
                      if not c.get("passed", False)]
        raise PlanNotUploadable(plan_id, ["validity.valid is false"] + failed)
    wps = plan.get("waypoints")
    if not isinstance(wps, list) or len(wps) < 2:
        raise PlanNotUploadable(plan_id, ["fewer than 2 waypoints"])
    if "site" not in plan or "threshold" not in plan["site"]:
        raise PlanNotUploadable(plan_id, ["no site threshold"])


def plan_to_mission(plan: dict, *, include_speed: bool = True,
                    acceptance_radius_m: float = 0.0) -> list[MissionItem]:
    """Convert a decoded ``aclm/landing_plan/v1`` payload into mission items.

    Parameters
    ----------
    plan : dict
        The landing plan as returned by :func:`aclm_msgs_json.decode` (SI units, WGS84,
        ``alt_msl_m`` in metres MSL).
    include_speed : bool
        Emit ``DO_CHANGE_SPEED`` items from the waypoints' ``airspeed_mps``.
    acceptance_radius_m : float
        ``NAV_WAYPOINT`` param2, metres (0 = the autopilot's default).

    Returns
    -------
    list of MissionItem, ``seq`` = 0..n-1, layout as in the module docstring.

    Raises
    ------
    PlanNotUploadable
        ``validity.valid`` is not true, or the plan lacks waypoints or a threshold.
    """
    _check_uploadable(plan)
    wps: list[dict] = plan["waypoints"]
    site = plan["site"]
    thr = site["threshold"]
    path = list(wps[1:])
    if path and path[-1].get("kind") == "threshold":
        path = path[:-1]
    fix_idx = next((i for i, w in enumerate(path) if w.get("kind") == "approach_fix"), None)
    if fix_idx is None:
        fix_idx = len(path) - 1 if path else None
    fix = site.get("approach_fix", thr)

    out: list[MissionItem] = []

    def add(**kw: Any) -> None:
        out.append(MissionItem(seq=len(out), **kw))

    start = wps[0]
    add(command=MAV_CMD_NAV_WAYPOINT, x=_deg_e7(start["lat_deg"]), y=_deg_e7(start["lon_deg"]),
        z=float(start["alt_msl_m"]))
    speed_mps: float | None = None

    def maybe_speed(w: dict) -> None:
        nonlocal speed_mps
        v = w.get("airspeed_mps")
        if not include_speed or v is None or v <= 0:
            return
        if speed_mps is None or abs(v - speed_mps) >= SPEED_CHANGE_MIN_MPS:
            speed_mps = float(v)
            add(command=MAV_CMD_DO_CHANGE_SPEED, frame=2, param1=0.0, param2=speed_mps, param3=-1.0)

    maybe_speed(start)
    last = start
    if fix_idx is None:
        add(command=MAV_CMD_DO_LAND_START, x=_deg_e7(fix["lat_deg"]), y=_deg_e7(fix["lon_deg"]),
            z=float(fix["alt_msl_m"]))
    for i, w in enumerate(path):
        if i == fix_idx:
            add(command=MAV_CMD_DO_LAND_START, x=_deg_e7(w["lat_deg"]), y=_deg_e7(w["lon_deg"]),
                z=float(w["alt_msl_m"]))
        elif _dist_m(last, w) < MIN_SPACING_M:
            continue
        maybe_speed(w)
        add(command=MAV_CMD_NAV_WAYPOINT, param2=float(acceptance_radius_m),
            x=_deg_e7(w["lat_deg"]), y=_deg_e7(w["lon_deg"]), z=float(w["alt_msl_m"]))
        last = w
    add(command=MAV_CMD_NAV_LAND, param4=float(site.get("heading_deg", 0.0)),
        x=_deg_e7(thr["lat_deg"]), y=_deg_e7(thr["lon_deg"]), z=float(thr["alt_msl_m"]))
    return out


def renumber(items: list[MissionItem]) -> list[MissionItem]:
    """Return ``items`` with ``seq`` = 0..n-1 (after editing a list by hand)."""
    return [replace(it, seq=i) for i, it in enumerate(items)]
