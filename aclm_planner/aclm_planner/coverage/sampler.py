"""States to plan: a route sampled every N seconds of flight, and an area box x altitudes x headings.

Both give a :class:`Samples` table, one row per state (arrays of shape (N,)): ``lat_deg``,
``lon_deg`` (WGS84), ``alt_ft`` (feet MSL), ``course_deg`` (true, [0, 360)), and where the
state lies: along a route ``t_s`` (s of flight from the first waypoint at the cruise ground
speed) and ``along_nm`` (geodesic NM flown); in an area ``cell_row``, ``cell_col`` (the grid
cell; row 0 south, column 0 west) and ``heading_index``. The order is fixed by the inputs
alone (route: time; area: row, column, altitude, heading), so it is the sample index of the
results whatever runs them.

Route geometry: WGS84 geodesics (pyproj) between waypoints; the altitude varies linearly
with distance along each leg; the course is the geodesic's forward azimuth at the sample
(the local course). Wind is not applied to the sampling: the cruise speed is a ground speed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pyproj import Geod

from aclm_planner.coverage.routes import CoverageError, CoverageErrorCode, Route

__all__ = ["Samples", "sample_route", "AreaGrid", "sample_area", "check_inside"]

WGS84 = Geod(ellps="WGS84")
M_PER_NM = 1852.0


@dataclass
class Samples:
    """States to plan (module docstring): equal-length float arrays, plus integer position columns."""

    lat_deg: np.ndarray
    lon_deg: np.ndarray
    alt_ft: np.ndarray
    course_deg: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.lat_deg)

    def columns(self) -> dict[str, np.ndarray]:
        """Every column, the position columns after lat/lon/alt/course."""
        return {"lat_deg": self.lat_deg, "lon_deg": self.lon_deg, "alt_ft": self.alt_ft,
                "course_deg": self.course_deg, **self.extra}


def sample_route(route: Route, speed_kt: float, every_s: float) -> Samples:
    """Sample ``route`` every ``every_s`` seconds at ``speed_kt`` ground speed, from t = 0 to the end.

    The last waypoint is a sample too when the route's end falls between two sample times.
    Raises :class:`CoverageError` (BAD_PARAMETER) for a non-positive speed or interval.
    """
    if not (math.isfinite(speed_kt) and speed_kt > 0 and math.isfinite(every_s) and every_s > 0):
        raise CoverageError(CoverageErrorCode.BAD_PARAMETER,
                            f"cruise speed ({speed_kt} kt) and sample interval ({every_s} s) must be > 0")
    lat, lon, alt = route.lat_deg, route.lon_deg, route.alt_ft
    _, _, leg_m = WGS84.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    keep = np.concatenate([[True], np.asarray(leg_m) > 0.01])  # repeated waypoints make no leg
    lat, lon, alt = lat[keep], lon[keep], alt[keep]
    leg_m = np.asarray(leg_m, dtype=float)[keep[1:]]
    start_m = np.concatenate([[0.0], np.cumsum(leg_m)])
    total_m = float(start_m[-1])
    step_m = speed_kt * M_PER_NM / 3600.0 * every_s
    dist = np.arange(0.0, total_m + 1e-6, step_m)
    if total_m - dist[-1] > 1.0:
        dist = np.append(dist, total_m)
    k = np.clip(np.searchsorted(start_m, dist, side="right") - 1, 0, len(leg_m) - 1)
    s_m = np.clip(dist - start_m[k], 0.0, leg_m[k])
    az, _, _ = WGS84.inv(lon[k], lat[k], lon[k + 1], lat[k + 1])
    lon_s, lat_s, back = WGS84.fwd(lon[k], lat[k], az, s_m)
    course = np.mod(np.asarray(back) + 180.0, 360.0)  # forward azimuth at the sample point
    frac = s_m / leg_m[k]
    alt_s = alt[k] + frac * (alt[k + 1] - alt[k])
    speed_mps = speed_kt * M_PER_NM / 3600.0
    return Samples(np.asarray(lat_s, float), np.asarray(lon_s, float), alt_s, np.where(course >= 360.0, 0.0, course),
                   {"t_s": dist / speed_mps, "along_nm": dist / M_PER_NM, "leg": k.astype(np.int32)})


@dataclass(frozen=True)
class AreaGrid:
    """A box of square-ish cells: ``cell_nm`` north-south and east-west (at the box's mid latitude).

    ``lat_edges`` / ``lon_edges``: cell edges (deg), shapes (rows + 1,) and (cols + 1,).
    """

    lat_min_deg: float
    lat_max_deg: float
    lon_min_deg: float
    lon_max_deg: float
    cell_nm: float

    def __post_init__(self) -> None:
        if not (self.lat_max_deg > self.lat_min_deg and self.lon_max_deg > self.lon_min_deg):
            raise CoverageError(CoverageErrorCode.BAD_PARAMETER, f"area box is empty or inverted: {self}")
        if not (math.isfinite(self.cell_nm) and self.cell_nm > 0):
            raise CoverageError(CoverageErrorCode.BAD_PARAMETER, f"cell size must be > 0 NM, got {self.cell_nm}")

    @property
    def lat_edges(self) -> np.ndarray:
        n = max(1, round((self.lat_max_deg - self.lat_min_deg) / (self.cell_nm / 60.0)))
        return np.linspace(self.lat_min_deg, self.lat_max_deg, n + 1)

    @property
    def lon_edges(self) -> np.ndarray:
        mid = math.radians(0.5 * (self.lat_min_deg + self.lat_max_deg))
        n = max(1, round((self.lon_max_deg - self.lon_min_deg) * math.cos(mid) / (self.cell_nm / 60.0)))
        return np.linspace(self.lon_min_deg, self.lon_max_deg, n + 1)


def sample_area(grid: AreaGrid, alts_ft: list[float], n_headings: int) -> Samples:
    """Every cell centre x altitude x heading (0, 360/n, ...), order: row, column, altitude, heading."""
    if n_headings < 1 or not alts_ft:
        raise CoverageError(CoverageErrorCode.NO_SAMPLES,
                            f"zero samples: {n_headings} headings x {len(alts_ft)} altitudes per cell")
    if not all(math.isfinite(a) and a > 0 for a in alts_ft):
        raise CoverageError(CoverageErrorCode.BAD_PARAMETER, f"altitudes must be > 0 ft MSL, got {alts_ft}")
    la, lo = grid.lat_edges, grid.lon_edges
    lat_c, lon_c = 0.5 * (la[:-1] + la[1:]), 0.5 * (lo[:-1] + lo[1:])
    heads = np.arange(n_headings) * (360.0 / n_headings)
    r, c, a, h = np.meshgrid(np.arange(len(lat_c)), np.arange(len(lon_c)), np.arange(len(alts_ft)),
                             np.arange(n_headings), indexing="ij")
    r, c, a, h = (x.ravel() for x in (r, c, a, h))
    return Samples(lat_c[r], lon_c[c], np.asarray(alts_ft, float)[a], heads[h],
                   {"cell_row": r.astype(np.int32), "cell_col": c.astype(np.int32),
                    "heading_index": h.astype(np.int32)})


def check_inside(samples: Samples, region, what: str) -> None:
    """Raise OUTSIDE_SCENARIO naming the first sample outside ``region`` (lat/lon box, alt_max_ft)."""
    if len(samples) == 0:
        raise CoverageError(CoverageErrorCode.NO_SAMPLES, f"{what}: zero samples to plan")
    out = ((samples.lat_deg < region.lat_min_deg) | (samples.lat_deg > region.lat_max_deg)
           | (samples.lon_deg < region.lon_min_deg) | (samples.lon_deg > region.lon_max_deg)
           | (samples.alt_ft > region.alt_max_ft) | (samples.alt_ft <= 0))
    if out.any():
        i = int(np.argmax(out))
        raise CoverageError(
            CoverageErrorCode.OUTSIDE_SCENARIO,
            f"{what}: {int(out.sum())} of {len(samples)} samples lie outside the scenario region "
            f"(lat {region.lat_min_deg}..{region.lat_max_deg}, lon {region.lon_min_deg}..{region.lon_max_deg}, "
            f"alt 0..{region.alt_max_ft} ft); first: sample {i} at ({samples.lat_deg[i]:.4f}, "
            f"{samples.lon_deg[i]:.4f}, {samples.alt_ft[i]:.0f} ft)")
