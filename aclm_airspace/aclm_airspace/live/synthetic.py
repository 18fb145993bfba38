"""Synthetic intruders: tracks placed to meet a planned path at a chosen time.

An intruder is described by where and when it meets the ownship - a point of the path
(``lat_deg``, ``lon_deg``, ``alt_ft``) reached at ``t_meet_s`` on course ``path_course_deg`` -
and by its geometry relative to it (:data:`GEOMETRIES`):

* ``crossing``: flying across the path (course + 90 deg or - 90 deg);
* ``head_on``: flying the reciprocal of the path's course;
* ``same_final``: flying the same course (an aircraft on the same final approach, or
  overtaking on the same track).

The track returned is the intruder at ``t_ref_s`` (the plan's start), flown back from the
meeting point at constant velocity on a spherical Earth (enough for a test geometry: the
prediction then flies it forward in the planner's frame).
"""
from __future__ import annotations

import math

from aclm_airspace.live.tracks import Source, Track

__all__ = ["GEOMETRIES", "intruder_meeting"]

GEOMETRIES = ("crossing", "head_on", "same_final")
_EARTH_RADIUS_M = 6371008.8


def _offset(lat_deg: float, lon_deg: float, course_deg: float, dist_m: float) -> tuple[float, float]:
    """Point ``dist_m`` from (lat, lon) on ``course_deg`` (great circle)."""
    p1, l1, c, d = math.radians(lat_deg), math.radians(lon_deg), math.radians(course_deg), dist_m / _EARTH_RADIUS_M
    p2 = math.asin(math.sin(p1) * math.cos(d) + math.cos(p1) * math.sin(d) * math.cos(c))
    l2 = l1 + math.atan2(math.sin(c) * math.sin(d) * math.cos(p1), math.cos(d) - math.sin(p1) * math.sin(p2))
    return math.degrees(p2), (math.degrees(l2) + 540.0) % 360.0 - 180.0


def intruder_meeting(icao24: str, geometry: str, *, lat_deg: float, lon_deg: float, alt_ft: float,
                     path_course_deg: float, t_meet_s: float, t_ref_s: float = 0.0, speed_kt: float = 120.0,
                     vertical_rate_fpm: float = 0.0, side: int = 1, callsign: str | None = None) -> Track:
    """The intruder track at ``t_ref_s`` that reaches the meeting point at ``t_meet_s``.

    ``geometry`` one of :data:`GEOMETRIES`; ``side`` +1 / -1 picks the crossing direction;
    ``alt_ft`` is the intruder's altitude at the meeting (it climbs or descends at
    ``vertical_rate_fpm`` through it). Raises ValueError for an unknown geometry.
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry must be one of {GEOMETRIES}, got {geometry!r}")
    course = {"crossing": path_course_deg + 90.0 * (1 if side >= 0 else -1), "head_on": path_course_deg + 180.0,
              "same_final": path_course_deg}[geometry] % 360.0
    dt = t_meet_s - t_ref_s
    lat0, lon0 = _offset(lat_deg, lon_deg, (course + 180.0) % 360.0, speed_kt * 1852.0 / 3600.0 * dt)
    alt0 = alt_ft - vertical_rate_fpm / 60.0 * dt
    return Track(icao24=icao24, source=Source.SYNTHETIC, t_s=t_ref_s, lat_deg=lat0, lon_deg=lon0, alt_ft=alt0,
                 position_t_s=t_ref_s, ground_speed_kt=speed_kt, course_deg=course, vertical_rate_fpm=vertical_rate_fpm,
                 velocity_t_s=t_ref_s, callsign=callsign, on_ground=False)
