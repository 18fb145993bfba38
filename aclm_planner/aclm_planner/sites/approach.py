"""Approach fix s_N of a runway end: 1 NM out on the extended centreline ([P] Eq. wgs84).

c(s_N) = Direct(threshold, d_f, reciprocal of the landing heading) on the WGS84 ellipsoid
(pyproj geodesic, Karney's algorithm; the reference uses Vincenty, the two agree to far below
1e-8 deg here), altitude h_N = z + d_f tan(gamma_bg) with d_f in feet, heading chi_N = chi_t.

>>> fix = approach_fix(38.84983333, -77.03216667, 10.3, 323.0, 4.426124)
>>> round(fix.lat_deg, 8), round(fix.lon_deg, 8), round(fix.alt_ft, 2)  # docs/ALGORITHM.md Appendix A: 480.618
(38.83650914, -77.01932986, 480.62)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from pyproj import Geod

from aclm_planner.units import FT_TO_M, NM_TO_M, wrap360

__all__ = ["ApproachFix", "approach_fix", "FINAL_LENGTH_NM", "THRESHOLD_CROSSING_HEIGHT_FT", "WGS84"]

FINAL_LENGTH_NM = 1.0  #: d_f, length of the straight final from the fix to the threshold
#: Height (ft) above the threshold elevation at which a planned final crosses the threshold.
#: Not in the method (its final glides to z): 50 ft is the usual threshold-crossing height of a
#: published approach, and it is the margin that lets a flight arriving a few tens of feet low
#: (guidance lag, speed transients) still reach the runway instead of touching down short
#: (aclm-fly, JSBSim c182: search plans arrived 30-65 ft low at the fix before the fixes of
#: this change). The fix s_N and h_N are not changed by it.
THRESHOLD_CROSSING_HEIGHT_FT = 50.0
WGS84 = Geod(ellps="WGS84")


@dataclass(frozen=True)
class ApproachFix:
    """Approach fix s_N: position (WGS84 deg), altitude (ft MSL), landing heading (deg true)."""

    lat_deg: float
    lon_deg: float
    alt_ft: float  # h_N
    heading_deg: float  # chi_N = chi_t
    final_length_ft: float  # d_f


def approach_fix(threshold_lat_deg: float, threshold_lon_deg: float, threshold_elev_ft: float,
                 landing_heading_deg: float, gamma_bg_deg: float,
                 final_length_nm: float = FINAL_LENGTH_NM) -> ApproachFix:
    """Approach fix of a runway end.

    Parameters
    ----------
    threshold_lat_deg, threshold_lon_deg : threshold position s_t, WGS84 deg
    threshold_elev_ft : threshold elevation z, ft MSL
    landing_heading_deg : landing direction chi_t, deg true
    gamma_bg_deg : glide angle of the final, deg positive down (the reference uses gamma_bg at
        the bearing from the initial state to the threshold)
    final_length_nm : d_f, NM (1 NM in the method)

    Returns
    -------
    ApproachFix with h_N = z + d_f tan(gamma_bg).
    """
    values = (threshold_lat_deg, threshold_lon_deg, threshold_elev_ft, landing_heading_deg, gamma_bg_deg,
              final_length_nm)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"approach fix inputs must be finite, got {values}")
    if not (-90 <= threshold_lat_deg <= 90 and 0 < gamma_bg_deg < 45 and final_length_nm > 0):
        raise ValueError(f"approach fix: latitude {threshold_lat_deg}, glide angle {gamma_bg_deg} deg or "
                         f"final length {final_length_nm} NM out of range")
    back_azimuth = float(wrap360(landing_heading_deg - 180.0))
    lon, lat, _ = WGS84.fwd(threshold_lon_deg, threshold_lat_deg, back_azimuth, final_length_nm * NM_TO_M)
    final_ft = final_length_nm * NM_TO_M / FT_TO_M
    return ApproachFix(lat_deg=float(lat), lon_deg=float(lon),
                       alt_ft=threshold_elev_ft + final_ft * math.tan(math.radians(gamma_bg_deg)),
                       heading_deg=float(wrap360(landing_heading_deg)), final_length_ft=final_ft)
