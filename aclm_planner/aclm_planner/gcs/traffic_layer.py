"""The live-traffic layer of the ground-station page: each ``traffic/tracks`` track as the map draws it.

:func:`traffic_event` turns one validated ``aclm/traffic_tracks/v1`` payload into the page's
``traffic`` event data: per track its identity, position, altitude, velocity, age and source,
a velocity vector (where it will be in ``vector_s`` at constant velocity) and the **predicted
position band**: the region the planner's prediction (:mod:`aclm_airspace.live.prediction`,
same :class:`~aclm_airspace.live.prediction.PredictionErrors`) places the aircraft in over the
next ``horizon_s``, i.e. every uncertainty circle of radius ``r(t) = position_ft + velocity_kt
x (age + t)`` centred on the track flown on to ``t``, for ``t`` in [0, ``horizon_s``]. A disc
whose centre and radius both grow linearly sweeps the convex hull of its first and last discs,
so the band is exact: an arc of each end disc joined by their outer tangents. A track without
velocity is held in place with ``unknown_velocity_kt`` as its error: its band is one disc.

Geometry on the page's scale (a few NM): east/north metres about the track are turned into
degrees with the local radius of a sphere (equirectangular), which is well below a pixel there.
Units out: degrees, feet, knots, ft/min, seconds (what a pilot reads).
"""
from __future__ import annotations

import math

import numpy as np

from aclm_airspace.live.prediction import PredictionErrors
from aclm_msgs_json.units import FT_TO_M, M_TO_FT, MS_TO_KT, NM_TO_M

__all__ = ["traffic_event", "band_ring", "HORIZON_S", "VECTOR_S"]

#: Prediction time drawn as the band, s (the page shows what the next two minutes may hold).
HORIZON_S = 120.0
#: Length of the velocity vector, s of flight.
VECTOR_S = 60.0
_EARTH_RADIUS_M = 6371008.8
_KT_TO_MPS = NM_TO_M / 3600.0  # as the prediction converts its error rates
_ARC_POINTS = 16


def _to_lat_lon(lat0_deg: float, lon0_deg: float, east_m: np.ndarray, north_m: np.ndarray) -> np.ndarray:
    """(N, 2) [lat, lon] degrees of east/north offsets (m) about (lat0, lon0) (equirectangular)."""
    lat = lat0_deg + np.degrees(north_m / _EARTH_RADIUS_M)
    lon = lon0_deg + np.degrees(east_m / (_EARTH_RADIUS_M * math.cos(math.radians(lat0_deg))))
    return np.column_stack([lat, lon])


def band_ring(lat_deg: float, lon_deg: float, course_deg: float | None, ground_speed_kt: float | None,
              age_s: float, horizon_s: float = HORIZON_S,
              errors: PredictionErrors | None = None) -> list[list[float]]:
    """Closed ring [[lat, lon], ...] (degrees) of the predicted position band of one track.

    The track was at (``lat_deg``, ``lon_deg``) ``age_s`` ago, flying ``course_deg`` (true) at
    ``ground_speed_kt`` (None: no velocity). The band covers ``t`` in [0, ``horizon_s``] from now.
    """
    e = errors or PredictionErrors()
    u, speed = np.zeros(2), 0.0  # unit vector of travel (east, north), ground speed m/s
    if course_deg is not None and ground_speed_kt is not None:
        u = np.array([math.sin(math.radians(course_deg)), math.cos(math.radians(course_deg))])
        speed = ground_speed_kt * _KT_TO_MPS
    vel_err_kt = e.velocity_kt if course_deg is not None and ground_speed_kt is not None else e.unknown_velocity_kt
    r0 = e.position_ft * FT_TO_M + vel_err_kt * _KT_TO_MPS * age_s  # m, now
    r1 = r0 + vel_err_kt * _KT_TO_MPS * horizon_s  # m, at the horizon
    c0, c1 = u * speed * age_s, u * speed * (age_s + horizon_s)  # east/north m of the disc centres
    d = float(np.hypot(*(c1 - c0)))
    if d <= r1 - r0:  # the first disc lies inside the last one: the band is the last disc
        theta = np.linspace(0.0, 2.0 * math.pi, 2 * _ARC_POINTS + 1)
        pts = c1 + r1 * np.column_stack([np.sin(theta), np.cos(theta)])
    else:
        # outer tangents touch both discs at +-beta from the direction of travel (beta >= 90 deg)
        beta = math.pi / 2.0 + math.asin((r1 - r0) / d)
        heading = math.atan2(u[0], u[1])  # compass angle of travel
        front = heading + np.linspace(-beta, beta, _ARC_POINTS)
        back = heading + np.linspace(beta, 2.0 * math.pi - beta, _ARC_POINTS)
        pts = np.vstack([c1 + r1 * np.column_stack([np.sin(front), np.cos(front)]),
                         c0 + r0 * np.column_stack([np.sin(back), np.cos(back)])])
        pts = np.vstack([pts, pts[:1]])
    return np.round(_to_lat_lon(lat_deg, lon_deg, pts[:, 0], pts[:, 1]), 6).tolist()


def _feature(t: dict, horizon_s: float, vector_s: float, errors: PredictionErrors) -> dict:
    alt_ft = t["alt_msl_m"] * M_TO_FT
    has_v = t["ground_speed_mps"] is not None and t["course_deg"] is not None
    gs_kt = t["ground_speed_mps"] * MS_TO_KT if has_v else None
    vs_fpm = t["vertical_rate_mps"] * M_TO_FT * 60.0 if t["vertical_rate_mps"] is not None else None
    vector = None
    if has_v:
        c = math.radians(t["course_deg"])
        dist = t["ground_speed_mps"] * (t["age_s"] + vector_s)
        vector = np.round(_to_lat_lon(t["lat_deg"], t["lon_deg"], np.array([0.0, dist * math.sin(c)]),
                                      np.array([0.0, dist * math.cos(c)])), 6).tolist()
    trend = "" if not vs_fpm or abs(vs_fpm) < 100.0 else ("\u2191" if vs_fpm > 0 else "\u2193")
    ident = t.get("callsign") or t["icao24"]
    half_height_ft = errors.altitude_ft + errors.vertical_rate_fpm / 60.0 * (t["age_s"] + horizon_s)
    return {"icao24": t["icao24"], "callsign": t.get("callsign"), "label": f"{ident} {alt_ft / 100.0:03.0f}{trend}",
            "lat_deg": t["lat_deg"], "lon_deg": t["lon_deg"], "alt_ft": round(alt_ft, 1),
            "ground_speed_kt": None if gs_kt is None else round(gs_kt, 1), "course_deg": t["course_deg"],
            "vertical_rate_fpm": None if vs_fpm is None else round(vs_fpm, 0), "age_s": t["age_s"],
            "source": t["source"], "vector": vector,
            "band": band_ring(t["lat_deg"], t["lon_deg"], t["course_deg"] if has_v else None, gs_kt, t["age_s"],
                              horizon_s, errors),
            "band_half_height_ft": round(half_height_ft, 0)}


def traffic_event(payload: dict, horizon_s: float = HORIZON_S, vector_s: float = VECTOR_S,
                  errors: PredictionErrors | None = None) -> dict:
    """The page's ``traffic`` event data of a validated ``traffic_tracks`` payload."""
    e = errors or PredictionErrors()
    return {"stamp_s": payload["stamp_s"], "max_age_s": payload["max_age_s"], "horizon_s": horizon_s,
            "vector_s": vector_s, "dropped": payload["dropped"],
            "tracks": [_feature(t, horizon_s, vector_s, e) for t in payload["tracks"]]}
