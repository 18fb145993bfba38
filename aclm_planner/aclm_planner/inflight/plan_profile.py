"""Where the aircraft is against a published plan: cross-track, planned altitude and airspeed.

Built from a ``landing_plan`` payload's waypoints (WGS84, metres MSL, m/s). The planned track
is the polyline through them in a local frame (the scenario's ``frame``: ``to_local(lat, lon)``
-> metres east/north, conformal); a position is projected onto the nearest segment,
and the planned altitude and airspeed are interpolated there along the track. Fly-by corners
cut inside the polyline by at most R (1/cos(dchi/2) - 1), ~125 m for a 60 deg turn of R = 3000 ft,
which the monitor's cross-track threshold (300 m) leaves room for.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PlanProfile", "ProfilePosition"]

M_TO_FT = 1.0 / 0.3048
MPS_TO_KT = 3600.0 / 1852.0


@dataclass(frozen=True)
class ProfilePosition:
    """``cross_track_m`` (distance to the planned track), ``alt_planned_ft``, ``airspeed_planned_kt``
    and ``along_m`` (distance along the track from its start) at the projected point."""

    cross_track_m: float
    alt_planned_ft: float
    airspeed_planned_kt: float
    along_m: float


class PlanProfile:
    """The planned track and profile of one plan (see the module docstring); ``frame`` has
    ``to_local(lat_deg, lon_deg) -> (east_m, north_m)``."""

    def __init__(self, plan: dict, frame) -> None:
        wps = plan["waypoints"]
        if len(wps) < 2:
            raise ValueError("a plan profile needs at least two waypoints")
        self.frame = frame
        self.xy = np.array([[float(v) for v in frame.to_local(w["lat_deg"], w["lon_deg"])] for w in wps])
        self.alt_ft = np.array([w["alt_msl_m"] * M_TO_FT for w in wps])
        speeds = [w.get("airspeed_mps") for w in wps]
        known = [s for s in speeds if s is not None]
        fill = known[0] if known else 0.0
        self.speed_kt = np.array([(s if s is not None else fill) * MPS_TO_KT for s in speeds])
        self.threshold_ft = float(self.alt_ft[-1])
        seg = np.diff(self.xy, axis=0)
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self.seg_len)])

    def locate(self, lat_deg: float, lon_deg: float) -> ProfilePosition:
        """Project a position onto the track (nearest segment)."""
        p = np.array([float(v) for v in self.frame.to_local(lat_deg, lon_deg)])
        a, d = self.xy[:-1], np.diff(self.xy, axis=0)
        length2 = np.maximum(self.seg_len ** 2, 1e-9)
        u = np.clip(np.einsum("ij,ij->i", p - a, d) / length2, 0.0, 1.0)
        foot = a + u[:, None] * d
        dist = np.hypot(*(p - foot).T)
        i = int(np.argmin(dist))
        alt = self.alt_ft[i] + u[i] * (self.alt_ft[i + 1] - self.alt_ft[i])
        return ProfilePosition(float(dist[i]), float(alt), float(self.speed_kt[i + 1]),
                               float(self.cum[i] + u[i] * self.seg_len[i]))
