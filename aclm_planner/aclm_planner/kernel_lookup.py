"""Numba replicas of the airspace look-ups used inside the search kernel.

* :func:`grid_value` replicates ``aclm_airspace.grids.RegularGrid.lookup`` for one point
  (cell kind: containing cell, ``floor`` with the last edge in the last cell; node kind:
  trilinear; broadcast axes of step 0; ``outside_value`` outside the box). A grid is
  passed as ``params`` (float64 (11,): lat0, dlat, lon0, dlon, alt0, dalt, nlat, nlon,
  nalt, kind (0 cell / 1 node), outside_value) and its ``values`` (float32 (nlat, nlon, nalt)).
* :func:`local_to_geodetic` replicates ``aclm_airspace.frames.LocalFrame.to_geodetic``
  (oblique double stereographic) from ``frame_params`` (float64 (9,): R_m, n, K, chi0_rad,
  e, lat0_deg, lon0_deg, sin chi0, cos chi0), input in **metres**.

Both are tested against the Python originals (``tests/test_search_lookup.py``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["grid_params", "frame_params", "grid_value", "local_to_geodetic", "INVERSE_ITERATIONS"]

#: fixed-point steps of the latitude inverse; the error shrinks ~e^2 = 0.0067 per step, so 4
#: steps are within 1e-10 deg of LocalFrame's 6 (tested)
INVERSE_ITERATIONS = 4


def grid_params(grid) -> np.ndarray:
    """Pack a RegularGrid's scalars into the kernel's float64 (11,) parameter vector."""
    return np.array([grid.lat0_deg, grid.dlat_deg, grid.lon0_deg, grid.dlon_deg, grid.alt0_ft, grid.dalt_ft,
                     grid.nlat, grid.nlon, grid.nalt, 0.0 if grid.kind == "cell" else 1.0,
                     grid.outside_value], dtype=np.float64)


def frame_params(frame) -> np.ndarray:
    """Pack a LocalFrame's public constants into the kernel's float64 (9,) vector."""
    return np.array([frame.R_m, frame.n, frame.K, frame.chi0_rad, frame.e, frame.lat0_deg, frame.lon0_deg,
                     math.sin(frame.chi0_rad), math.cos(frame.chi0_rad)], dtype=np.float64)


@njit(cache=True)
def _axis(x: float, x0: float, dx: float, n: int, node: bool) -> tuple[int, float, bool]:
    if dx == 0.0:
        return 0, 0.0, True
    m = n - 1 if node else n
    u = (x - x0) / dx
    inside = (u >= 0.0) and (u <= m)
    last = max(m - 1, 0)
    fu = math.floor(u)
    i = int(min(max(fu, 0.0), float(last)))
    f = min(max(u - i, 0.0), 1.0)
    return i, f, inside


@njit(cache=True)
def grid_value(p: np.ndarray, v: np.ndarray, lat: float, lon: float, alt: float) -> float:
    """RegularGrid.lookup at one point (see module docstring)."""
    node = p[9] > 0.5
    nlat, nlon, nalt = int(p[6]), int(p[7]), int(p[8])
    i, fi, oi = _axis(lat, p[0], p[1], nlat, node)
    j, fj, oj = _axis(lon, p[2], p[3], nlon, node)
    k, fk, ok = _axis(alt, p[4], p[5], nalt, node)
    if not (oi and oj and ok):
        return p[10]
    if not node:
        return float(v[i, j, k])
    i1 = min(i + 1, nlat - 1)
    j1 = min(j + 1, nlon - 1)
    k1 = min(k + 1, nalt - 1)
    c00 = v[i, j, k] * (1 - fk) + v[i, j, k1] * fk
    c01 = v[i, j1, k] * (1 - fk) + v[i, j1, k1] * fk
    c10 = v[i1, j, k] * (1 - fk) + v[i1, j, k1] * fk
    c11 = v[i1, j1, k] * (1 - fk) + v[i1, j1, k1] * fk
    return (c00 * (1 - fj) + c01 * fj) * (1 - fi) + (c10 * (1 - fj) + c11 * fj) * fi


@njit(cache=True)
def local_to_geodetic(fp: np.ndarray, x_m: float, y_m: float) -> tuple[float, float]:
    """LocalFrame.to_geodetic for one point: (east_m, north_m) -> (lat_deg, lon_deg)."""
    r_m, n, kk, e, lon0 = fp[0], fp[1], fp[2], fp[4], fp[6]
    sin0, cos0 = fp[7], fp[8]
    rho = math.hypot(x_m, y_m)
    c = 2.0 * math.atan(rho / (2.0 * r_m))
    sin_c, cos_c = math.sin(c), math.cos(c)
    sin_chi = cos_c * sin0
    if rho > 0.0:
        sin_chi += y_m * sin_c * cos0 / rho
    chi = math.asin(min(max(sin_chi, -1.0), 1.0))
    dlam = math.atan2(x_m * sin_c, rho * cos0 * cos_c - y_m * sin0 * sin_c)
    t = (math.tan(math.pi / 4 + chi / 2) / kk) ** (1.0 / n)
    phi = 2.0 * math.atan(t) - math.pi / 2
    for _ in range(INVERSE_ITERATIONS):
        es = e * math.sin(phi)
        phi = 2.0 * math.atan(t * ((1.0 + es) / (1.0 - es)) ** (e / 2.0)) - math.pi / 2
    return math.degrees(phi), lon0 + math.degrees(dlam / n)
