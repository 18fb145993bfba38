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
[..]  ``NAV_WAYPOINT`` for each fly-by waypoint after the start (see "Arcs" below), with its
      altitude; a new ``DO_CHANGE_SPEED`` **follows** the waypoint from which a different
      airspeed (by at least :data:`SPEED_CHANGE_MIN_MPS`) is flown: an autopilot applies a
      ``DO_*`` item once the ``NAV`` item before it is reached, i.e. to the next leg (before
      this, the item preceded the waypoint and the new speed was flown one leg early: the
      final's speed on the final turn, an acceleration that cost ~70 ft before the fix).
[k]   ``DO_LAND_START`` (189) at the approach fix, just before the approach-fix waypoint
      (the first waypoint of kind ``approach_fix``; else the last waypoint before the
      threshold). ``MAV_CMD_DO_LAND_START`` / set-current can jump here.
[..]  the remaining final-approach waypoints (``NAV_WAYPOINT``).
[n-1] ``NAV_LAND`` (21) at the runway threshold (``site.threshold``), param4 = runway
      heading, degrees true (yaw; ignored by ArduPlane). A path point of kind ``threshold``
      is replaced by this item rather than duplicated.

The item to make current after upload is :data:`FIRST_FLOWN_SEQ` (1).

PX4 layout (:func:`mission_for_autopilot`, ``autopilot=Autopilot.PX4``)
-----------------------------------------------------------------------
PX4 keeps home outside the mission (HOME_POSITION) and flies item 0 like any other, so the
placeholder is dropped: a fixed wing told to fly to where the plan started (already behind it)
would turn back for it. Items are renumbered from 0 and item 0 is made current
(:func:`first_flown_seq`). ``DO_LAND_START`` goes in ``MAV_FRAME_MISSION`` (2) without a
position: PX4 refuses it in a global frame (``MAV_MISSION_UNSUPPORTED_FRAME``, measured on PX4
SITL); it still marks the landing sequence (PX4's mission-landing RTL uses it). Everything else
is unchanged: ``MAV_FRAME_GLOBAL_INT`` positions, MSL altitudes, ``NAV_LAND`` last, its
approach the leg from the previous waypoint (PX4 checks that leg's slope against
``FW_LND_ANG``: :mod:`aclm_planner.mavlink.feasibility`).

Arcs (``fly_by=True``, the default)
-----------------------------------
A plan samples each arc every <= 15 deg (kind ``arc`` waypoints on the arc). Flown as fly-by
waypoints those samples are chords, each cut again at its corners, and a long plan needs
hundreds of items. Instead each run of arc samples turning the same way is replaced by the
intersections of its tangents, one per piece of at most :data:`MAX_VERTEX_TURN_DEG` (90 deg):
a fly-by turn of radius R at such a vertex, switching R tan(|dchi|/2) before it, **is** the
planned arc (ALGORITHM.md 3.4: the search tree is this polyline). The radius is recovered
from the samples (chord = 2 R sin(dchi/2)); the vertex altitude is the planned altitude at
the arc's middle (arc length), the point of the fly-by turn nearest the vertex, which is
where the simulator's guidance puts it. The arc's end points (tangent points) are dropped:
they lie on the legs into and out of the vertex. Between two kept points the planned
altitude is then linear in flown distance up to the difference of the turn and straight
angles over half an arc (< 3 ft for a 30 deg turn at R = 3000 ft, 0.2 deg apart). A leg's
airspeed is the one planned over most of its length. Kept: the start, the vertices, every
non-arc waypoint (the approach fix included) and the threshold. Mission sizes: see
``tests/test_mavlink_mission.py`` (the 15-deg samples made 50-80 items for a typical search plan).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from aclm_msgs_json.error_codes import AclmError, PlanErrorCode
from aclm_msgs_json.units import EARTH_MEAN_RADIUS_M
from aclm_planner.mavlink.dialect import Autopilot

MAV_FRAME_MISSION = 2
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
#: Largest course change (deg) of one fly-by vertex replacing arc samples.
MAX_VERTEX_TURN_DEG = 90.0
#: Course change (deg) between consecutive waypoints below which they are not an arc piece.
ARC_MIN_TURN_DEG = 0.5
#: Largest difference (deg) between a chord's bearing and the mean course of its ends on an arc piece.
ARC_CHORD_TOL_DEG = 1.0

__all__ = [
    "FIRST_FLOWN_SEQ",
    "first_flown_seq",
    "mission_for_autopilot",
    "MissionItem",
    "fly_by_waypoints",
    "PlanNotUploadable",
    "plan_to_mission",
]


class PlanNotUploadable(AclmError):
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


def flat_distance_m(lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float) -> float:
    """Ground distance between two near points on the mean-radius sphere, metres (equirectangular:
    within 0.1 % below 20 km, the length of one mission leg)."""
    lat = math.radians(0.5 * (lat1_deg + lat2_deg))
    dn = math.radians(lat2_deg - lat1_deg) * EARTH_MEAN_RADIUS_M
    de = math.radians(lon2_deg - lon1_deg) * EARTH_MEAN_RADIUS_M * math.cos(lat)
    return math.hypot(dn, de)


def _dist_m(a: dict, b: dict) -> float:
    return flat_distance_m(a["lat_deg"], a["lon_deg"], b["lat_deg"], b["lon_deg"])


def _wrap180(a_deg: float) -> float:
    return (a_deg + 180.0) % 360.0 - 180.0


def _arc_chunks(wps: list[dict], loc: list[tuple[float, float]]) -> list[tuple[int, int]]:
    """Index pairs (a, b): waypoints a..b are one arc of the same turn direction, |turn| <= 90 deg.

    A pair of waypoints is an arc piece when their courses differ by more than
    :data:`ARC_MIN_TURN_DEG` and the chord between them bears the mean of the two courses
    (within :data:`ARC_CHORD_TOL_DEG`), as on a circle; a corner (a course that jumps at a
    waypoint of a hand-made polyline) is not an arc and is kept as it is, and so is a single
    piece turning more than :data:`MAX_VERTEX_TURN_DEG`. Always terminates: every step of the
    outer loop advances ``k``.
    """
    turns = []
    for k in range(len(wps) - 1):
        t = _wrap180(wps[k + 1]["course_deg"] - wps[k]["course_deg"])
        bearing = math.degrees(math.atan2(loc[k + 1][0] - loc[k][0], loc[k + 1][1] - loc[k][1]))
        on_circle = abs(_wrap180(bearing - wps[k]["course_deg"] - 0.5 * t)) <= ARC_CHORD_TOL_DEG
        turns.append(t if on_circle and abs(t) <= 2.0 * MAX_VERTEX_TURN_DEG else 0.0)
    chunks: list[tuple[int, int]] = []
    k = 0
    while k < len(turns):
        if abs(turns[k]) <= ARC_MIN_TURN_DEG:
            k += 1
            continue
        a, total, sign = k, 0.0, math.copysign(1.0, turns[k])
        while (k < len(turns) and abs(turns[k]) > ARC_MIN_TURN_DEG and math.copysign(1.0, turns[k]) == sign
               and abs(total + turns[k]) <= MAX_VERTEX_TURN_DEG + ARC_MIN_TURN_DEG):
            total += turns[k]
            k += 1
        if k == a:
            # One arc piece alone turns more than one vertex may (91..180 deg between two
            # samples): no vertex within the limit replaces it, so its waypoints stay as they are.
            # (Without this step k never advanced: an endless loop that filled memory.)
            k += 1
            continue
        chunks.append((a, k))
    return chunks


def fly_by_waypoints(wps: list[dict]) -> list[dict]:
    """Replace arc samples by fly-by vertices (module docstring, "Arcs").

    ``wps``: path waypoints (``common/v1`` waypoint dicts: ``lat_deg``, ``lon_deg``,
    ``alt_msl_m``, ``course_deg`` true, optional ``airspeed_mps``, ``kind``) from the start to
    the last one before the threshold. Returns new dicts (kind ``vertex`` for the tangent
    intersections); each carries ``airspeed_mps`` = the airspeed planned over most of the leg
    that **starts** there.
    """
    if len(wps) < 2:
        return [dict(w) for w in wps]
    lat0, lon0 = wps[0]["lat_deg"], wps[0]["lon_deg"]
    # equirectangular plane with the WGS84 radii of curvature at the start (as the sim's guidance)
    w2 = 1.0 - 6.69437999014e-3 * math.sin(math.radians(lat0)) ** 2
    r_n = 6378137.0 * (1.0 - 6.69437999014e-3) / w2 ** 1.5
    r_e = 6378137.0 / math.sqrt(w2) * math.cos(math.radians(lat0))
    loc = [(math.radians(w["lon_deg"] - lon0) * r_e, math.radians(w["lat_deg"] - lat0) * r_n) for w in wps]
    chord = [math.dist(loc[k], loc[k + 1]) for k in range(len(wps) - 1)]
    s_cum = [0.0]
    for c in chord:
        s_cum.append(s_cum[-1] + c)
    kept: list[tuple[float, dict]] = []  # (distance along the original waypoints, waypoint)
    drop: set[int] = set()
    for a, b in _arc_chunks(wps, loc):
        turns = [_wrap180(wps[k + 1]["course_deg"] - wps[k]["course_deg"]) for k in range(a, b)]
        radius = sum(chord[k] / (2.0 * math.sin(math.radians(abs(t)) / 2.0)) for k, t in zip(range(a, b), turns))
        radius /= len(turns)
        total = sum(turns)
        d = radius * math.tan(math.radians(abs(total)) / 2.0)
        ca, cb = math.radians(wps[a]["course_deg"]), math.radians(wps[b]["course_deg"])
        ve = 0.5 * (loc[a][0] + d * math.sin(ca) + loc[b][0] - d * math.sin(cb))
        vn = 0.5 * (loc[a][1] + d * math.cos(ca) + loc[b][1] - d * math.cos(cb))
        arc = [radius * math.radians(abs(t)) for t in turns]
        half, acc, alt = 0.5 * sum(arc), 0.0, wps[b]["alt_msl_m"]
        for j, ln in enumerate(arc):
            if acc + ln >= half:
                f = (half - acc) / ln if ln > 0 else 0.0
                alt = wps[a + j]["alt_msl_m"] + f * (wps[a + j + 1]["alt_msl_m"] - wps[a + j]["alt_msl_m"])
                break
            acc += ln
        f_s = (half - acc) / arc[j] if arc[j] > 0 else 0.0
        s_mid = s_cum[a + j] + f_s * chord[a + j]
        v = {"lat_deg": lat0 + math.degrees(vn / r_n), "lon_deg": lon0 + math.degrees(ve / r_e),
             "alt_msl_m": alt, "course_deg": wps[a]["course_deg"], "kind": "vertex"}
        kept.append((s_mid, v))
        drop.update(k for k in range(a, b + 1) if k != 0 and wps[k].get("kind") != "approach_fix")
    kept += [(s_cum[k], dict(w)) for k, w in enumerate(wps) if k not in drop]
    kept.sort(key=lambda t: t[0])
    # airspeed of each kept leg: the one planned over most of its length
    starts = [t[0] for t in kept]
    votes: list[dict[float, float]] = [{} for _ in kept]
    for k in range(len(wps) - 1):
        v = wps[k].get("airspeed_mps")
        if v is None:
            continue
        mid = 0.5 * (s_cum[k] + s_cum[k + 1])
        j = max(0, sum(1 for s0 in starts if s0 <= mid) - 1)
        votes[j][float(v)] = votes[j].get(float(v), 0.0) + chord[k]
    out = []
    for (_, w), vote in zip(kept, votes):
        w = dict(w)
        if vote:
            w["airspeed_mps"] = max(vote, key=vote.get)
        out.append(w)
    return out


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


def first_flown_seq(autopilot: Autopilot) -> int:
    """The item to make current after upload: 1 after ArduPilot's home item, 0 on PX4."""
    return 0 if autopilot is Autopilot.PX4 else FIRST_FLOWN_SEQ


def mission_for_autopilot(items: list[MissionItem], autopilot: Autopilot) -> list[MissionItem]:
    """The ArduPilot layout that :func:`plan_to_mission` makes, as ``autopilot`` wants it.

    ``items`` must be in that layout (home placeholder at seq 0). ArduPilot and OTHER: unchanged.
    PX4: see the module docstring ("PX4 layout").
    """
    if autopilot is not Autopilot.PX4:
        return list(items)
    out = []
    for it in items[1:]:
        if it.command == MAV_CMD_DO_LAND_START:
            it = replace(it, frame=MAV_FRAME_MISSION, x=0, y=0, z=0.0)
        out.append(it)
    return renumber(out)


def plan_to_mission(plan: dict, *, include_speed: bool = True,
                    acceptance_radius_m: float = 0.0, fly_by: bool = True,
                    autopilot: Autopilot = Autopilot.ARDUPILOT) -> list[MissionItem]:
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
    fly_by : bool
        Replace arc samples by fly-by vertices (:func:`fly_by_waypoints`); False emits every
        plan waypoint.
    autopilot : Autopilot
        Layout for this dialect (:func:`mission_for_autopilot`); ArduPilot by default.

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
    path = list(wps)
    if path and path[-1].get("kind") == "threshold":
        path = path[:-1]
    if fly_by:
        path = fly_by_waypoints(path)
    start, path = path[0], path[1:]
    fix_idx = next((i for i, w in enumerate(path) if w.get("kind") == "approach_fix"), None)
    if fix_idx is None:
        fix_idx = len(path) - 1 if path else None
    fix = site.get("approach_fix", thr)

    out: list[MissionItem] = []

    def add(**kw: Any) -> None:
        out.append(MissionItem(seq=len(out), **kw))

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
        add(command=MAV_CMD_NAV_WAYPOINT, param2=float(acceptance_radius_m),
            x=_deg_e7(w["lat_deg"]), y=_deg_e7(w["lon_deg"]), z=float(w["alt_msl_m"]))
        maybe_speed(w)  # flown from this waypoint on: the item follows it
        last = w
    add(command=MAV_CMD_NAV_LAND, param4=float(site.get("heading_deg", 0.0)),
        x=_deg_e7(thr["lat_deg"]), y=_deg_e7(thr["lon_deg"]), z=float(thr["alt_msl_m"]))
    return mission_for_autopilot(out, autopilot)


def renumber(items: list[MissionItem]) -> list[MissionItem]:
    """Return ``items`` with ``seq`` = 0..n-1 (after editing a list by hand)."""
    return [replace(it, seq=i) for i, it in enumerate(items)]
