"""Local metric frame: closed-form WGS84 <-> east/north metres around a centre point.

Projection: oblique (double) stereographic. The WGS84 ellipsoid is first mapped
conformally onto the Gauss sphere of radius ``R = sqrt(M0 * N0)`` that osculates it at
the centre latitude, and that sphere is then projected stereographically from the
antipode of the centre. The map is conformal (angles and small shapes are kept), its
scale factor is exactly 1 at the centre and grows like ``1 + (rho / 2R)^2`` with the
distance ``rho`` from it.

Error bound (tested in ``tests/test_airspace_frames.py`` against ``pyproj.Geod``):
inside a 60 NM x 60 NM box centred on the frame origin (+-30 NM each way, corner
distance 42.4 NM = 78.6 km), the straight-line distance between any two points in the
frame differs from the WGS84 geodesic distance by less than **4e-5 relative** (< 4.5 m
over the 111 km diagonal), and a round trip geodetic -> local -> geodetic returns the
input to better than 1e-9 deg.

All formulas use elementary numpy functions only (sin, cos, tan, arctan, arcsin,
arctan2, power, sqrt, log) on scalars or arrays, so a numba kernel can replicate them
from the public constants ``R_m, n, K, chi0_rad, e``: see :meth:`LocalFrame.to_local`.
The inverse iterates a fixed number of times (no data-dependent loop).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["LocalFrame", "WGS84_A_M", "WGS84_F"]

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
_INVERSE_ITERATIONS = 6


class LocalFrame:
    """Conformal local frame centred at (lat0_deg, lon0_deg), WGS84.

    Parameters
    ----------
    lat0_deg, lon0_deg : float
        Centre of the frame, WGS84 degrees (lat in (-89, 89)).

    Attributes
    ----------
    R_m : float
        Radius of the Gauss sphere, metres.
    n, K : float
        Gauss-sphere longitude factor and latitude constant.
    chi0_rad : float
        Conformal (Gauss-sphere) latitude of the centre, radians.
    e : float
        First eccentricity of WGS84.

    >>> f = LocalFrame(38.85, -77.04)
    >>> e, n = f.to_local(38.85, -77.04)
    >>> round(float(e), 6), round(float(n), 6)  # the centre maps to the origin (to ~1e-9 m)
    (0.0, 0.0)
    """

    def __init__(self, lat0_deg: float, lon0_deg: float) -> None:
        lat0 = float(lat0_deg)
        lon0 = float(lon0_deg)
        if not (np.isfinite(lat0) and np.isfinite(lon0)) or abs(lat0) >= 89.0:
            raise ValueError(f"LocalFrame: centre ({lat0_deg}, {lon0_deg}) must be finite with |lat| < 89 deg")
        self.lat0_deg = lat0
        self.lon0_deg = lon0
        e2 = WGS84_F * (2.0 - WGS84_F)
        self.e = float(np.sqrt(e2))
        phi0 = np.radians(lat0)
        s0 = np.sin(phi0)
        self.R_m = float(WGS84_A_M * np.sqrt(1.0 - e2) / (1.0 - e2 * s0 * s0))
        self.n = float(np.sqrt(1.0 + e2 * np.cos(phi0) ** 4 / (1.0 - e2)))
        self.chi0_rad = float(np.arcsin(s0 / self.n))
        self.K = float(np.tan(np.pi / 4 + self.chi0_rad / 2) / self._iso(phi0))
        self._sin_chi0 = np.sin(self.chi0_rad)
        self._cos_chi0 = np.cos(self.chi0_rad)

    def __repr__(self) -> str:
        return f"LocalFrame(lat0_deg={self.lat0_deg!r}, lon0_deg={self.lon0_deg!r})"

    def _iso(self, phi: np.ndarray) -> np.ndarray:
        """tan(pi/4 + phi/2)^n * ((1 - e sin phi)/(1 + e sin phi))^(n e / 2)."""
        es = self.e * np.sin(phi)
        return np.tan(np.pi / 4 + phi / 2) ** self.n * ((1.0 - es) / (1.0 + es)) ** (self.n * self.e / 2.0)

    def to_local(self, lat_deg: ArrayLike, lon_deg: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """WGS84 degrees -> (east_m, north_m), metres in the frame; arrays of the broadcast shape."""
        phi = np.radians(np.asarray(lat_deg, dtype=float))
        dlam = self.n * np.radians(np.asarray(lon_deg, dtype=float) - self.lon0_deg)
        chi = 2.0 * np.arctan(self.K * self._iso(phi)) - np.pi / 2
        sc, cc = np.sin(chi), np.cos(chi)
        k = 2.0 * self.R_m / (1.0 + self._sin_chi0 * sc + self._cos_chi0 * cc * np.cos(dlam))
        east = k * cc * np.sin(dlam)
        north = k * (self._cos_chi0 * sc - self._sin_chi0 * cc * np.cos(dlam))
        return east, north

    def to_geodetic(self, east_m: ArrayLike, north_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """(east_m, north_m) in the frame -> WGS84 (lat_deg, lon_deg); arrays of the broadcast shape."""
        x = np.asarray(east_m, dtype=float)
        y = np.asarray(north_m, dtype=float)
        rho = np.hypot(x, y)
        c = 2.0 * np.arctan(rho / (2.0 * self.R_m))
        sin_c, cos_c = np.sin(c), np.cos(c)
        safe_rho = np.where(rho > 0.0, rho, 1.0)
        sin_chi = cos_c * self._sin_chi0 + np.where(rho > 0.0, y * sin_c * self._cos_chi0 / safe_rho, 0.0)
        chi = np.arcsin(np.clip(sin_chi, -1.0, 1.0))
        dlam = np.arctan2(x * sin_c, rho * self._cos_chi0 * cos_c - y * self._sin_chi0 * sin_c)
        # Invert chi = 2 atan(K iso(phi)) - pi/2 by fixed-point iteration on the e-term.
        t = (np.tan(np.pi / 4 + chi / 2) / self.K) ** (1.0 / self.n)
        phi = 2.0 * np.arctan(t) - np.pi / 2
        for _ in range(_INVERSE_ITERATIONS):
            es = self.e * np.sin(phi)
            phi = 2.0 * np.arctan(t * ((1.0 + es) / (1.0 - es)) ** (self.e / 2.0)) - np.pi / 2
        return np.degrees(phi), self.lon0_deg + np.degrees(dlam / self.n)

    def scale_factor(self, east_m: ArrayLike, north_m: ArrayLike) -> np.ndarray:
        """Point scale of the stereographic step, 1 + (rho/2R)^2 (dimensionless)."""
        rho2 = np.asarray(east_m, dtype=float) ** 2 + np.asarray(north_m, dtype=float) ** 2
        return 1.0 + rho2 / (4.0 * self.R_m**2)
