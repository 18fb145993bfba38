"""Is a reported position one an aircraft can have flown to? (GPS glitches, lost fixes.)

:class:`PositionCheck` compares each ``GLOBAL_POSITION_INT`` with the last accepted one::

    pc = PositionCheck(max_speed_mps=150.0)
    verdict = pc.check(lat_deg, lon_deg, alt_msl_m, vehicle_time_s)
    verdict.ok, verdict.reason          # False, "position jumped 4.2 km in 0.25 s (16800 m/s) ..."

Rules, in order:

- latitude and longitude both 0 (what autopilots send before a fix) is no position;
- a vehicle clock that runs backwards (the autopilot rebooted) restarts the check;
- the horizontal distance from the last accepted position may be at most
  ``max_speed_mps`` x the time between them + ``slack_m`` (GPS noise), and the height
  change at most ``max_vertical_mps`` x the time + ``slack_m``;
- a glitch may also be the *old* position that was wrong: when ``reanchor_after``
  positions in a row agree with each other but not with the last accepted one, the new
  track is accepted (with a reason that says so), so one bad fix cannot blind the vehicle
  side for ever.

Distances on a sphere of the WGS84 mean radius: a plausibility bound, not navigation
(the error is < 0.5 % at these ranges).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from aclm_msgs_json.units import EARTH_MEAN_RADIUS_M

__all__ = ["PositionCheck", "PositionVerdict", "horizontal_distance_m"]



def horizontal_distance_m(lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float) -> float:
    """Great-circle distance on the mean-radius sphere (haversine), metres."""
    p1, p2 = math.radians(lat1_deg), math.radians(lat2_deg)
    dp, dl = p2 - p1, math.radians(lon2_deg - lon1_deg)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2.0 * EARTH_MEAN_RADIUS_M * math.asin(min(1.0, math.sqrt(a)))


@dataclass(frozen=True)
class PositionVerdict:
    ok: bool
    reason: str = ""


@dataclass
class _Fix:
    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    t_s: float


class PositionCheck:
    """See the module docstring. ``max_speed_mps`` bounds the ground speed and
    ``max_vertical_mps`` the climb or sink of any aircraft this is installed in."""

    def __init__(self, *, max_speed_mps: float = 150.0, max_vertical_mps: float = 60.0,
                 slack_m: float = 30.0, reanchor_after: int = 5) -> None:
        self.max_speed_mps, self.max_vertical_mps = max_speed_mps, max_vertical_mps
        self.slack_m, self.reanchor_after = slack_m, reanchor_after
        self._last: _Fix | None = None
        self._candidates: list[_Fix] = []
        self.rejected = 0

    def _consistent(self, a: _Fix, b: _Fix) -> tuple[bool, str]:
        dt = max(0.0, b.t_s - a.t_s)
        d = horizontal_distance_m(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
        dz = abs(b.alt_msl_m - a.alt_msl_m)
        if d > self.max_speed_mps * dt + self.slack_m:
            speed = f"{d / dt:.0f} m/s" if dt > 0 else "no time between them"
            return False, (f"position jumped {d:.0f} m in {dt:.2f} s ({speed}; no aircraft flies faster than "
                           f"{self.max_speed_mps:.0f} m/s here)")
        if dz > self.max_vertical_mps * dt + self.slack_m:
            return False, (f"altitude jumped {dz:.0f} m in {dt:.2f} s (more than {self.max_vertical_mps:.0f} m/s "
                           f"vertical)")
        return True, ""

    def check(self, lat_deg: float, lon_deg: float, alt_msl_m: float, vehicle_time_s: float) -> PositionVerdict:
        """Accept or reject one position (WGS84 deg, m MSL, the vehicle clock in s)."""
        if lat_deg == 0.0 and lon_deg == 0.0:
            self.rejected += 1
            return PositionVerdict(False, "no position fix (latitude and longitude 0)")
        fix = _Fix(lat_deg, lon_deg, alt_msl_m, vehicle_time_s)
        last = self._last
        if last is None or fix.t_s < last.t_s - 1.0:
            why = "" if last is None else "vehicle clock went back (autopilot restarted?): position check restarted"
            self._last, self._candidates = fix, []
            return PositionVerdict(True, why)
        ok, reason = self._consistent(last, fix)
        if ok:
            self._last, self._candidates = fix, []
            return PositionVerdict(True)
        self.rejected += 1
        if self._candidates and not self._consistent(self._candidates[-1], fix)[0]:
            self._candidates = []
        self._candidates.append(fix)
        if len(self._candidates) >= self.reanchor_after:
            self._last, n = fix, len(self._candidates)
            self._candidates = []
            return PositionVerdict(True, f"accepted a new track after {n} positions agreed with each other but not "
                                         f"with the last one accepted ({reason})")
        return PositionVerdict(False, reason)
